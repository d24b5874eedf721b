// The accgyro model as a PredictionErrorCost definition: the full parameter
// vector theta, the data the filter runs over, and the initial state.
//
// theta (kNumParameters = 38), row-major blocks:
//   [0, 9)   accelerometer.gain_misalignment D (dimensionless)
//   [9, 12)  accelerometer.bias b_a (m/s^2)
//   [12, 15) gyroscope.bias b_g (rad/s)
//   [15, 24) gyroscope.gain_misalignment G (dimensionless): y_g = G omega + b_g + v
//   [24, 27) accelerometer.noise_log_sd: log of the diagonal of L_a (Sigma_a = L_a L_a^T)
//   [27, 30) accelerometer.noise_cholesky_offdiag: L_a(1,0), L_a(2,0), L_a(2,1) (m/s^2)
//   [30, 33) gyroscope.noise_log_sd: log diag of L_g (Sigma_g = L_g L_g^T)
//   [33, 36) gyroscope.noise_cholesky_offdiag: L_g(1,0), L_g(2,0), L_g(2,1) (rad/s)
//   [36, 38) initial_tilt: roll/pitch correction (rad), navigation frame, of the
//            first part's initial attitude (used only when estimated)
//   [38, 41) accelerometer.lever_arm r (m, body frame): the accelerometer's
//            position relative to the centre of rotation (accgyro_model.h)
//   [41, 42) accelerometer.motion_noise_log_sd: log s_m (log m/s^2) of the
//            extra accelerometer noise s_m^2 I on the samples outside the
//            detected rests (what a hand's path adds; the estimated form of
//            motion_accel_sigma)
// The Cholesky parameterisation keeps both covariances positive definite for
// every theta.
//
// Initial state of each part: the tilt that points the calibrated mean
// accelerometer of the part's first rest, D^-1 (y_mean - b_a), up, with
// yaw = 0 (the gauge). It is recomputed from theta on every evaluation, so
// the tilt follows D and b_a and its derivative is part of the gradient
// (docs/theory.md section 3.3, cure (i)). When initial_tilt is estimated, the first
// part instead starts at Exp((tilt_x, tilt_y, 0)) (.) q_rest, q_rest that
// same rest-based tilt at the current D, b_a, with a negligible tilt prior:
// the tilt block is a correction that means the same at any D, b_a, so an
// estimate carries over to a fit with other blocks free.
//
// Rest likelihood: on samples at rest the body does not turn, so each
// gyroscope sample there is y_g = b_g + v, v ~ N(0, Sigma_g). These terms,
// 1/2 (r^T Sigma_g^-1 r + log det Sigma_g) with r = y_g - b_g, are added to
// V: they are the information about b_g and Sigma_g that the two-stage
// procedure takes from the rests, now inside one likelihood (docs/theory.md
// section 5.3). They are constant while b_g and Sigma_g are fixed. With
// these terms the gyroscope samples of a rest are used once: the filter holds
// the attitude over steps inside a rest (dt = 0, no process noise) instead of
// integrating the same samples as a random walk.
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
inline constexpr int kGyroGainOffset = 15;
inline constexpr int kAccNoiseLogSdOffset = 24;
inline constexpr int kAccNoiseOffdiagOffset = 27;
inline constexpr int kGyroNoiseLogSdOffset = 30;
inline constexpr int kGyroNoiseOffdiagOffset = 33;
inline constexpr int kTiltOffset = 36;
inline constexpr int kLeverArmOffset = 38;
inline constexpr int kMotionNoiseOffset = 41;
inline constexpr int kNumParameters = 42;

/// Sigma = L L^T from (log diag L, strict lower L) at theta[log_sd], theta[offdiag].
template <typename T>
Mat3<T> CovarianceFromCholesky(const T* log_sd, const T* offdiag) {
  using std::exp;
  Mat3<T> L = Mat3<T>::Zero();
  L(0, 0) = exp(log_sd[0]);
  L(1, 1) = exp(log_sd[1]);
  L(2, 2) = exp(log_sd[2]);
  L(1, 0) = offdiag[0];
  L(2, 0) = offdiag[1];
  L(2, 1) = offdiag[2];
  return L * L.transpose();
}

/// The inverse map: (log diag L, strict lower L) of a positive definite Sigma.
Eigen::Matrix<double, 6, 1> CholeskyParameters(const Eigen::Matrix3d& covariance);

