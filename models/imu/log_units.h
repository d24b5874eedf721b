// Is an IMU log in the units its configuration declares (`data.units`)?
//
// A log read in the wrong unit calibrates to nonsense, or fails far from
// the cause ("no stationary part found in the first 1.6e+11 s"). Each check
// here returns the problem it finds as a sentence that names the unit key to
// set and the value that fits the log; the caller collects every problem of
// a log and reports them in one Error (CombineUnitProblems), so that a log
// with two wrong units needs one run to fix, not two.
//
// Units after reading: time s, accelerometer m/s^2, gyroscope rad/s
// (Sequence::units says what the file held and the factors applied).
#ifndef PEMCAL_MODELS_IMU_LOG_UNITS_H_
#define PEMCAL_MODELS_IMU_LOG_UNITS_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "framework/sequence.h"

namespace pemcal {
namespace imu {

/// The sample periods an IMU log can have: 10 kHz to 1 Hz. Outside them the
/// time column is almost surely in another unit than declared (a stamp in
/// ns read as s gives periods of 1e7 s; in s read as ns, of 1e-11 s).
inline constexpr double kMinSamplePeriodS = 1e-4;
inline constexpr double kMaxSamplePeriodS = 1.0;

/// The median sample period outside [kMinSamplePeriodS, kMaxSamplePeriodS]:
/// the problem, with the data.units.time that brings it inside.
std::optional<std::string> TimeUnitProblem(const Sequence& seq);

/// `norm` (m/s^2: an accelerometer norm at rest or the log's median norm,
/// described by `what`) farther than 30 % from `gravity`: the problem, with
/// the data.units.accelerometer that fits (g, m/s^2 or, for a numeric
/// factor, the factor that would give gravity).
std::optional<std::string> AccelerometerUnitProblem(double norm,
                                                    double gravity,
                                                    const DataUnits& units,
                                                    const std::string& what);

/// The gyroscope of `part` does not look like rad/s, judged from the rest
/// `rest` and its mean rate `bias` (rad/s): the first of three tests that
/// fails (see the .cc). With an empty `rest` only the range test runs.
std::optional<std::string> GyroscopeUnitProblem(const Sequence& seq,
                                                const SampleRange& part,
                                                const SampleRange& rest,
                                                const Eigen::Vector3d& bias);

/// The median of |acc[k]| over the log (m/s^2).
double MedianAccelerometerNorm(const Sequence& seq);

/// "source: problem" for one, "source: N unit problems: (1) ...; (2) ..."
/// for several.
std::string CombineUnitProblems(const std::string& source,
                                const std::vector<std::string>& problems);

/// "a-b s": the span of samples r in seconds from the log's start.
std::string SpanText(const Sequence& seq, const SampleRange& r);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_LOG_UNITS_H_
