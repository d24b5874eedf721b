// The accgyro model with the body's own acceleration as filter states
// (models/imu/body_motion.h): a PredictionErrorCost definition over the same
// set-up as AccGyroFilter (its rests, parts, left-out samples, lever arm,
// noise and rest likelihood), whose filter carries (q_nb, a) instead of q_nb.
//
// theta is AccGyroFilter's (accgyro_blocks.h); the motion blocks
// motion.acceleration_log_sd (log s_h, log s_v) and motion.log_time_constant
// (log tau) set the process of a. The plugin uses this definition instead of
// AccGyroFilter when AccGyroFilter::body_motion_active.
//
// Initial state of each part: AccGyroFilter's attitude; a = 0 with no
// uncertainty when the part starts at rest, else a ~ N(0, stationary
// variance) (a log that starts in motion).
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_MOTION_FILTER_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_MOTION_FILTER_H_

#include <memory>
#include <optional>

#include "framework/autodiff_objective.h"
#include "framework/prediction_error_cost.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/imu/body_motion.h"

namespace pemcal {
namespace accgyro {

template <typename T>
struct AccGyroMotionSystem {
  AccGyroSystem<T> inertial;
  imu::BodyMotionProcess<T> process;
  imu::MotionGravityMeasurement<T> measurement;
};

/// The motion parameters of theta (accgyro_blocks.h).
template <typename T>
imu::BodyMotionParameters<T> BodyMotionOf(const T* theta) {
  using std::exp;
  return {exp(theta[kBodyMotionSdOffset]),
          exp(theta[kBodyMotionSdOffset + 1]),
          exp(theta[kBodyMotionTimeOffset])};
}

struct AccGyroMotionFilter {
  /// The set-up shared with the plugin's AccGyroFilter (a refreeze of its
  /// weights reaches this definition too). Its `turning` mask must be set.
  std::shared_ptr<const AccGyroFilter> base;

  // --- PredictionErrorCost definition concept ---
  int NumParameters() const { return base->NumParameters(); }
  int NumParts() const { return base->NumParts(); }
  SampleRange Part(int p) const { return base->Part(p); }
  const EkfOptions& ekf_options() const { return base->ekf_options(); }
  const Vec3<double>& Measurement(int k) const { return base->Measurement(k); }
  /// The gyroscope sample k and whether sample k + 1 moves.
  Vec<double, 4> Input(int k) const {
    const Vec3<double>& g = base->Input(k);
    const int next = k + 1 < static_cast<int>(base->turning.size()) ? k + 1 : k;
    return Vec<double, 4>(g[0], g[1], g[2], base->turning[next] ? 1.0 : 0.0);
  }
  double Period(int k) const { return base->Period(k); }
  int HeldRunEnd(int k) const { return base->HeldRunEnd(k); }

  template <typename T>
  AccGyroMotionSystem<T> MakeSystem(const T* theta) const {
    AccGyroSystem<T> inertial = base->MakeSystem(theta);
    imu::BodyMotionProcess<T> process(inertial.process, BodyMotionOf(theta));
    imu::MotionGravityMeasurement<T> measurement(inertial.gain, inertial.acc_bias, base->gravity);
    return {std::move(inertial), std::move(process), std::move(measurement)};
  }

  template <typename T>
  OffsetMeasurement<T, imu::MotionGravityMeasurement<T>> MeasurementAt(
      const AccGyroMotionSystem<T>& s, int k, Vec3<T>* offset) const {
    return {s.measurement, base->LeverArmOffset(s.inertial, k, offset)};
  }

  template <typename T>
  std::optional<Mat<T, 6, 6>> ExtraProcessNoise(int k, const imu::MotionState<T>& x) const {
    const std::optional<Mat3<T>> Q = base->ExtraProcessNoise(k, x.q);
    if (!Q) return std::nullopt;
    Mat<T, 6, 6> out = Mat<T, 6, 6>::Zero();
    out.template topLeftCorner<3, 3>() = *Q;
    return out;
  }

  template <typename T>
  bool InitialState(int p,
                    const AccGyroMotionSystem<T>& s,
                    imu::MotionState<T>* x0,
                    Mat<T, 6, 6>* P0) const {
    Mat3<T> P_att;
    if (!base->InitialState(p, s.inertial, &x0->q, &P_att)) return false;
    x0->a.setZero();
    P0->setZero();
    P0->template topLeftCorner<3, 3>() = P_att;
    if (base->turning[base->Part(p).begin]) {
      for (int i = 0; i < 3; ++i) (*P0)(3 + i, 3 + i) = s.process.StationaryVariance()[i];
    }
    return true;
  }

  template <typename T>
  Mat3<T> MeasurementNoise(const AccGyroMotionSystem<T>& s, int k) const {
    return base->MeasurementNoise(s.inertial, k);
  }

  template <typename T, class Sink>
  bool AuxiliaryCost(const AccGyroMotionSystem<T>& s, T* cost, Sink& sink) const {
    return base->AuxiliaryCost(s.inertial, cost, sink);
  }
};

using AccGyroMotionCost = PredictionErrorCost<AccGyroMotionFilter>;

}  // namespace accgyro
}  // namespace pemcal

// The dual-number passes are compiled once, in accgyro_motion_lanes_*.cc.
PEMCAL_EXTERN_AUTODIFF(pemcal::accgyro::AccGyroMotionCost)

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_MOTION_FILTER_H_
