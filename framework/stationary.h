// Stationary (at-rest) detection on an inertial log.
//
// Detector: for every sample k, the windowed standard deviation of each axis
// of the gyroscope and of the accelerometer over a centred window of
// `window_s` seconds; the statistic is the largest axis. The reference noise
// level is the quietest window of the part; a sample is at rest when both
// statistics are below `threshold_factor` times that reference, and the
// window's mean rate differs from the rest rate (the smallest mean rate of
// the quiet windows) by no more than the gyroscope threshold (a
// constant-rate turn has no rate variance). Each run of rest centres then
// grows by up to half a window while the samples stay within 4 s.d. of the
// run's own mean. The thresholds are never
// below the absolute floors, which protect quantised sensors whose quietest
// window has zero spread. Runs of rest shorter than `min_duration_s` are
// dropped, and so is every run whose mean rate is not that of the reference
// rest (the run holding the quietest window): per axis, within 4 s.d. of a
// difference of means plus 0.5 deg/s (a slow turn passes the windowed test
// but not this one; `consistency_check: false` turns it off). This is the windowed-variance
// detector of Tedaldi et al. (ICRA 2014) with the threshold set from the data instead of a
// user-given initial rest duration.
//
// Knocks: a rest's sample more than `knock_sigma` robust standard deviations
// (1.4826 median absolute deviations, per axis, at least a quarter of the
// absolute floors) from the rest's median on any axis of either sensor is a
// knock on the sensor (a bump, the device set down): it says nothing about
// the pose. It and its neighbours beyond half that many are taken out of
// the rest (which splits there; its pieces stay rests, down to a quarter of
// `min_duration_s`) and listed in `knocks`, for a model to leave their
// accelerometer out.
// 8 robust s.d.: a Gaussian sample passes on each axis with probability
// 1 - 1e-15, so a clean rest of any length loses nothing; on imucal's bundled
// session 47 samples (0.5 %) are knocks, and they carried more than half of
// the fit's NIS sum.
#ifndef PEMCAL_FRAMEWORK_STATIONARY_H_
#define PEMCAL_FRAMEWORK_STATIONARY_H_

#include <vector>

#include "framework/sequence.h"

namespace pemcal {

struct StationaryOptions {
  double window_s = 0.5;           ///< window length (s)
  double threshold_factor = 3.0;   ///< multiple of the quietest window's spread
  double min_duration_s = 0.5;     ///< shortest rest kept (s)
  double gyro_floor_radps = 2e-3;  ///< smallest gyroscope threshold (rad/s)
  double acc_floor_mps2 = 1e-2;    ///< smallest accelerometer threshold (m/s^2)
  /// Keep only the rests whose mean rate is the reference rest's (the one
  /// with the quietest window), within the noise and 0.5 deg/s.
  bool consistency_check = true;
  /// A rest's sample this many robust s.d. from the rest's median is a
  /// knock (see the file comment); 0 keeps every sample.
  double knock_sigma = 8.0;
};

class ConfigNode;
/// Reads a `stationary` section (window_s, threshold_factor,
/// min_duration_s; every key optional), errors reported to the node.
StationaryOptions ParseStationaryOptions(const ConfigNode& stationary);

struct StationaryResult {
  std::vector<char> at_rest;          ///< one flag per sample of the part (1 = at rest)
  std::vector<SampleRange> segments;  ///< rest runs (absolute sample indices)
  double gyro_threshold = 0.0;        ///< rad/s, as applied
  double acc_threshold = 0.0;         ///< m/s^2, as applied
  std::vector<int> knocks;  ///< samples taken out of rests as knocks (absolute, increasing)
};

/// Runs the detector on one part of `seq`. at_rest is indexed from part.begin.
StationaryResult DetectStationary(const Sequence& seq,
                                  const SampleRange& part,
                                  const StationaryOptions& options);

/// Mean and (unbiased) covariance of v[k] over a range.
void MeanAndCovariance(const std::vector<Eigen::Vector3d>& v,
                       const SampleRange& range,
                       Eigen::Vector3d* mean,
                       Eigen::Matrix3d* covariance);

/// Pooled over several ranges: the mean of all their samples and the
/// within-range covariance (each range about its own mean, so that ranges at
/// different poses do not inflate it), with sum(n_i - 1) degrees of freedom.
void PooledMeanAndCovariance(const std::vector<Eigen::Vector3d>& v,
                             const std::vector<SampleRange>& ranges,
                             Eigen::Vector3d* mean,
                             Eigen::Matrix3d* covariance);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_STATIONARY_H_
