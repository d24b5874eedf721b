// The magnetometer model plugin ("magnetometer"): the accgyro model with a
// magnetometer channel in the same EKF (magnetometer_filter.h), its
// configuration, the start from raw data, reporting, simulation and apply.
//
// YAML (section `model`): every accgyro key (models/accgyro/accgyro_plugin.h)
// with `free` naming any block of either table (`pemcal list`), default
//   free: [accelerometer.gain_misalignment, accelerometer.bias,
//          magnetometer.gain_misalignment, magnetometer.bias, magnetometer.dip_angle]
// and
//   magnetometer:
//     repeats_are_held: true   # an exact repeat of the last fresh sample is the
//                              # sensor holding its value, not a measurement
//     robust: {loss: student_t, dof: 4}   # weights on the magnetometer's
//                              # innovations (framework/robust.h), default gaussian
//     disturbance_gate: {norm_tolerance: 0.1, window_s: 0.5, hold_s: 2.0}
//                              # the samples of another field set aside
//                              # (DisturbanceGate); norm_tolerance: 0 = off
//   initial: {magnetometer: {gain_misalignment: [[..]], bias: [..], dip_angle_deg: -68}}
//                              # instead of the start from the data (all three)
// (`free: auto` is not offered yet: name the blocks.)
//
// Start from raw data (Kok and Schon; docs/theory.md section 7):
//   1. the ellipsoid fit of the fresh samples (models/imu/ellipsoid_fit.h)
//      gives D~ (symmetric) and o_m: D~^-1 (y_m - o_m) has unit norm;
//   2. the inertial-only filter at the accgyro start gives the attitude of
//      every sample, so the body's up direction u_t;
//   3. the misalignment U and the dip: u_t^T U^T h_t = sin(delta) for every
//      fresh h_t = D~^-1 (y_m,t - o_m), linear in (U^T, sin delta), solved by
//      least squares and U projected onto the rotations (AlignField);
//   4. D_m = D~ U, Sigma_m from the fresh samples of the first rest;
//   then the joint maximum likelihood.
#ifndef PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_PLUGIN_H_
#define PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_PLUGIN_H_

#include <memory>
#include <string>
#include <vector>

#include "framework/model_plugin.h"
#include "framework/robust.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/imu/attitude_trace.h"
#include "models/imu/ellipsoid_fit.h"
#include "models/magnetometer/magnetometer_filter.h"

namespace pemcal {
namespace magnetometer {

/// A field that is not the Earth's (a magnet or steel near the sensor)
/// shows as a calibrated norm |D_m^-1 (y_m - o_m)| away from 1. Causal: at
/// sample k, the mean of |norm - 1| over the fresh samples of the last
/// window_s; above norm_tolerance, the magnetometer is set aside from that
/// sample until hold_s after the last such sample (during a disturbance the
/// norm also passes through 1 while the direction is wrong). The gated
/// samples are not measurements of the likelihood or the filter; the gate is
/// recomputed at each estimate, like the robust weights.
struct DisturbanceGate {
  /// 10 % of the field: undisturbed real logs keep the 0.5 s mean within
  /// 3-6 % (noise, field gradients of a room), a magnet or steel within
  /// 10 cm moves it by 20 % and more.
  double norm_tolerance = 0.1;
  double window_s = 0.5;
  double hold_s = 2.0;
};

/// fresh[k] && the gate of the comment above at sample k.
std::vector<char> GateDisturbances(const DisturbanceGate& gate,
                                   const Sequence& log,
                                   const std::vector<char>& fresh,
                                   const Eigen::Matrix3d& D_m,
                                   const Eigen::Vector3d& o_m);

struct MagConfig : public ModelConfig {
  accgyro::AccGyroConfig inertial;  ///< its `free` lists the blocks of both tables
  bool repeats_are_held = true;
  bool initial_given = false;  ///< initial.magnetometer: start there, not from the data
  Eigen::Matrix3d initial_gain = Eigen::Matrix3d::Identity();
  Eigen::Vector3d initial_bias = Eigen::Vector3d::Zero();
  double initial_dip = 0.0;  ///< rad
  /// Robust weights on the magnetometer innovations (magnetometer.robust):
  /// field disturbances (a magnet, steel nearby) are outliers of that
  /// channel only; the accelerometer's are model.robust.
  RobustOptions robust;
  /// magnetometer.disturbance_gate: the samples where the calibrated field's
  /// norm is off (GateDisturbances); norm_tolerance 0 turns it off.
  DisturbanceGate gate;
};

MagConfig ParseMagConfig(const ConfigNode& model);

/// Every block of the model: accgyro's, then the magnetometer's.
const BlockTable& MagTable();

/// The misalignment and dip from the body's up direction up[t] and the
/// normalised field h[t] of the same samples (see the file comment, step 3).
struct FieldAlignment {
  bool ok = false;
  std::string why;
  Eigen::Matrix3d U = Eigen::Matrix3d::Identity();  ///< rotation: h = U R^T m_n
  double dip = 0.0;                                 ///< rad
};
FieldAlignment AlignField(const std::vector<Eigen::Vector3d>& up,
                          const std::vector<Eigen::Vector3d>& h);

struct MagSetup {
  std::shared_ptr<MagFilter> filter;
  ParameterLayout layout;
  accgyro::AccGyroSetup inertial;  ///< its filter is filter->inertial
  imu::EllipsoidFit ellipsoid;
  FieldAlignment alignment;
  int fresh_samples = 0;
  int gated_samples = 0;  ///< at the start (GateDisturbances)
  std::string start_note;
  std::string start_warning;  ///< non-empty: said on stderr (the start is a fallback)
};
/// Throws Error naming the log and column when the magnetometer is missing,
/// constant, has too few distinct values or too few fresh samples, or its
/// samples do not determine the ellipsoid.
MagSetup SetUpMagnetometer(const MagConfig& config, std::shared_ptr<const Sequence> log);

void RegisterMagnetometer(ModelRegistry* registry);

}  // namespace magnetometer
}  // namespace pemcal

#endif  // PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_PLUGIN_H_
