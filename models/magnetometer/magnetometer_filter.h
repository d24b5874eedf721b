// The magnetometer model (Kok and Schon) as a PredictionErrorCost definition
// with two channels: the accgyro model's accelerometer (channel 0, as it is
// in models/accgyro/accgyro_filter.h) and the magnetometer (channel 1), in
// one EKF driven by the gyroscope (docs/theory.md section 7):
//
//   y_m,t = D_m R(q_t)^T m_n + o_m + e_m,t,   e_m ~ N(0, Sigma_m),
//   m_n = (cos delta, 0, sin delta),
//   H_m = D_m R~^T [m_n]x   (left error state, like the accelerometer's).
//
// Frames: n is north-west-up with x along the horizontal field (magnetic
// north); the accelerometer alone leaves yaw unobservable, the magnetometer
// fixes it. The initial yaw of each part is the one that puts the
// calibrated horizontal field of the part's first rest (or first 0.1 s)
// along +x, recomputed from theta on every evaluation (like the tilt), with
// a prior variance from the magnetometer noise of that mean.
//
// Availability: the magnetometer channel is updated only where its sample
// is fresh (framework/availability.h): a sensor that holds its last value
// between its own samples is not counted several times; and not where the
// disturbance gate (magnetometer_plugin.h) sets it aside.
#ifndef PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_FILTER_H_
#define PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_FILTER_H_

#include <cmath>
#include <memory>
#include <optional>
#include <tuple>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/prediction_error_cost.h"
#include "framework/rotation.h"
#include "framework/small_linear_algebra.h"
#include "framework/spd_parameters.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/magnetometer/magnetometer_blocks.h"

namespace pemcal {
namespace magnetometer {

/// y_m = D_m R(q)^T m_n + o_m and H = D_m R^T [m_n]x.
template <typename T>
class FieldMeasurement {
 public:
  using Scalar = T;
  static constexpr int kMeasDim = 3;

  FieldMeasurement(const Mat3<T>& gain, const Vec3<T>& bias, const Vec3<T>& field_n)
      : gain_(gain), bias_(bias), field_n_(field_n) {}

  Vec3<T> Predict(const Quat<T>& q_nb, Mat3<T>* H) const {
    const Mat3<T> R = RotationMatrix<T>(q_nb);
    const Vec3<T> m_b = R.transpose() * field_n_;
    // R^T [m_n]x = [R^T m_n]x R^T = [m_b]x R^T.
    const Mat3<T> J = SkewTimes<T>(m_b, Mat3<T>(R.transpose()));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) (*H)(i, j) = Dot3(gain_.row(i), J.col(j));
    }
    Vec3<T> y;
    for (int i = 0; i < 3; ++i) y[i] = Dot3(gain_.row(i), m_b) + bias_[i];
    return y;
  }

 private:
  Mat3<T> gain_;
  Vec3<T> bias_;
  Vec3<T> field_n_;
};

template <typename T>
struct MagSystem {
  imu::GyroIntegration<T> process;  ///< the inertial system's (the EKF refers to it)
  accgyro::AccGyroSystem<T> inertial;
  FieldMeasurement<T> field;
  Mat3<T> mag_gain_inverse;  ///< D_m^-1
  Vec3<T> mag_bias;
  Mat3<T> mag_noise_cov;  ///< Sigma_m
  bool invertible;
};

/// The start of each part's yaw: the mean magnetometer sample over the
/// part's first rest (or first 0.1 s) and the yaw variance that mean gives.
struct MagPart {
  bool has_mean = false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double yaw_variance = 1.0;  ///< rad^2
};

struct MagFilter;

/// The magnetometer channel of MagFilter::Channels.
template <typename T>
class MagChannel {
 public:
  static constexpr int kMeasDim = 3;
  MagChannel(const MagFilter& filter, const MagSystem<T>& system)
      : filter_(filter), system_(system) {}
  bool Available(int k) const;
  const Vec3<double>& Measurement(int k) const;
  const FieldMeasurement<T>& ModelAt(int /*k*/, Vec3<T>* /*storage*/) const {
    return system_.field;
  }
  Mat3<T> Noise(int k) const;

 private:
  const MagFilter& filter_;
  const MagSystem<T>& system_;
};

struct MagFilter {
  /// The accelerometer + gyroscope part, exactly as the accgyro model runs
  /// it (its parts, rests, lever arm, motion noise, weights).
  std::shared_ptr<accgyro::AccGyroFilter> inertial;
  /// fresh[k]: sample k of the magnetometer is a new value.
  std::vector<char> fresh;
  /// disturbed[k]: that value sees another field and is set aside (the
  /// disturbance gate, frozen during a minimisation). Empty = none.
  std::vector<char> disturbed;
  std::vector<MagPart> parts;  ///< one per inertial part
  /// Per-sample factor 1/w_k on Sigma_m (robust weights, frozen during a
  /// minimisation). Empty = all 1.
  std::vector<double> noise_scale;

