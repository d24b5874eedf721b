// The accgyro model as a PredictionErrorCost definition: the full parameter
// vector theta, the data the filter runs over, and the initial state.
//
// theta (kNumParameters = 45): the blocks of accgyro_blocks.h, in order; the
// two noise covariances are Cholesky-parameterised (framework/spd_parameters.h).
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
// Rest likelihood (models/imu/rest_likelihood.h): the gyroscope samples of
// the rests enter V as y_g = b_g + v; the filter holds the attitude over
// steps inside a rest (dt = 0, no process noise) instead of integrating the
// same samples as a random walk, so each is used once.
//
// Held runs (framework/held_runs.h): the samples of a rest after its first
// EkfOptions::rest_batching_prefix enter the cost and Fisher passes through
// their mean and scatter (HeldRunEnd), and so do the rests' gyroscope terms.
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_

#include <memory>
#include <optional>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/block_table.h"
#include "framework/ekf.h"
#include "framework/prediction_error_cost.h"
#include "framework/rotation.h"
#include "framework/sequence.h"
#include "framework/small_linear_algebra.h"
#include "framework/spd_parameters.h"
#include "models/accgyro/accgyro_blocks.h"
#include "models/accgyro/accgyro_model.h"
#include "models/imu/rest_likelihood.h"

namespace pemcal {
namespace accgyro {

/// The accelerometer noise variance of a sample left out (a knock, a clipped
/// reading), (m/s^2)^2: an s.d.
/// of 1,000 m/s^2, beyond any accelerometer's range, so that the sample
/// weighs nothing (its NIS is about 0 and its log det S does not depend on
/// the parameters to any precision that matters).
inline constexpr double kLeftOutVariance = 1e6;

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
  Mat3<T> gain;               ///< D
  Mat3<T> gyro_gain_inverse;  ///< G^-1
  Vec3<T> lever_arm;          ///< r (m)
  T motion_variance;          ///< s_m^2 ((m/s^2)^2), when motion_noise_active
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
  double gravity = 9.81;  ///< m/s^2
  /// Rests whose gyroscope samples enter the rest likelihood.
  std::vector<SampleRange> gyro_rests;
  /// rest_step[k]: the step k -> k+1 lies inside a rest and the attitude is
  /// held (empty: every step integrates the gyroscope).
  std::vector<char> rest_step;
  /// Whether the first part starts from the initial_tilt block.
  bool tilt_estimated = false;
  double yaw_variance = 1.0;  ///< P0 yaw variance (rad^2); unobservable
  /// Extra accelerometer variance per sample ((m/s^2)^2), 0 at rest: the
  /// motion-inflated Sigma_a of docs/theory.md section 6 item 2. Empty = none.
  std::vector<double> extra_acc_variance;
  /// Per sample: the accelerometer sample is left out, its noise is
  /// kLeftOutVariance: a knock inside a rest (framework/stationary.h) or a
  /// clipped reading (framework/saturation.h). Empty = none.
  std::vector<char> left_out;
  /// Per sample: the attitude variance (rad^2) about each body axis that a
  /// clipped gyroscope reading adds to the step from it (framework/
  /// saturation.h; accgyro_plugin.cc says how much). Empty = none.
  std::vector<Eigen::Vector3d> clip_variance;
  /// The lever-arm term: on when accelerometer.lever_arm is free or starts
  /// away from zero (off, the filter is the gravity-only one, bit for bit).
  bool lever_arm_active = false;
  /// The estimated motion noise: on when its block is free or starts away
  /// from its default.
  bool motion_noise_active = false;
  /// The body's acceleration as filter states (models/imu/body_motion.h,
  /// accgyro_motion_filter.h): on when a motion block is free or starts
  /// given. The filter of this definition never carries them.
  bool body_motion_active = false;
  /// Per sample: whether the body turns there (outside the detected rests);
  /// at rest w = dw/dt = 0 and the lever-arm term vanishes. Set when the
  /// lever arm, the motion noise or the body motion is on.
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
    const Mat3<T> D = BlockMatrix<3, 3>(theta, kGainOffset);
    const Mat3<T> G = BlockMatrix<3, 3>(theta, kGyroGainOffset);
    const Vec3<T> b_a = BlockVector<3>(theta, kAccBiasOffset);
    const Vec3<T> b_g = BlockVector<3>(theta, kGyroBiasOffset);
    const Mat3<T> Sigma_a =
        CovarianceFromCholesky<3>(theta + kAccNoiseLogSdOffset, theta + kAccNoiseOffdiagOffset);
    const Mat3<T> Sigma_g =
        CovarianceFromCholesky<3>(theta + kGyroNoiseLogSdOffset, theta + kGyroNoiseOffdiagOffset);
    Mat3<T> L_g;
    CholeskyLower<T, 3>(Sigma_g, &L_g);
    Mat3<T> D_inv = Mat3<T>::Identity(), G_inv = Mat3<T>::Identity();
    const bool invertible = Inverse3<T>(D, &D_inv) && Inverse3<T>(G, &G_inv);
    const Vec3<T> tilt(theta[kTiltOffset], theta[kTiltOffset + 1], T(0));
    const Vec3<T> r = BlockVector<3>(theta, kLeverArmOffset);
    Mat3<T> slope_noise_shape = Mat3<T>::Zero(), rate_noise_factor = Mat3<T>::Zero();
    if (lever_arm_active) {
      const Mat3<T> A = D * SkewTimes(r, G_inv);  // D [r]x G^-1
      slope_noise_shape = A * A.transpose();
      rate_noise_factor = G_inv * L_g;
    }
    return AccGyroSystem<T>{
        GyroIntegration<T>(b_g, G_inv, Sigma_g),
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
        motion_noise_active ? T(exp(T(2.0) * theta[kMotionNoiseOffset])) : T(0.0),
        slope_noise_shape,
        rate_noise_factor};
  }

