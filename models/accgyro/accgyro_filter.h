// The accgyro model as a PredictionErrorCost definition: the full parameter
// vector theta, the data the filter runs over, and the initial state.
//
// theta (kNumParameters = 15), row-major blocks:
//   [0, 9)   accelerometer.gain_misalignment D (dimensionless)
//   [9, 12)  accelerometer.bias b_a (m/s^2)
//   [12, 15) gyroscope.bias b_g (rad/s)
// Sigma_a and Sigma_g are fixed inputs (the rest-period estimates).
//
// Initial state of each part: the tilt that points the calibrated mean
// accelerometer of the part's first rest, D^-1 (y_mean - b_a), up, with
// yaw = 0 (the gauge). It is recomputed from theta on every evaluation, so
// the tilt follows D and b_a and its derivative is part of the gradient
// (THEORY.md section 3.3, cure (i)).
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_

#include <memory>
#include <vector>

#include "framework/ekf.h"
#include "framework/prediction_error_cost.h"
#include "framework/rotation.h"
#include "framework/sequence.h"
#include "framework/small_linear_algebra.h"
#include "models/accgyro/accgyro_model.h"

namespace pemcal {
namespace accgyro {

inline constexpr int kGainOffset = 0;
inline constexpr int kAccBiasOffset = 9;
inline constexpr int kGyroBiasOffset = 12;
inline constexpr int kNumParameters = 15;

template <typename T>
struct AccGyroSystem {
  GyroIntegration<T> process;
  GravityMeasurement<T> measurement;
  Mat3<T> gain_inverse;
  Vec3<T> acc_bias;
  bool gain_invertible;
};

/// One filter run: a range of samples and how its initial tilt is set.
struct FilterPart {
  SampleRange range;
  Eigen::Vector3d initial_acc_mean;  ///< mean raw accelerometer of the part's start (m/s^2)
  double tilt_variance = 1e-6;       ///< P0 roll/pitch variance (rad^2)
};

struct AccGyroFilter {
  std::shared_ptr<const Sequence> log;
  std::vector<FilterPart> parts;
  Eigen::Matrix3d acc_noise_cov = Eigen::Matrix3d::Identity() * 1e-2;   ///< (m/s^2)^2
  Eigen::Matrix3d gyro_noise_cov = Eigen::Matrix3d::Identity() * 1e-4;  ///< (rad/s)^2
  double gravity = 9.81;              ///< m/s^2
  double yaw_variance = 1.0;          ///< P0 yaw variance (rad^2); unobservable
  /// Extra accelerometer variance per sample ((m/s^2)^2), 0 at rest: the
  /// motion-inflated Sigma_a of THEORY.md section 6 item 2. Empty = none.
  std::vector<double> extra_acc_variance;
  EkfOptions ekf;

  // --- PredictionErrorCost definition concept ---
  int NumParameters() const { return kNumParameters; }
  int NumParts() const { return static_cast<int>(parts.size()); }
  SampleRange Part(int p) const { return parts[p].range; }
  const EkfOptions& ekf_options() const { return ekf; }
  const Vec3<double>& Measurement(int k) const { return log->acc[k]; }
  const Vec3<double>& Input(int k) const { return log->gyro[k]; }
  double Period(int k) const { return log->t[k + 1] - log->t[k]; }

  template <typename T>
  AccGyroSystem<T> MakeSystem(const T* theta) const {
    Mat3<T> D;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) D(r, c) = theta[kGainOffset + 3 * r + c];
    }
    const Vec3<T> b_a(theta[kAccBiasOffset], theta[kAccBiasOffset + 1], theta[kAccBiasOffset + 2]);
    const Vec3<T> b_g(theta[kGyroBiasOffset], theta[kGyroBiasOffset + 1],
                      theta[kGyroBiasOffset + 2]);
    Mat3<T> D_inv = Mat3<T>::Identity();
    const bool invertible = Inverse3<T>(D, &D_inv);
    return AccGyroSystem<T>{GyroIntegration<T>(b_g, gyro_noise_cov.cast<T>()),
                            GravityMeasurement<T>(D, b_a, gravity), D_inv, b_a, invertible};
  }

  template <typename T>
  bool InitialState(int p, const AccGyroSystem<T>& s, Quat<T>* q0, Mat3<T>* P0) const {
    if (!s.gain_invertible) return false;
    const Vec3<T> up_b = s.gain_inverse * (parts[p].initial_acc_mean.cast<T>() - s.acc_bias);
    *q0 = TiltFromUp<T>(up_b);
    P0->setZero();
    (*P0)(0, 0) = (*P0)(1, 1) = T(parts[p].tilt_variance);
    (*P0)(2, 2) = T(yaw_variance);
    return true;
  }

  template <typename T>
  Mat3<T> MeasurementNoise(const AccGyroSystem<T>& /*s*/, int k) const {
    Mat3<T> R = acc_noise_cov.cast<T>();
    if (!extra_acc_variance.empty() && extra_acc_variance[k] > 0.0) {
      R += Mat3<T>::Identity() * T(extra_acc_variance[k]);
    }
    return R;
  }
};

using AccGyroCost = PredictionErrorCost<AccGyroFilter>;

/// theta from (D, b_a, b_g).
Eigen::VectorXd PackTheta(const Eigen::Matrix3d& D, const Eigen::Vector3d& b_a,
                          const Eigen::Vector3d& b_g);
/// D from theta.
Eigen::Matrix3d GainOf(const Eigen::VectorXd& theta);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_
