#include "models/imu/imu_rests.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "framework/error.h"

namespace pemcal {
namespace imu {

std::string FormatNumber(double v, int precision) {
  std::ostringstream ss;
  ss.precision(precision);
  ss << v;
  return ss.str();
}

namespace {

std::string Fmt(double v, int precision = 4) { return FormatNumber(v, precision); }

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

std::string Span(const Sequence& seq, const SampleRange& r) {
  return Fmt(seq.t[r.begin]) + "-" + Fmt(seq.t[r.end - 1]) + " s";
}

// The rest detector compares every window with the quietest one of the log,
// so a log without any rest still yields one: its steadiest stretch, e.g. a
// turn at a constant rate (no rate variance). A real rest keeps the
// accelerometer's direction: between the means of the first and the last
// third of the rest it moves by the noise alone (a small fraction of a
// degree for the tens of samples of a rest), while a turn at even 0.2 rad/s
// moves it by several degrees over a 0.5 s rest unless its axis is vertical.
// 5 deg keeps a wide margin from both.
void CheckRestIsStill(const Sequence& seq, const SampleRange& rest,
                      const StationaryOptions& options) {
  const int third = rest.size() / 3;
  if (third < 1) return;
  Eigen::Vector3d head = Eigen::Vector3d::Zero(), tail = Eigen::Vector3d::Zero();
  for (int k = 0; k < third; ++k) {
    head += seq.acc[rest.begin + k];
    tail += seq.acc[rest.end - 1 - k];
  }
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
  for (int k = rest.begin; k < rest.end; ++k) rate += seq.gyro[k] / rest.size();
  const double moved = AngleDeg(head, tail);
  if (moved <= 5.0) return;
  throw Error(seq.source + ": no stationary part found: the steadiest stretch of the log (" +
              Span(seq, rest) + ", which the rest detector took for a rest) is a motion: the "
              "accelerometer's direction turns by " + Fmt(moved, 3) + " deg within it, and the "
              "gyroscope reads " + Fmt(rate.norm(), 3) + " rad/s there; record a few seconds "
              "(at least model.stationary.min_duration_s = " + Fmt(options.min_duration_s) +
              " s) with the sensor lying still before turning it");
}

}  // namespace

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

void CheckGyroscopeUnits(const Sequence& seq, const SampleRange& part, const SampleRange& rest,
                         const Eigen::Vector3d& bias) {
  auto rad_and_deg = [](double radps) {
    return Fmt(radps, 3) + " rad/s (" + Fmt(radps * 180.0 / M_PI, 3) + " deg/s)";
  };
  if (bias.norm() > 1.0) {
    throw Error(seq.source + ": the gyroscope reads " + rad_and_deg(bias.norm()) + " at rest (" +
                Span(seq, rest) + "), more than the zero-rate offset of any gyroscope (at most "
                "some 40 deg/s); it looks like the log is in deg/s: set data.units.gyroscope: "
                "deg/s (or, if the sensor was turning about the vertical there, start the log "
                "with a few seconds at rest)");
  }
  std::vector<double> rates;
  rates.reserve(part.size());
  for (int k = part.begin; k < part.end; ++k) rates.push_back((seq.gyro[k] - bias).norm());
  const auto q = rates.begin() + static_cast<long>(rates.size() * 999 / 1000);
  std::nth_element(rates.begin(), q, rates.end());
  if (*q > 40.0) {
    throw Error(seq.source + ": 0.1 % of the gyroscope samples turn faster than " +
                rad_and_deg(*q) + ", beyond the range of any MEMS gyroscope (+-2000 deg/s = "
                "34.9 rad/s); it looks like the log is in deg/s: set data.units.gyroscope: deg/s");
  }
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
      throw Error(seq.source + ": by t = " + Fmt(seq.t[b + block - 1]) +
                  " s the accelerometer shows the sensor turned by at least " + Fmt(angle, 3) +
                  " deg since the rest at " + Span(seq, rest) + ", but the gyroscope's rates "
                  "add up to only " + Fmt(turned_deg, 3) + " deg: they are far too small for "
                  "rad/s; it looks like the log is in rad/s while data.units.gyroscope says "
                  "deg/s: set data.units.gyroscope: rad/s");
    }
  }
}

