// Which samples of a sensor column carry a measurement, for the channels of
// a PredictionErrorCost (framework/prediction_error_cost.h): a sensor may
// be missing at some samples (NaN in the log), run at a lower rate than the
// log's clock, or hold its last value between its own samples (the same
// number repeated). A channel is updated only where its sample is fresh.
#ifndef PEMCAL_FRAMEWORK_AVAILABILITY_H_
#define PEMCAL_FRAMEWORK_AVAILABILITY_H_

#include <Eigen/Core>
#include <vector>

namespace pemcal {

struct AvailabilityOptions {
  /// An exact repeat of the previous fresh sample (every component) is a
  /// held value, not a new measurement. Off by default: a quantised sensor
  /// at rest repeats its value with nothing held; on for a sensor known to
  /// be sampled slower than the log (e.g. a magnetometer at 100 Hz in a
  /// 1 kHz IMU log).
  bool repeats_are_held = false;
};

/// fresh[k] = 1 when sample k of `column` is a measurement: every component
/// finite and, with repeats_are_held, not equal to the last fresh sample.
std::vector<char> FreshSamples(const std::vector<Eigen::Vector3d>& column,
                               const AvailabilityOptions& options = {});

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_AVAILABILITY_H_
