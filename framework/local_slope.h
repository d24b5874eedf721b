// Local slopes of a sampled 3-vector signal: dy/dt at every sample from a
// least-squares line through a window of neighbouring samples. Models use it
// for the rate of a measured input (the angular acceleration dw/dt of a
// gyroscope's rates, models/accgyro: the lever arm).
//
// The window adapts to the signal (a bandwidth choice): half-widths from
// max_half_window_s down to min_half_window_s, halving; at each sample the
// widest whose centred line leaves a residual variance of at most twice
// `noise_floor` (no curvature the noise does not explain) is used, else the
// narrowest. A wide window has less noise (its variance falls as h^-3) and a
// narrow one less curvature error (O(h^2) in the third derivative): slow
// turns get the first, fast ones the second. Half-widths are in samples
// m = max(2, round(h / mean period)).
//
// Within the chosen width, three lines are fitted, each clipped to the
// range: centred [k - m, k + m], left [k - 2m, k] and right [k, k + 2m]. The
// centred line is used unless a one-sided line explains its samples far
// better (residual variance below a quarter of the centred one's): the
// centred window then straddles a kink or a step of the signal (a turn that
// starts at once), and the side without it has the slope at t_k. Times are
// the samples' own (irregular sampling is fine).
//
// Variance of each component of a slope: s^2 / sum_i (t_i - tbar)^2, with s^2
// the larger of the line's residual variance (mean over the components, n - 2
// degrees of freedom) and `noise_floor` (the sensor's noise variance, so that
// a window that happens to be quiet is not trusted beyond the sensor). The
// slopes of neighbouring samples share samples and so are correlated.
#ifndef PEMCAL_FRAMEWORK_LOCAL_SLOPE_H_
#define PEMCAL_FRAMEWORK_LOCAL_SLOPE_H_

#include <vector>

#include "framework/eigen_types.h"
#include "framework/sequence.h"

namespace pemcal {

struct LocalSlopes {
  std::vector<Eigen::Vector3d> slope;  ///< per sample of the range, units of y per second
  std::vector<double> variance;        ///< per component, (units of y / s)^2
};

/// Slopes of y over `range` (indices into t and y). Ranges shorter than 3
/// samples get slope 0 with the noise floor's variance over a unit spread.
LocalSlopes EstimateLocalSlopes(const std::vector<double>& t,
                                const std::vector<Eigen::Vector3d>& y, SampleRange range,
                                double min_half_window_s, double max_half_window_s,
                                double noise_floor);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_LOCAL_SLOPE_H_