FirstRest AnalyseFirstRest(const Sequence& seq, const StationaryOptions& options, bool pool_rests,
                           double gravity) {
  const double duration = seq.size() > 0 ? seq.t.back() - seq.t.front() : 0.0;
  if (seq.size() < 20 || duration < 2.0 * options.min_duration_s) {
    throw Error(seq.source + ": the log is too short to calibrate: " +
                std::to_string(seq.size()) + " samples over " + Fmt(duration) +
                " s; record a rest of at least " + Fmt(options.min_duration_s) +
                " s (model.stationary.min_duration_s), then turn the sensor 360 deg about each "
                "of its axes (some 20 s in all)");
  }
  FirstRest out;
  // The first rest of the first part sets the nuisance parameters.
  const SampleRange first_part = seq.parts.front();
  out.detection = DetectStationary(seq, first_part, options);
  if (out.detection.segments.empty()) {
    throw Error(seq.source + ": no stationary part found in the first " +
                Fmt(seq.t[first_part.end - 1] - seq.t[first_part.begin]) +
                " s of the log (detector: window " + Fmt(options.window_s) +
                " s, at least " + Fmt(options.min_duration_s) +
                " s at rest); record a few seconds with the sensor lying still before turning it");
  }
  out.rest = out.detection.segments.front();
  CheckRestIsStill(seq, out.rest, options);
  MeanAndCovariance(seq.acc, out.rest, &out.acc_mean, &out.acc_noise_cov);
  // The gyroscope bias and both noise covariances are pooled over every rest
  // of the first part: the bias error drives the attitude drift that leaks
  // into the rotation part of D (docs/theory.md section 3.3), and more rests
  // shrink it. The initial tilt still comes from the first rest.
  MeanAndCovariance(seq.gyro, out.rest, &out.gyro_mean, &out.gyro_noise_cov);
  if (pool_rests) {
    Eigen::Vector3d unused;
    PooledMeanAndCovariance(seq.gyro, out.detection.segments, &out.gyro_mean,
                            &out.gyro_noise_cov);
    PooledMeanAndCovariance(seq.acc, out.detection.segments, &unused, &out.acc_noise_cov);
  }
  // Guard against quantised sensors with zero spread at rest.
  for (int i = 0; i < 3; ++i) {
    out.acc_noise_cov(i, i) = std::max(out.acc_noise_cov(i, i), 1e-8);
    out.gyro_noise_cov(i, i) = std::max(out.gyro_noise_cov(i, i), 1e-10);
  }

  // Units: the norm at rest must be near g (the gain is within a few %).
  const double norm = out.acc_mean.norm();
  if (norm < 0.7 * gravity || norm > 1.3 * gravity) {
    std::string hint;
    if (std::abs(norm - 1.0) < 0.3) {
      hint = "; it looks like the log is in g: set data.units.accelerometer: g";
    } else if (std::abs(norm / 9.80665 - gravity) < 0.3 * gravity) {
      hint = "; it looks like the log is in m/s^2 while data.units.accelerometer says g: set "
             "data.units.accelerometer: m/s^2";
    } else {
      hint = "; check data.units.accelerometer and model.gravity";
    }
    throw Error(seq.source + ": the accelerometer norm at rest (" + Fmt(seq.t[out.rest.begin]) +
                "-" + Fmt(seq.t[out.rest.end - 1]) + " s) is " + Fmt(norm) +
                " but gravity is " + Fmt(gravity) + " m/s^2" + hint);
  }
  CheckGyroscopeUnits(seq, first_part, out.rest, out.gyro_mean);
  return out;
}

}  // namespace imu
}  // namespace pemcal