  /// The held run that starts at sample k (framework/held_runs.h): the
  /// samples after k inside the same rest (attitude held) whose
  /// accelerometer model and noise are those of k. k + 1 when k is not in a
  /// rest.
  int HeldRunEnd(int k) const {
    const int n = static_cast<int>(rest_step.size());
    int e = k + 1;
    if (LeverArmAt(k)) return e;
    while (e < n && rest_step[e - 1] && SameNoiseAs(k, e)) ++e;
    return e;
  }
  /// Whether sample i has the accelerometer model and noise of sample k.
  bool SameNoiseAs(int k, int i) const {
    if (LeverArmAt(i)) return false;
    if (!extra_acc_variance.empty() && extra_acc_variance[i] != extra_acc_variance[k]) {
      return false;
    }
    if (!noise_scale.empty() && noise_scale[i] != noise_scale[k]) return false;
    if (!left_out.empty() && left_out[i] != left_out[k]) return false;
    return !motion_noise_active || turning[i] == turning[k];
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
  OffsetMeasurement<T, GravityMeasurement<T>> MeasurementAt(const AccGyroSystem<T>& s,
                                                            int k,
                                                            Vec3<T>* offset) const {
    return {s.measurement, LeverArmOffset(s, k, offset)};
  }

  /// D a_r of sample k into *offset when it carries the lever-arm term
  /// (returns offset), else nullptr.
  template <typename T>
  const Vec3<T>* LeverArmOffset(const AccGyroSystem<T>& s, int k, Vec3<T>* offset) const {
    if (!LeverArmAt(k)) return nullptr;
    Vec3<T> omega, alpha;
    BodyRates(s, k, &omega, &alpha);
    const Vec3<T> a = LeverArmAcceleration<T>(omega, alpha, s.lever_arm);
    for (int i = 0; i < 3; ++i) (*offset)[i] = Dot3(s.gain.row(i), a);
    return offset;
  }

  /// The clip noise of step k (PredictionErrorCost's ExtraProcessNoise): the
  /// body-axis variances v of clip_variance[k] in the navigation frame,
  /// sum_i v_i (R e_i)(R e_i)^T with R = R(q_nb) (the error state is the
  /// navigation-frame deviation).
  template <typename T>
  std::optional<Mat3<T>> ExtraProcessNoise(int k, const Quat<T>& q) const {
    if (clip_variance.empty() || clip_variance[k].isZero()) return std::nullopt;
    const Mat3<T> R = RotationMatrix<T>(q);
    const Eigen::Vector3d& v = clip_variance[k];
    Mat3<T> Q;
    for (int j = 0; j < 3; ++j) {
      for (int i = j; i < 3; ++i) {
        Q(i, j) = R(i, 0) * R(j, 0) * v[0] + R(i, 1) * R(j, 1) * v[1] + R(i, 2) * R(j, 2) * v[2];
        Q(j, i) = Q(i, j);
      }
    }
    return Q;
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
    if (!noise_scale.empty() && noise_scale[k] != 1.0) {
      for (int j = 0; j < 3; ++j) {
        for (int i = 0; i < 3; ++i) R(i, j) *= noise_scale[k];  // a double factor: no lanes
      }
    }
    return R;
  }

  /// The measurement noise before the robust weight: Sigma_a, the motion
  /// inflation and the lever-arm term's noise.
  template <typename T>
  Mat3<T> NominalMeasurementNoise(const AccGyroSystem<T>& s, int k) const {
    Mat3<T> R = s.acc_noise_cov;
    if (!extra_acc_variance.empty() && extra_acc_variance[k] > 0.0) {
      // The diagonal only, with a double: the same numbers as adding
      // I * T(v), without 9 dual-number products per sample.
      for (int i = 0; i < 3; ++i) R(i, i) += extra_acc_variance[k];
    }
    if (!left_out.empty() && left_out[k]) {
      for (int i = 0; i < 3; ++i) R(i, i) += kLeftOutVariance;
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

  /// The rest likelihood (see the file comment); each rest sample is passed
  /// to the sink's Auxiliary() as an innovation with S = Sigma_g.
  template <typename T, class Sink>
  bool AuxiliaryCost(const AccGyroSystem<T>& s, T* cost, Sink& sink) const {
    return imu::GyroRestLikelihood(*log,
                                   gyro_rests,
                                   s.gyro_bias,
                                   s.gyro_noise_cov,
                                   s.gyro_noise_chol,
                                   ekf.rest_batching,
                                   cost,
                                   sink);
  }
};

using AccGyroCost = PredictionErrorCost<AccGyroFilter>;

/// theta from (D, b_a, b_g), with G = I, the given noise covariances and no
/// tilt correction.
Eigen::VectorXd PackTheta(const Eigen::Matrix3d& D,
                          const Eigen::Vector3d& b_a,
                          const Eigen::Vector3d& b_g,
                          const Eigen::Matrix3d& acc_noise_cov = Eigen::Matrix3d::Identity() * 1e-2,
                          const Eigen::Matrix3d& gyro_noise_cov = Eigen::Matrix3d::Identity() *
                                                                  1e-4,
                          const Eigen::Matrix3d& G = Eigen::Matrix3d::Identity());
/// D from theta.
Eigen::Matrix3d GainOf(const Eigen::VectorXd& theta);

}  // namespace accgyro
}  // namespace pemcal

// The dual-number passes are compiled once, in accgyro_lanes_*.cc.
PEMCAL_EXTERN_AUTODIFF(pemcal::accgyro::AccGyroCost)

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_FILTER_H_