  // --- PredictionErrorCost definition concept ---
  int NumParameters() const { return kNumParameters; }
  int NumParts() const { return inertial->NumParts(); }
  SampleRange Part(int p) const { return inertial->Part(p); }
  const EkfOptions& ekf_options() const { return inertial->ekf_options(); }
  const Vec3<double>& Input(int k) const { return inertial->Input(k); }
  double Period(int k) const { return inertial->Period(k); }
  const Sequence& log() const { return *inertial->log; }

  template <typename T>
  MagSystem<T> MakeSystem(const T* theta) const {
    using std::cos;
    using std::sin;
    accgyro::AccGyroSystem<T> in = inertial->MakeSystem(theta);
    const Mat3<T> D_m = BlockMatrix<3, 3>(theta, kMagGainOffset);
    const Vec3<T> o_m = BlockVector<3>(theta, kMagBiasOffset);
    const T delta = theta[kDipOffset];
    const Vec3<T> m_n(cos(delta), T(0), sin(delta));
    const Mat3<T> Sigma_m =
        CovarianceFromCholesky<3>(theta + kMagNoiseLogSdOffset, theta + kMagNoiseOffdiagOffset);
    Mat3<T> D_m_inv = Mat3<T>::Identity();
    const bool invertible = in.invertible && Inverse3<T>(D_m, &D_m_inv);
    imu::GyroIntegration<T> process = in.process;
    return MagSystem<T>{std::move(process),
                        std::move(in),
                        FieldMeasurement<T>(D_m, o_m, m_n),
                        D_m_inv,
                        o_m,
                        Sigma_m,
                        invertible};
  }

  template <typename T>
  auto Channels(const MagSystem<T>& s) const {
    using AccChannel =
        internal::SingleChannel<accgyro::AccGyroFilter, accgyro::AccGyroSystem<T>, T>;
    return std::make_tuple(AccChannel(*inertial, s.inertial), MagChannel<T>(*this, s));
  }

  /// The inertial model's initial state, turned about the vertical so that
  /// the calibrated horizontal field of the part's start points along +x.
  template <typename T>
  bool InitialState(int p, const MagSystem<T>& s, Quat<T>* q0, Mat3<T>* P0) const {
    using std::atan2;
    if (!s.invertible || !inertial->InitialState(p, s.inertial, q0, P0)) return false;
    const MagPart& mp = parts[p];
    if (!mp.has_mean) return true;  // yaw 0 with the inertial model's loose prior
    const Vec3<T> field_b = s.mag_gain_inverse * (mp.mean.cast<T>() - s.mag_bias);
    const Vec3<T> field_n = RotationMatrix<T>(*q0) * field_b;
    const T yaw = atan2(field_n[1], field_n[0]);
    *q0 = ExpQuat<T>(Vec3<T>(T(0), T(0), -yaw)) * *q0;
    (*P0)(2, 2) = T(mp.yaw_variance);
    return true;
  }

  template <typename T, class Sink>
  bool AuxiliaryCost(const MagSystem<T>& s, T* cost, Sink& sink) const {
    return inertial->AuxiliaryCost(s.inertial, cost, sink);
  }

  /// The inertial model's attitude noise after clipped gyroscope samples.
  template <typename T>
  std::optional<Mat3<T>> ExtraProcessNoise(int k, const Quat<T>& q) const {
    return inertial->ExtraProcessNoise(k, q);
  }
};

template <typename T>
bool MagChannel<T>::Available(int k) const {
  return filter_.fresh[k] != 0 && (filter_.disturbed.empty() || filter_.disturbed[k] == 0);
}
template <typename T>
const Vec3<double>& MagChannel<T>::Measurement(int k) const {
  return filter_.log().mag[k];
}
template <typename T>
Mat3<T> MagChannel<T>::Noise(int k) const {
  if (filter_.noise_scale.empty() || filter_.noise_scale[k] == 1.0) return system_.mag_noise_cov;
  Mat3<T> R = system_.mag_noise_cov;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) R(i, j) *= filter_.noise_scale[k];
  }
  return R;
}

using MagCost = PredictionErrorCost<MagFilter>;

}  // namespace magnetometer
}  // namespace pemcal

PEMCAL_EXTERN_AUTODIFF(pemcal::magnetometer::MagCost)

#endif  // PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_FILTER_H_
