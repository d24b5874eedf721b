// Simulated accelerometer + gyroscope logs with known parameters, following
// the accgyro model exactly (gravity only, no linear acceleration).
//
// Default profile: the poster's protocol — rest, then one constant-rate
// 360 deg turn about body x, y and z, with rests between, starting level.
// (A turn about z from level is uninformative: THEORY.md section 3.4.)
//
// YAML (section `simulation`):
//   sample_rate_hz: 100
//   initial_orientation_deg: [roll, pitch, yaw]       # ZYX, default level
//   profile:                                          # in order
//     - {rest: 1.0}                                   # seconds
//     - {turn: x, angle_deg: 360, duration: 4.0}      # body axis x|y|z
//   repeat: 1                                         # profile repetitions
//   noise: {accelerometer_sigma: 0.3, gyroscope_sigma: 0.1}  # per axis; m/s^2, rad/s
//   truth: {accelerometer: {gain_misalignment: [[..]], bias: [..]},
//           gyroscope: {bias: [..], gain_misalignment: [[..]]}}
//   random_truth: {gain_sigma: 0, acc_bias_sigma: 0, gyro_bias_sigma: 0}
//     # per-run Gaussian spread added to `truth` (seeded)
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_SIMULATOR_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_SIMULATOR_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "framework/config.h"
#include "framework/model_plugin.h"

namespace pemcal {
namespace accgyro {

struct ProfileSegment {
  double duration_s = 1.0;
  int axis = -1;             ///< -1: rest; 0, 1, 2: turn about body x, y, z
  double angle_rad = 0.0;
};

struct SimulationOptions {
  double sample_rate_hz = 100.0;
  double gravity = 9.81;
  Eigen::Vector3d initial_rpy_deg = Eigen::Vector3d::Zero();
  std::vector<ProfileSegment> profile;
  int repeat = 1;
  double acc_sigma = 0.3;    ///< m/s^2
  double gyro_sigma = 0.1;   ///< rad/s
  Eigen::Matrix3d gain = Eigen::Matrix3d::Identity();
  Eigen::Vector3d acc_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyro_gain = Eigen::Matrix3d::Identity();  ///< G in y_g = G omega + b_g + v
  double gain_sigma = 0.0, acc_bias_sigma = 0.0, gyro_bias_sigma = 0.0;

  /// The poster protocol: rest 1 s, x/y/z turns of 4 s with 1 s rests.
  static std::vector<ProfileSegment> PosterProfile();
};

SimulationOptions ParseSimulationOptions(const ConfigNode& simulation, double gravity);

/// Truth of one run: options' truth plus the seeded random spread.
struct SimulatedTruth {
  Eigen::Matrix3d gain;
  Eigen::Vector3d acc_bias, gyro_bias;
  Eigen::Matrix3d gyro_gain;
  Eigen::Quaterniond initial_orientation;
};

/// Simulates one log. Deterministic for a given seed.
Sequence Simulate(const SimulationOptions& options, std::uint64_t seed, SimulatedTruth* truth);

std::unique_ptr<Simulator> MakeSimulator(const SimulationOptions& options);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_SIMULATOR_H_
