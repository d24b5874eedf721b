// Simulated accelerometer + gyroscope + magnetometer logs: the accgyro
// simulator's log (models/accgyro/accgyro_simulator.h) with a magnetometer
// channel from its true attitudes,
//   y_m = D_m R(q_t)^T m_n + o_m + e_m,  m_n = (cos delta, 0, sin delta),
// in the navigation frame of the simulation (x magnetic north, z up).
//
// YAML (section `simulation`): every accgyro key, and
//   magnetometer:
//     gain_misalignment: [[27, 0, 0], [0, 27, 0], [0, 0, 27]]   # D_m, log unit (uT here)
//     bias: [0, 0, 0]                                            # o_m
//     dip_angle_deg: -68                                         # delta
//     sigma: 0.05                                                # per axis, log unit
//     hold_samples: 1      # a new magnetometer sample every N log samples; the
//                          # sensor repeats its last value in between
//     random_truth: {gain_sigma: 0, bias_sigma: 0}              # seeded spread
#ifndef PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_SIMULATOR_H_
#define PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_SIMULATOR_H_

#include <cstdint>
#include <memory>

#include "framework/config.h"
#include "framework/model_plugin.h"
#include "models/accgyro/accgyro_simulator.h"

namespace pemcal {
namespace magnetometer {

struct MagSimulationOptions {
  accgyro::SimulationOptions inertial;
  Eigen::Matrix3d gain = Eigen::Matrix3d::Identity() * 27.0;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  double dip = -68.0 * M_PI / 180.0;  ///< rad
  double sigma = 0.05;
  int hold_samples = 1;
  double gain_sigma = 0.0, bias_sigma = 0.0;
};

MagSimulationOptions ParseMagSimulationOptions(const ConfigNode& simulation, double gravity);

struct MagTruth {
  Eigen::Matrix3d gain;
  Eigen::Vector3d bias;
};

/// One log and its truth (accgyro's and the magnetometer's); deterministic
/// for a seed, and the accelerometer and gyroscope samples are those of the
/// accgyro simulator for the same seed.
Sequence SimulateMagnetometer(const MagSimulationOptions& options,
                              std::uint64_t seed,
                              accgyro::SimulatedTruth* inertial_truth,
                              MagTruth* truth);

std::unique_ptr<Simulator> MakeMagSimulator(const MagSimulationOptions& options);

}  // namespace magnetometer
}  // namespace pemcal

#endif  // PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_SIMULATOR_H_
