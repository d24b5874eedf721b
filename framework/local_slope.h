// Local slopes of a sampled 3-vector signal: dy/dt at every sample from a
// least-squares cubic through a window of neighbouring samples. Models use
// it for the rate of a measured input (the angular acceleration dw/dt of a
// gyroscope's rates, models/accgyro: the lever arm).
//
// Why a cubic: the slope of a centred least-squares line is off by about
// h^2 y''' / 10 (7 samples: 7 T^2 y''' / 6, T the sample period), and a
// hand's fast turn is mostly third derivative: a 90 deg turn in 0.25 s
// peaks at 150 rad/s^2 with y''' up to 4,000 rad/s^4, and the line slopes
// that followed it were off by 11 rad/s^2 RMS (0.45 m/s^2 at a 5 cm lever
// arm, 15 times the accelerometer's noise). The centred cubic's slope has
// no y''' error; what is left is O(h^4 y^(5)): 0.5 rad/s^2 RMS on those
// turns. Its noise is 2.5 times the line's over the same window, which the
// adaptive width below more than makes up for on slow turns.
//
// The window adapts to the signal (a bandwidth choice): half-widths from
// max_half_window_s down to min_half_window_s (at least 2 samples: a cubic
// through 5 samples leaves one residual), halving; at each sample the
// widest whose centred cubic leaves a residual variance of at most twice
// `noise_floor` (no shape the noise does not explain) is used, else the
// narrowest. A wide window has less noise (its variance falls as h^-3) and
// a narrow one less shape error: slow turns get the first, fast ones the
// second. Half-widths are in samples m = max(2, round(h / mean period)).
//
// When the chosen centred cubic still leaves more than the noise explains,
// two one-sided cubics are fitted, each clipped to the range, left
// [k - 2m, k] and right [k, k + 2m], with their slope at t_k. One is used
// when its residual variance is below a quarter of the centred one's: the
// centred window then straddles a kink or a step of the signal (a turn that
// starts at once), and the side without it has the slope at t_k. Windows of
// 3 or 4 samples (at the ends of a short range) take a line. Times are the
// samples' own (irregular sampling is fine).
//
// Variance of each component of a slope: s^2 [(X^T X)^-1]_11, X the fit's
// design matrix (1, tau, tau^2, tau^3) and entry 11 that of the slope, with
// s^2 the larger of the fit's residual variance (mean over the components,
// n - 4 degrees of freedom) and `noise_floor` (the sensor's noise variance,
// so that a window that happens to be quiet is not trusted beyond the
// sensor). The slopes of neighbouring samples share samples and so are
// correlated.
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
                                const std::vector<Eigen::Vector3d>& y,
                                SampleRange range,
                                double min_half_window_s,
                                double max_half_window_s,
                                double noise_floor);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_LOCAL_SLOPE_H_