template <typename T>
struct AccGyroSystem {
  GyroIntegration<T> process;
  GravityMeasurement<T> measurement;
  Mat3<T> gain_inverse;
  Vec3<T> acc_bias;
  Vec3<T> gyro_bias;
  Mat3<T> acc_noise_cov;
  Mat3<T> gyro_noise_cov;
  Mat3<T> gyro_noise_chol;  ///< lower Cholesky factor of gyro_noise_cov
  Vec3<T> tilt;
  bool invertible;
  // The lever-arm term (used only when AccGyroFilter::lever_arm_active).
  Mat3<T> gain;                ///< D
  Mat3<T> gyro_gain_inverse;   ///< G^-1
  Vec3<T> lever_arm;           ///< r (m)
  T motion_variance;           ///< s_m^2 ((m/s^2)^2), when motion_noise_active
  /// Per-system parts of the lever-arm noise (LeverArmNoise), when it is on:
  /// D [r]x G^-1 G^-T [r]x^T D^T and G^-1 L_g.
  Mat3<T> slope_noise_shape;
  Mat3<T> rate_noise_factor;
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
  /// The rest estimates (m/s^2)^2 and (rad/s)^2: the start values of the
  /// noise blocks and the scale of the initial tilt prior. The filter itself
  /// uses the covariances in theta.
  Eigen::Matrix3d acc_noise_cov = Eigen::Matrix3d::Identity() * 1e-2;
  Eigen::Matrix3d gyro_noise_cov = Eigen::Matrix3d::Identity() * 1e-4;
  double gravity = 9.81;              ///< m/s^2
  /// Rests whose gyroscope samples enter the rest likelihood.
  std::vector<SampleRange> gyro_rests;
  /// rest_step[k]: the step k -> k+1 lies inside a rest and the attitude is
  /// held (empty: every step integrates the gyroscope).
  std::vector<char> rest_step;
  /// Whether the first part starts from the initial_tilt block.
  bool tilt_estimated = false;
  double yaw_variance = 1.0;          ///< P0 yaw variance (rad^2); unobservable
  /// Extra accelerometer variance per sample ((m/s^2)^2), 0 at rest: the
  /// motion-inflated Sigma_a of docs/theory.md section 6 item 2. Empty = none.
  std::vector<double> extra_acc_variance;
  /// The lever-arm term: on when accelerometer.lever_arm is free or starts
  /// away from zero (off, the filter is the gravity-only one, bit for bit).
  bool lever_arm_active = false;
  /// The estimated motion noise: on when its block is free or starts away
  /// from its default.
  bool motion_noise_active = false;
  /// Per sample: whether the body turns there (outside the detected rests);
  /// at rest w = dw/dt = 0 and the lever-arm term vanishes. Set when the
  /// lever arm or the motion noise is on.
  std::vector<char> turning;
  /// Per sample: local slope d y_g / dt of the raw gyroscope (rad/s^2) and
  /// the variance of each of its components (framework/local_slope.h).
  std::vector<Eigen::Vector3d> gyro_rate_slope;
  std::vector<double> gyro_rate_slope_variance;
  /// Per-sample factor 1/w_k on the accelerometer noise (robust weights of
  /// framework/robust.h, frozen during a minimisation). Empty = all 1.
  std::vector<double> noise_scale;
  EkfOptions ekf;

  // --- PredictionErrorCost definition concept ---
  int NumParameters() const { return kNumParameters; }
  int NumParts() const { return static_cast<int>(parts.size()); }
  SampleRange Part(int p) const { return parts[p].range; }
  const EkfOptions& ekf_options() const { return ekf; }
  const Vec3<double>& Measurement(int k) const { return log->acc[k]; }
  const Vec3<double>& Input(int k) const { return log->gyro[k]; }
  /// t[k+1] - t[k]; 0 for a step inside a rest when the attitude is held
  /// there (the body does not turn, so the gyroscope is not integrated).
  double Period(int k) const {
    if (!rest_step.empty() && rest_step[k]) return 0.0;
    return log->t[k + 1] - log->t[k];
  }

