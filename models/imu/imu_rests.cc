#include "models/imu/imu_rests.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "framework/error.h"
#include "models/imu/log_units.h"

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

std::string Span(const Sequence& seq, const SampleRange& r) { return SpanText(seq, r); }

// The rest detector compares every window with the quietest one of the log,
// so a log without any rest still yields one: its steadiest stretch, e.g. a
// turn at a constant rate (no rate variance). A real rest keeps the
// accelerometer's direction: between the means of the first and the last
// third of the rest it moves by the noise alone (a small fraction of a
// degree for the tens of samples of a rest), while a turn at even 0.2 rad/s
// moves it by several degrees over a 0.5 s rest unless its axis is vertical.
// 5 deg keeps a wide margin from both.
void CheckRestIsStill(const Sequence& seq,
                      const SampleRange& rest,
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
              Span(seq, rest) +
              ", which the rest detector took for a rest) is a motion: the "
              "accelerometer's direction turns by " +
              Fmt(moved, 3) +
              " deg within it, and the "
              "gyroscope reads " +
              Fmt(rate.norm(), 3) +
              " rad/s there; record a few seconds "
              "(at least model.stationary.min_duration_s = " +
              Fmt(options.min_duration_s) + " s) with the sensor lying still before turning it");
}

}  // namespace

FirstRest AnalyseFirstRest(const Sequence& seq,
                           const StationaryOptions& options,
                           bool pool_rests,
                           double gravity) {
  // A time column in another unit than declared misleads the rest detector
  // (its windows are seconds): reported before it runs, with whatever else
  // the whole log shows of the other two units.
  if (const auto time = TimeUnitProblem(seq)) {
    std::vector<std::string> problems = {*time};
    if (const auto acc = AccelerometerUnitProblem(
            MedianAccelerometerNorm(seq), gravity, seq.units, "the accelerometer's median norm")) {
      problems.push_back(*acc);
    }
    if (const auto gyro =
            GyroscopeUnitProblem(seq, seq.parts.front(), SampleRange{}, Eigen::Vector3d::Zero())) {
      problems.push_back(*gyro);
    }
    throw Error(CombineUnitProblems(seq.source, problems));
  }
  const double duration = seq.size() > 0 ? seq.t.back() - seq.t.front() : 0.0;
  if (seq.size() < 20 || duration < 2.0 * options.min_duration_s) {
    throw Error(seq.source + ": the log is too short to calibrate: " + std::to_string(seq.size()) +
                " samples over " + Fmt(duration) + " s; record a rest of at least " +
                Fmt(options.min_duration_s) +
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
                " s of the log (detector: window " + Fmt(options.window_s) + " s, at least " +
                Fmt(options.min_duration_s) +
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
    PooledMeanAndCovariance(seq.gyro, out.detection.segments, &out.gyro_mean, &out.gyro_noise_cov);
    PooledMeanAndCovariance(seq.acc, out.detection.segments, &unused, &out.acc_noise_cov);
  }
  // Guard against quantised sensors with zero spread at rest.
  for (int i = 0; i < 3; ++i) {
    out.acc_noise_cov(i, i) = std::max(out.acc_noise_cov(i, i), 1e-8);
    out.gyro_noise_cov(i, i) = std::max(out.gyro_noise_cov(i, i), 1e-10);
  }

  // Units: the norm at rest must be near g (the gain is within a few %), and
  // the gyroscope must look like rad/s; both sensors' problems in one run.
  std::vector<std::string> problems;
  if (const auto acc = AccelerometerUnitProblem(
          out.acc_mean.norm(),
          gravity,
          seq.units,
          "the accelerometer norm at rest (" + Span(seq, out.rest) + ")")) {
    problems.push_back(*acc);
  }
  if (const auto gyro = GyroscopeUnitProblem(seq, first_part, out.rest, out.gyro_mean)) {
    problems.push_back(*gyro);
  }
  if (!problems.empty()) throw Error(CombineUnitProblems(seq.source, problems));
  return out;
}

}  // namespace imu
}  // namespace pemcal
