// The magnetometer model with the body's own acceleration as filter states
// (models/imu/body_motion.h): a PredictionErrorCost definition over the same
// set-up as MagFilter (its fresh samples, gate, weights and yaw starts) and
// its accelerometer and gyroscope part, whose filter carries (q_nb, a)
// instead of q_nb.
//
// Channels, as in MagFilter: the accelerometer over the motion state (the
// measurement of accgyro::AccGyroMotionFilter, H 3x6) and the magnetometer
// over it (FieldMeasurement's H in the attitude columns; the field does not
// see a, so H is zero in the last three).
//
// theta is MagFilter's (magnetometer_blocks.h); the motion blocks
// motion.acceleration_log_sd and motion.log_time_constant, at their accgyro
// offsets, set the process of a. The plugin uses this definition instead of
// MagFilter when the inertial filter's body_motion_active is set.
//
// Initial state of each part: MagFilter's attitude (the inertial tilt and the
// yaw from the field); a as in AccGyroMotionFilter (0 with no uncertainty
// when the part starts at rest, else its stationary law).
#ifndef PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_MOTION_FILTER_H_
#define PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_MOTION_FILTER_H_

#include <memory>
#include <optional>
#include <tuple>
#include <utility>

#include "framework/autodiff_objective.h"
#include "framework/prediction_error_cost.h"
#include "models/accgyro/accgyro_motion_filter.h"
#include "models/imu/body_motion.h"
#include "models/magnetometer/magnetometer_filter.h"

namespace pemcal {
namespace magnetometer {

/// FieldMeasurement over the motion state: H = [D_m R^T [m_n]x, 0].
template <typename T>
class MotionFieldMeasurement {
 public:
  using Scalar = T;
  static constexpr int kMeasDim = 3;
  static constexpr int kJacobianColumns = 3;  ///< the field does not see a

  explicit MotionFieldMeasurement(const FieldMeasurement<T>& field) : field_(field) {}

  Vec3<T> Predict(const imu::MotionState<T>& x, Mat<T, 3, 6>* H) const {
    Mat3<T> H_q;
    const Vec3<T> y = field_.Predict(x.q, &H_q);
    H->setZero();
    H->template leftCols<3>() = H_q;
    return y;
  }

 private:
  FieldMeasurement<T> field_;
};

template <typename T>
struct MagMotionSystem {
  MagSystem<T> mag;  ///< MagFilter's system (field, D_m^-1, Sigma_m)
  accgyro::AccGyroMotionSystem<T> motion;
  imu::BodyMotionProcess<T> process;  ///< motion's (the EKF refers to it)
  MotionFieldMeasurement<T> field;
};

struct MagMotionFilter;

/// The magnetometer channel of MagMotionFilter::Channels: MagChannel's
/// samples, availability and noise with the field over the motion state.
template <typename T>
class MagMotionChannel {
 public:
  static constexpr int kMeasDim = 3;
  MagMotionChannel(const MagFilter& filter, const MagMotionSystem<T>& system)
      : channel_(filter, system.mag), system_(system) {}
  bool Available(int k) const { return channel_.Available(k); }
  const Vec3<double>& Measurement(int k) const { return channel_.Measurement(k); }
  const MotionFieldMeasurement<T>& ModelAt(int /*k*/, Vec3<T>* /*storage*/) const {
    return system_.field;
  }
  Mat3<T> Noise(int k) const { return channel_.Noise(k); }

 private:
  MagChannel<T> channel_;
  const MagMotionSystem<T>& system_;
};

struct MagMotionFilter {
  /// The set-up shared with the plugin's MagFilter (a refreeze of its
  /// weights or gate reaches this definition too).
  std::shared_ptr<const MagFilter> base;
  /// The accelerometer channel over the motion state, on base->inertial
  /// (whose `turning` mask must be set).
  accgyro::AccGyroMotionFilter inertial;

  explicit MagMotionFilter(std::shared_ptr<const MagFilter> mag) : base(std::move(mag)) {
    inertial.base = base->inertial;
  }

  // --- PredictionErrorCost definition concept ---
  int NumParameters() const { return base->NumParameters(); }
  int NumParts() const { return base->NumParts(); }
  SampleRange Part(int p) const { return base->Part(p); }
  const EkfOptions& ekf_options() const { return base->ekf_options(); }
  /// The gyroscope sample k and whether sample k + 1 moves.
  Vec<double, 4> Input(int k) const { return inertial.Input(k); }
  double Period(int k) const { return base->Period(k); }

  template <typename T>
  MagMotionSystem<T> MakeSystem(const T* theta) const {
    MagSystem<T> mag = base->MakeSystem(theta);
    const accgyro::AccGyroSystem<T>& in = mag.inertial;
    imu::BodyMotionProcess<T> process(in.process, accgyro::BodyMotionOf(theta));
    imu::MotionGravityMeasurement<T> acc(in.gain, in.acc_bias, inertial.base->gravity);
    accgyro::AccGyroMotionSystem<T> motion{in, process, std::move(acc)};
    const MotionFieldMeasurement<T> field(mag.field);
    return {std::move(mag), std::move(motion), std::move(process), field};
  }

  template <typename T>
  auto Channels(const MagMotionSystem<T>& s) const {
    using AccChannel =
        internal::SingleChannel<accgyro::AccGyroMotionFilter, accgyro::AccGyroMotionSystem<T>, T>;
    return std::make_tuple(AccChannel(inertial, s.motion), MagMotionChannel<T>(*base, s));
  }

  template <typename T>
  bool InitialState(int p,
                    const MagMotionSystem<T>& s,
                    imu::MotionState<T>* x0,
                    Mat<T, 6, 6>* P0) const {
    Mat3<T> P_att;
    if (!base->InitialState(p, s.mag, &x0->q, &P_att)) return false;
    x0->a.setZero();
    P0->setZero();
    P0->template topLeftCorner<3, 3>() = P_att;
    if (inertial.base->turning[base->Part(p).begin]) {
      for (int i = 0; i < 3; ++i) (*P0)(3 + i, 3 + i) = s.process.StationaryVariance()[i];
    }
    return true;
  }

  template <typename T, class Sink>
  bool AuxiliaryCost(const MagMotionSystem<T>& s, T* cost, Sink& sink) const {
    return base->AuxiliaryCost(s.mag, cost, sink);
  }

  /// The inertial model's attitude noise after clipped gyroscope samples.
  template <typename T>
  std::optional<Mat<T, 6, 6>> ExtraProcessNoise(int k, const imu::MotionState<T>& x) const {
    return inertial.ExtraProcessNoise(k, x);
  }
};

using MagMotionCost = PredictionErrorCost<MagMotionFilter>;

}  // namespace magnetometer
}  // namespace pemcal

// The dual-number passes are compiled once, in magnetometer_motion_lanes_*.cc.
PEMCAL_EXTERN_AUTODIFF(pemcal::magnetometer::MagMotionCost)

#endif  // PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_MOTION_FILTER_H_