  template <typename T>
  AccGyroSystem<T> MakeSystem(const T* theta) const {
    using std::exp;
    Mat3<T> D, G;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        D(r, c) = theta[kGainOffset + 3 * r + c];
        G(r, c) = theta[kGyroGainOffset + 3 * r + c];
      }
    }
    const Vec3<T> b_a(theta[kAccBiasOffset], theta[kAccBiasOffset + 1], theta[kAccBiasOffset + 2]);
    const Vec3<T> b_g(theta[kGyroBiasOffset], theta[kGyroBiasOffset + 1],
                      theta[kGyroBiasOffset + 2]);
    const Mat3<T> Sigma_a =
        CovarianceFromCholesky<T>(theta + kAccNoiseLogSdOffset, theta + kAccNoiseOffdiagOffset);
    const Mat3<T> Sigma_g =
        CovarianceFromCholesky<T>(theta + kGyroNoiseLogSdOffset, theta + kGyroNoiseOffdiagOffset);
    Mat3<T> L_g;
    CholeskyLower<T, 3>(Sigma_g, &L_g);
    Mat3<T> D_inv = Mat3<T>::Identity(), G_inv = Mat3<T>::Identity();
    const bool invertible = Inverse3<T>(D, &D_inv) && Inverse3<T>(G, &G_inv);
    const Vec3<T> tilt(theta[kTiltOffset], theta[kTiltOffset + 1], T(0));
    const Vec3<T> r(theta[kLeverArmOffset], theta[kLeverArmOffset + 1],
                    theta[kLeverArmOffset + 2]);
    Mat3<T> slope_noise_shape = Mat3<T>::Zero(), rate_noise_factor = Mat3<T>::Zero();
    if (lever_arm_active) {
      const Mat3<T> A = D * SkewTimes(r, G_inv);  // D [r]x G^-1
      slope_noise_shape = A * A.transpose();
      rate_noise_factor = G_inv * L_g;
    }
    return AccGyroSystem<T>{GyroIntegration<T>(b_g, G_inv, Sigma_g),
                            GravityMeasurement<T>(D, b_a, gravity),
                            D_inv,
                            b_a,
                            b_g,
                            Sigma_a,
                            Sigma_g,
                            L_g,
                            tilt,
                            invertible,
                            D,
                            G_inv,
                            r,
                            motion_noise_active ? T(exp(T(2.0) * theta[kMotionNoiseOffset]))
                                                : T(0.0),
                            slope_noise_shape,
                            rate_noise_factor};
  }

  /// Whether sample k carries the lever-arm term.
  bool LeverArmAt(int k) const { return lever_arm_active && turning[k]; }

  /// w = G^-1 (y_g - b_g) and dw/dt = G^-1 d y_g / dt at sample k (b_g is
  /// constant, so it drops out of the slope).
  template <typename T>
  void BodyRates(const AccGyroSystem<T>& s, int k, Vec3<T>* omega, Vec3<T>* alpha) const {
    const Vec3<T> rate = log->gyro[k].template cast<T>() - s.gyro_bias;
    const Vec3<double>& slope = gyro_rate_slope[k];
    for (int i = 0; i < 3; ++i) {
      (*omega)[i] = Dot3(s.gyro_gain_inverse.row(i), rate);
      (*alpha)[i] = Dot3(s.gyro_gain_inverse.row(i), slope);
    }
  }

  /// The measurement model of sample k: gravity, plus D a_r on turning
  /// samples when the lever arm is on. `offset` is storage for D a_r.
  template <typename T>
  OffsetMeasurement<T, GravityMeasurement<T>> MeasurementAt(const AccGyroSystem<T>& s, int k,
                                                            Vec3<T>* offset) const {
    if (!LeverArmAt(k)) return {s.measurement, nullptr};
    Vec3<T> omega, alpha;
    BodyRates(s, k, &omega, &alpha);
    const Vec3<T> a = LeverArmAcceleration<T>(omega, alpha, s.lever_arm);
    for (int i = 0; i < 3; ++i) (*offset)[i] = Dot3(s.gain.row(i), a);
    return {s.measurement, offset};
  }

  template <typename T>
  bool InitialState(int p, const AccGyroSystem<T>& s, Quat<T>* q0, Mat3<T>* P0) const {
    if (!s.invertible) return false;
    P0->setZero();
    (*P0)(2, 2) = T(yaw_variance);
    const Vec3<T> up_b = s.gain_inverse * (parts[p].initial_acc_mean.cast<T>() - s.acc_bias);
    *q0 = TiltFromUp<T>(up_b);
    if (p == 0 && tilt_estimated) {
      *q0 = ExpQuat<T>(s.tilt) * *q0;
      (*P0)(0, 0) = (*P0)(1, 1) = T(1e-12);
      return true;
    }
    (*P0)(0, 0) = (*P0)(1, 1) = T(parts[p].tilt_variance);
    return true;
  }

  template <typename T>
  Mat3<T> MeasurementNoise(const AccGyroSystem<T>& s, int k) const {
    Mat3<T> R = NominalMeasurementNoise(s, k);
    if (!noise_scale.empty() && noise_scale[k] != 1.0) R *= T(noise_scale[k]);
    return R;
  }

  /// The measurement noise before the robust weight: Sigma_a, the motion
  /// inflation and the lever-arm term's noise.
  template <typename T>
  Mat3<T> NominalMeasurementNoise(const AccGyroSystem<T>& s, int k) const {
    Mat3<T> R = s.acc_noise_cov;
    if (!extra_acc_variance.empty() && extra_acc_variance[k] > 0.0) {
      R += Mat3<T>::Identity() * T(extra_acc_variance[k]);
    }
    if (LeverArmAt(k)) R += LeverArmNoise(s, k);
    if (motion_noise_active && turning[k]) {
      for (int i = 0; i < 3; ++i) R(i, i) += s.motion_variance;
    }
    return R;
  }

  /// Covariance of the lever-arm term's error D (alpha~ x r + J w~): the
  /// slope's error alpha~ = G^-1 (slope error), variance c_k per component
  /// of the raw slope, and the rate noise w~ = G^-1 v, v ~ N(0, Sigma_g),
  /// through J = d (w x (w x r)) / d w. The two are taken as independent:
  ///   c_k D [r]x G^-1 G^-T [r]x^T D^T + (D J G^-1 L_g)(D J G^-1 L_g)^T,
  /// the first factor per system (slope_noise_shape), J per sample.
  template <typename T>
  Mat3<T> LeverArmNoise(const AccGyroSystem<T>& s, int k) const {
    Vec3<T> omega, alpha;
    BodyRates(s, k, &omega, &alpha);
    const Mat3<T> B =
        s.gain * (CentripetalRateJacobian<T>(omega, s.lever_arm) * s.rate_noise_factor);
    Mat3<T> M;
    const double c = gyro_rate_slope_variance[k];
    for (int j = 0; j < 3; ++j) {
      for (int i = j; i < 3; ++i) {
        M(i, j) = s.slope_noise_shape(i, j) * c + Dot3(B.row(i), B.row(j));
        M(j, i) = M(i, j);
      }
    }
    return M;
  }

  /// [r]x A for a 3x3 A.
  template <typename T>
  static Mat3<T> SkewTimes(const Vec3<T>& r, const Mat3<T>& A) {
    Mat3<T> out;
    for (int j = 0; j < 3; ++j) {
      const Vec3<T> c = A.col(j);
      out.col(j) = Cross3(r, c);
    }
    return out;
  }

  /// The rest likelihood (see the file comment); each rest sample is passed
  /// to the sink's Auxiliary() as an innovation with S = Sigma_g.
  template <typename T, class Sink>
  bool AuxiliaryCost(const AccGyroSystem<T>& s, T* cost, Sink& sink) const {
    using std::log;
    Innovation<T, 3> inn;
    inn.S = s.gyro_noise_cov;
    inn.L = s.gyro_noise_chol;
    inn.log_det_S = T(2.0) * (log(inn.L(0, 0)) + log(inn.L(1, 1)) + log(inn.L(2, 2)));
    T sum = T(0);
    for (const SampleRange& r : gyro_rests) {
      for (int k = r.begin; k < r.end; ++k) {
        inn.e = this->log->gyro[k].template cast<T>() - s.gyro_bias;
        inn.whitened = SolveLower<T, 3, 1>(inn.L, inn.e);
        inn.mahalanobis2 = inn.whitened.squaredNorm();
        sum += T(0.5) * (inn.mahalanobis2 + inn.log_det_S);
        sink.Auxiliary(k, inn);
      }
    }
    *cost += sum;
    return IsFiniteAll(sum);
  }
};

using AccGyroCost = PredictionErrorCost<AccGyroFilter>;

/// theta from (D, b_a, b_g), with G = I, the given noise covariances and no
/// tilt correction.
Eigen::VectorXd PackTheta(const Eigen::Matrix3d& D, const Eigen::Vector3d& b_a,
                          const Eigen::Vector3d& b_g,
                          const Eigen::Matrix3d& acc_noise_cov = Eigen::Matrix3d::Identity() * 1e-2,
                          const Eigen::Matrix3d& gyro_noise_cov = Eigen::Matrix3d::Identity() * 1e-4,
                          const Eigen::Matrix3d& G = Eigen::Matrix3d::Identity());
/// D from theta.
Eigen::Matrix3d GainOf(const Eigen::VectorXd& theta);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_
