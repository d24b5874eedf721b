// Sensor saturation: samples where a 3-axis sensor read the limit of its
// range (the true value was at or beyond it) instead of the quantity.
//
// A MEMS sensor's range is set in its configuration (gyroscopes +-250 to
// +-2000 deg/s, i.e. 4.4-34.9 rad/s; accelerometers +-2 to +-16 g), and a fast
// hand turn exceeds the small ones: the reading then stays at the range's end
// code while the rate goes on rising. Nothing in a clipped sample says how far
// beyond the limit the truth was, so a model that takes it at face value is
// wrong there (a gyroscope clip turns the filter's attitude by less than the
// body turned, and every later sample of the turn disagrees with gravity).
//
// Detection, per axis, over the samples given: the axis's largest value M
// (and, separately, its smallest m) is a clip level when
//   * it is held: at least `min_run` consecutive samples read exactly M. A
//     smooth peak's top repeats in at most 2 samples at any usual rate and
//     resolution (the Xsens log bundled in data/ has a 6.34 rad/s peak read
//     twice), while a clip lasts for as long as the rate exceeds the range;
//   * it lies outside what the sensor read at rest by more than
//     `min_sigma` rest noise s.d. (so that an axis that only ever read
//     gravity, or a quiet log, is never taken for a clipped one);
//   * the axis's rests never hold one value for `min_run` samples: where
//     they do (a noise-free simulation, a resolution far coarser than the
//     noise), a held value is no evidence, and the axis is not checked.
// Every sample reading a clip level is clipped (also the single ones of a
// brief touch of the limit). Units are those of the values; frames do not
// enter.
#ifndef PEMCAL_FRAMEWORK_SATURATION_H_
#define PEMCAL_FRAMEWORK_SATURATION_H_

#include <cstddef>
#include <vector>

#include "framework/eigen_types.h"
#include "framework/sequence.h"

namespace pemcal {

class ConfigNode;

struct SaturationOptions {
  /// Consecutive samples at an axis's extreme that make it a clip level; 0
  /// turns detection off. At least 3 (see the file comment).
  int min_run = 3;
  /// How far (rest noise s.d.) a clip level lies outside the rest readings.
  double min_sigma = 20.0;
};

/// One clip level of one axis.
struct ClipLevel {
  int axis = 0;        ///< 0, 1, 2: x, y, z
  double level = 0.0;  ///< the value the axis is held at
  int samples = 0;     ///< samples reading it
  int runs = 0;        ///< runs of consecutive samples reading it
  int first = 0;       ///< the first such sample (absolute index)
};

struct Saturation {
  /// Per sample of the sequence: some axis reads a clip level.
  std::vector<char> clipped;
  std::vector<ClipLevel> levels;
  int count() const;  ///< clipped samples
};

/// Detects the clip levels of `values` (one entry per sample of a log)
/// using the samples of `rests` (absolute ranges) for the rest readings and
/// their noise. No rests, or min_run 0: nothing is clipped.
Saturation DetectSaturation(const std::vector<Vec3<double>>& values,
                            const std::vector<SampleRange>& rests,
                            const SaturationOptions& options);

/// The clipped samples of `values` replaced by an estimate of what the
/// sensor would have read: per axis and run of clipped samples, the mean of
/// two least-squares fits in time through up to `kRepairNeighbours`
/// unclipped samples on each side (at least 2 each), a parabola in the
/// value and one in its logarithm (a Gaussian), each kept between the level
/// and twice it: a smooth hand turn's top lies between the two shapes
/// (saturation.cc).
/// error_sd[k][axis] is the s.d. given to a repaired value: half the two
/// fits' difference plus 5 % of the level, or the level's own magnitude
/// where a run has too few neighbours and keeps the level. The errors of
/// one run share their sign (a model integrating them should add them up,
/// not as independent). Unclipped samples keep their value, error_sd 0.
struct RepairedValues {
  std::vector<Vec3<double>> values;
  std::vector<Eigen::Vector3d> error_sd;
};
inline constexpr std::size_t kRepairNeighbours = 4;
RepairedValues RepairClipped(const std::vector<double>& t,
                             const std::vector<Vec3<double>>& values,
                             const Saturation& saturation);

/// The section's keys `min_run` and `min_sigma`; errors name the key.
SaturationOptions ParseSaturationOptions(const ConfigNode& section);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SATURATION_H_
