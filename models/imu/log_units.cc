#include "models/imu/log_units.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "models/imu/imu_rests.h"

namespace pemcal {
namespace imu {

namespace {

std::string Fmt(double v, int precision = 4) { return FormatNumber(v, precision); }

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

std::string RadAndDeg(double radps) {
  return Fmt(radps, 3) + " rad/s (" + Fmt(radps * 180.0 / M_PI, 3) + " deg/s)";
}

std::string PeriodText(double period_s) {
  return Fmt(period_s, 3) + " s (" + Fmt(1.0 / period_s, 3) + " Hz)";
}

}  // namespace

std::string SpanText(const Sequence& seq, const SampleRange& r) {
  return Fmt(seq.Elapsed(r.begin)) + "-" + Fmt(seq.Elapsed(r.end - 1)) + " s";
}

double MedianAccelerometerNorm(const Sequence& seq) {
  std::vector<double> norms;
  norms.reserve(seq.acc.size());
  for (const Eigen::Vector3d& a : seq.acc) norms.push_back(a.norm());
  if (norms.empty()) return 0.0;
  const auto mid = norms.begin() + static_cast<long>(norms.size() / 2);
  std::nth_element(norms.begin(), mid, norms.end());
  return *mid;
}

std::optional<std::string> TimeUnitProblem(const Sequence& seq) {
  const double period = seq.MedianPeriod();
  if (!(period > 0.0) || (period >= kMinSamplePeriodS && period <= kMaxSamplePeriodS)) {
    return std::nullopt;
  }
  // The period in the file's own numbers, and the unit that puts it closest
  // (in ratio) to 10 ms among those that put it inside the range.
  const double raw = period / seq.units.time_to_s;
  const std::pair<const char*, double> units[] = {
      {"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}, {"ns", 1e-9}};
  const char* best = nullptr;
  double best_distance = 0.0, best_period = 0.0;
  for (const auto& [name, factor] : units) {
    const double p = raw * factor;
    if (p < kMinSamplePeriodS || p > kMaxSamplePeriodS) continue;
    const double distance = std::abs(std::log(p / 0.01));
    if (best == nullptr || distance < best_distance) {
      best = name;
      best_distance = distance;
      best_period = p;
    }
  }
  std::string out = "the median sample period is " + PeriodText(period) +
                    " with the time column read in " + seq.units.time_name +
                    ", but an IMU samples every " + Fmt(kMinSamplePeriodS * 1e3) + " ms to " +
                    Fmt(kMaxSamplePeriodS) + " s: ";
  if (best != nullptr) {
    out += "set data.units.time: " + std::string(best) + " (a period of " +
           PeriodText(best_period) + ")";
  } else {
    out += "check the time column and set data.units.time (s, ms, us or ns)";
  }
  return out;
}

std::optional<std::string> AccelerometerUnitProblem(double norm,
                                                    double gravity,
                                                    const DataUnits& units,
                                                    const std::string& what) {
  if (norm >= 0.7 * gravity && norm <= 1.3 * gravity) return std::nullopt;
  std::string hint;
  const bool named = units.acc_name == "m/s^2" || units.acc_name == "g";
  if (!named) {
    // A numeric factor (raw counts): the factor that would read gravity.
    hint = "; data.units.accelerometer: " + units.acc_name + " gives this norm; a factor of " +
           Fmt(units.acc_to_mps2 * gravity / norm, 6) + " would give gravity";
  } else if (units.acc_name == "m/s^2" && std::abs(norm - 1.0) < 0.3) {
    hint = "; it looks like the log is in g: set data.units.accelerometer: g";
  } else if (units.acc_name == "g" && std::abs(norm / 9.80665 - gravity) < 0.3 * gravity) {
    hint =
        "; it looks like the log is in m/s^2 while data.units.accelerometer says g: set "
        "data.units.accelerometer: m/s^2";
  } else {
    hint =
        "; check data.units.accelerometer (m/s^2, g, or the factor to m/s^2 of raw counts) "
        "and model.gravity";
  }
  return what + " is " + Fmt(norm) + " but gravity is " + Fmt(gravity) + " m/s^2" + hint;
}

// After data.units.gyroscope is applied, the gyroscope numbers must be rad/s.
// A deg/s log read as rad/s is 57.3 times too large and a rad/s log declared
// as deg/s 57.3 times too small; both calibrate to nonsense without another
// complaint, so the log itself is checked three ways. None of them can trip
// on a genuine rad/s log, however fast it turns:
//  (1) the rate at rest (the bias) above 1 rad/s (57 deg/s): datasheets bound
//      the zero-rate offset of MEMS gyroscopes by 20-40 deg/s (0.35-0.7
//      rad/s), while a deg/s log read as rad/s shows its offset in "rad/s",
//      so one with an offset over 1 deg/s trips it;
//  (2) the 99.9th percentile of |y_g - b_g| above 40 rad/s (2290 deg/s): MEMS
//      gyroscopes measure at most +-2000 deg/s (34.9 rad/s; even a saturated
//      one stays below 40) and a hand turn is 1-10 rad/s, while a hand-turned
//      deg/s log gets there once 0.1 % of its samples turn faster than 40
//      deg/s (a 360 deg turn in 9 s). A percentile, not the maximum, so that
//      a few corrupted samples do not decide;
//  (3) too little rotation for what the accelerometer saw: the angle turned
//      between two times is at most the integral of |omega| (the triangle
//      inequality for rotations) and at least the angle between the gravity
//      directions seen then. Over 0.25 s means, motion adds well under 45 deg
//      to that angle, so with the right unit a gravity angle above 60 deg
//      needs an integral above 15 deg; an integral below a quarter of the
//      angle is a gyroscope 4 or more times too small.
std::optional<std::string> GyroscopeUnitProblem(const Sequence& seq,
                                                const SampleRange& part,
                                                const SampleRange& rest,
                                                const Eigen::Vector3d& bias) {
  if (rest.size() > 0 && bias.norm() > 1.0) {
    return "the gyroscope reads " + RadAndDeg(bias.norm()) + " at rest (" + SpanText(seq, rest) +
           "), more than the zero-rate offset of any gyroscope (at most some 40 deg/s); it "
           "looks like the log is in deg/s: set data.units.gyroscope: deg/s (or, if the sensor "
           "was turning about the vertical there, start the log with a few seconds at rest)";
  }
  std::vector<double> rates;
  rates.reserve(part.size());
  for (int k = part.begin; k < part.end; ++k) rates.push_back((seq.gyro[k] - bias).norm());
  if (rates.empty()) return std::nullopt;
  const auto q = rates.begin() + static_cast<long>(rates.size() * 999 / 1000);
  std::nth_element(rates.begin(), q, rates.end());
  if (*q > 40.0) {
    return "0.1 % of the gyroscope samples turn faster than " + RadAndDeg(*q) +
           ", beyond the range of any MEMS gyroscope (+-2000 deg/s = 34.9 rad/s); it looks like "
           "the log is in deg/s: set data.units.gyroscope: deg/s";
  }
  if (rest.size() == 0) return std::nullopt;
  const double period = seq.MedianPeriod();
  const int block = std::max(1, static_cast<int>(std::lround(0.25 / period)));
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  for (int k = rest.begin; k < rest.end; ++k) reference += seq.acc[k];
  double turned = 0.0;  // integral of |y_g - b_g| since the rest began (rad)
  for (int k = rest.begin; k + 1 < rest.end; ++k) {
    turned += (seq.gyro[k] - bias).norm() * (seq.t[k + 1] - seq.t[k]);
  }
  for (int b = rest.end; b + block <= part.end; b += block) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = b - 1; k < b + block - 1; ++k) {
      turned += (seq.gyro[k] - bias).norm() * (seq.t[k + 1] - seq.t[k]);
      mean += seq.acc[k + 1];
    }
    const double angle = AngleDeg(reference, mean);
    const double turned_deg = turned * 180.0 / M_PI;
    if (angle > 60.0 && turned_deg < angle / 4.0) {
      return "by t = " + Fmt(seq.Elapsed(b + block - 1)) +
             " s the accelerometer shows the sensor turned by at least " + Fmt(angle, 3) +
             " deg since the rest at " + SpanText(seq, rest) +
             ", but the gyroscope's rates "
             "add up to only " +
             Fmt(turned_deg, 3) +
             " deg: they are far too small for rad/s; "
             "it looks like the log is in rad/s while data.units.gyroscope says deg/s: set "
             "data.units.gyroscope: rad/s";
    }
  }
  return std::nullopt;
}

std::string CombineUnitProblems(const std::string& source,
                                const std::vector<std::string>& problems) {
  if (problems.size() == 1) return source + ": " + problems.front();
  std::string out = source + ": " + std::to_string(problems.size()) + " unit problems: ";
  for (std::size_t i = 0; i < problems.size(); ++i) {
    out += (i ? "; (" : "(") + std::to_string(i + 1) + ") " + problems[i];
  }
  return out;
}

}  // namespace imu
}  // namespace pemcal
