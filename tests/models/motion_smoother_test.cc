// The Rauch-Tung-Striebel smoother over the body-motion states
// (models/imu/motion_smoother.h): its backward pass against the batch
// solution of a linear toy with rests (where P_p is singular), and on
// simulated hand-held logs through the accgyro plugin: closer to the truth
// than the filtered attitude while the body moves, equal to it at the end of
// each part, and the 3-state smoother of attitude_trace.h when the motion
// vanishes.
#include "models/imu/motion_smoother.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "apps/pemcal/commands.h"
#include "framework/rotation.h"
#include "models/accgyro/accgyro_motion.h"
#include "models/accgyro/accgyro_motion_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using imu::motion_internal::MotionSample;
using Mat6 = Mat<double, 6, 6>;
using Vec6 = Vec<double, 6>;

// A linear toy in the smoother's coordinates: the attitude turns about z
// only (rotations about one axis compose by adding angles, so (+) and (-)
// are exactly linear there), eta_x and eta_y are random walks nothing
// measures (their means stay 0), and a is a Singer process that rests
// (a = 0 exactly) on samples 10-17 and 30-39. y = H x + v couples the yaw
// with a_x and a_z.
struct Toy {
  static constexpr int kN = 40;
  static constexpr double kPhi = 0.716531310573789;  // exp(-0.1 / 0.3)
  bool Moving(int k) const { return !((k >= 10 && k < 18) || k >= 30); }
  Mat6 F(int k) const {  // the step k -> k + 1
    Mat6 F = Mat6::Identity();
    for (int i = 3; i < 6; ++i) F(i, i) = Moving(k + 1) ? kPhi : 0.0;
    return F;
  }
  Mat6 Q(int k) const {
    Vec6 q;
    q << 1e-3, 2e-3, 4e-3, 0.25, 0.25, 0.09;
    for (int i = 3; i < 6; ++i) q[i] *= Moving(k + 1) ? 1.0 - kPhi * kPhi : 0.0;
    return q.asDiagonal();
  }
  Mat6 P0() const {
    Vec6 p;
    p << 1e-2, 1e-2, 1e-2, 0.25, 0.25, 0.09;
    return p.asDiagonal();
  }
  Mat<double, 3, 6> H() const {
    Mat<double, 3, 6> H = Mat<double, 3, 6>::Zero();
    H(0, 2) = 9.8;
    H(0, 3) = H(1, 4) = H(2, 5) = 1.0;
    H(2, 2) = -3.0;
    return H;
  }
  Mat3<double> R() const { return Mat3<double>::Identity() * 0.04; }
};

// The larger of a and b, NaN when b is (std::max would hide it).
double Worse(double a, double b) { return std::isnan(b) || b > a ? b : a; }

MotionSample ToSample(const Vec6& x, const Mat6& P) {
  MotionSample s;
  s.x.q = ExpQuat<double>(Vec3<double>(x[0], x[1], x[2]));
  s.x.a = x.tail<3>();
  s.P = P;
  return s;
}

// The smoother against the batch posterior of the whole toy log: the joint
// Gaussian of X = (x_0..x_N-1) and Y (which handles the singular Q of the
// rests), E[X | Y] = S_XY S_YY^-1 Y and Cov = S_XX - S_XY S_YY^-1 S_YX.
TEST(MotionSmoother, BackwardPassIsTheBatchPosteriorOfALinearToy) {
  const Toy toy;
  const int n = Toy::kN;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  // The log, drawn from the toy.
  std::vector<Vec3<double>> y(n);
  Vec6 x;
  for (int i = 0; i < 6; ++i) x[i] = std::sqrt(toy.P0()(i, i)) * n01(rng);
  for (int k = 0; k < n; ++k) {
    Vec3<double> v;
    for (int i = 0; i < 3; ++i) v[i] = 0.2 * n01(rng);
    y[k] = toy.H() * x + v;
    Vec6 w;
    for (int i = 0; i < 6; ++i) w[i] = std::sqrt(toy.Q(k)(i, i)) * n01(rng);
    x = toy.F(k) * x + w;
  }
  // The Kalman filter, recording what the cost's pass records.
  std::vector<MotionSample> filtered(n), predicted(n);
  std::vector<char> has_predicted(n, 0);
  std::vector<Mat6> transition(n, Mat6::Identity());
  Vec6 m = Vec6::Zero();
  Mat6 P = toy.P0();
  for (int k = 0; k < n; ++k) {
    const Mat<double, 3, 6> H = toy.H();
    const Mat3<double> S = H * P * H.transpose() + toy.R();
    const Mat<double, 6, 3> K = P * H.transpose() * S.inverse();
    m += K * (y[k] - H * m);
    P = (Mat6::Identity() - K * H) * P;
    P = 0.5 * (P + P.transpose()).eval();
    filtered[k] = ToSample(m, P);
    if (k + 1 == n) break;
    transition[k] = toy.F(k);
    m = toy.F(k) * m;
    P = toy.F(k) * P * toy.F(k).transpose() + toy.Q(k);
    predicted[k + 1] = ToSample(m, P);
    has_predicted[k + 1] = 1;
  }
  std::vector<MotionSample> smoothed = filtered;
  imu::motion_internal::SmoothMotion(predicted, has_predicted, transition, &smoothed);
  // The batch posterior: X = L Z, Z = (x_0, w_0..w_N-2).
  const int N = 6 * n;
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(N, N), SZ = Eigen::MatrixXd::Zero(N, N);
  Eigen::MatrixXd Hb = Eigen::MatrixXd::Zero(3 * n, N), Rb = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  Eigen::VectorXd Y(3 * n);
  SZ.topLeftCorner(6, 6) = toy.P0();
  L.topLeftCorner(6, 6).setIdentity();
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      L.block(6 * k, 0, 6, N) = toy.F(k - 1) * L.block(6 * (k - 1), 0, 6, N);
      L.block<6, 6>(6 * k, 6 * k).setIdentity();
      SZ.block<6, 6>(6 * k, 6 * k) = toy.Q(k - 1);
    }
    Hb.block<3, 6>(3 * k, 6 * k) = toy.H();
    Rb.block<3, 3>(3 * k, 3 * k) = toy.R();
    Y.segment<3>(3 * k) = y[k];
  }
  const Eigen::MatrixXd SX = L * SZ * L.transpose();
  const Eigen::MatrixXd SXY = SX * Hb.transpose();
  const Eigen::LDLT<Eigen::MatrixXd> SYY(Hb * SXY + Rb);
  const Eigen::VectorXd mean = SXY * SYY.solve(Y);
  const Eigen::MatrixXd cov = SX - SXY * SYY.solve(SXY.transpose());
  double worst_x = 0.0, worst_P = 0.0;
  for (int k = 0; k < n; ++k) {
    Vec6 s;
    s.head<3>() = LogQuat(smoothed[k].x.q);
    s.tail<3>() = smoothed[k].x.a;
    ASSERT_TRUE(s.allFinite() && smoothed[k].P.allFinite()) << k;
    worst_x = Worse(worst_x, (s - mean.segment<6>(6 * k)).cwiseAbs().maxCoeff());
    worst_P = Worse(worst_P, (smoothed[k].P - cov.block<6, 6>(6 * k, 6 * k)).cwiseAbs().maxCoeff());
    // At rest a is known to be 0: the smoother keeps it so.
    if (!toy.Moving(k)) {
      EXPECT_EQ(smoothed[k].x.a.norm(), 0.0) << k;
    }
  }
  std::printf("toy: largest difference from the batch: x %.2e, P %.2e\n", worst_x, worst_P);
  // Two solutions of the same linear problem in double (states of size
  // 0.1-1): measured x 1.9e-14, P 7.8e-16; 1e-10 leaves rounding 5,000
  // times room, while an error in F or in the gain is O(0.01-1).
  EXPECT_LT(worst_x, 1e-10);
  EXPECT_LT(worst_P, 1e-10);
  // The smoother uses the later samples: far from the filter before a rest.
  EXPECT_GT((smoothed[8].x.a - filtered[8].x.a).norm(), 0.05);
}

const std::vector<std::string> kPlain = {"accelerometer.gain_misalignment", "accelerometer.bias"};
const std::vector<std::string> kMotion = {"accelerometer.gain_misalignment",
                                          "accelerometer.bias",
                                          "motion.acceleration_log_sd",
                                          "motion.log_time_constant"};

accgyro::AccGyroConfig Free(const std::vector<std::string>& free) {
  accgyro::AccGyroConfig c;
  c.free = free;
  return c;
}

// The hand-held log of tests/models/accgyro_motion_test.cc: the poster's
// protocol with smooth turns, started tilted, MEMS-like noise, and a Singer
// acceleration (s_h 0.5, s_v 0.3 m/s^2, tau 0.3 s) on the samples the rest
// detector calls moving, y_a += D R^T a. With `gap_at` > 0 the log has a
// 1 s time jump before that sample (two parts).
std::shared_ptr<const Sequence> HandHeldLog(std::uint64_t seed,
                                            int gap_at,
                                            accgyro::SimulatedTruth* truth) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.smooth_turns = true;
  sim.initial_rpy_deg = Eigen::Vector3d(20, -30, 0);
  sim.acc_sigma = 0.05;
  sim.gyro_sigma = 0.002;
  auto log = std::make_shared<Sequence>(accgyro::Simulate(sim, seed, truth));
  if (gap_at > 0) {
    for (int k = gap_at; k < log->size(); ++k) log->t[k] += 1.0;
    log->SplitParts(5.0);
  }
  const std::vector<char> turning = accgyro::SetUpAccGyro(Free(kMotion), log).filter->turning;
  testing::AddBodyMotion(turning, *truth, 0.5, 0.3, 0.3, seed, log.get());
  return log;
}

// theta at the truth: D, b_a and the motion of the log (the gyroscope's
// blocks at the plugin's start, from the first rest).
Eigen::VectorXd TruthTheta(const CalibrationProblem& problem,
                           const accgyro::SimulatedTruth& truth,
                           double motion_sd) {
  Eigen::VectorXd theta = problem.layout().values();
  for (int i = 0; i < 9; ++i) theta[accgyro::kGainOffset + i] = truth.gain(i / 3, i % 3);
  theta.segment<3>(accgyro::kAccBiasOffset) = truth.acc_bias;
  theta[accgyro::kBodyMotionSdOffset] = std::log(motion_sd > 0.0 ? motion_sd : 0.5);
  theta[accgyro::kBodyMotionSdOffset + 1] = std::log(motion_sd > 0.0 ? motion_sd : 0.3);
  theta[accgyro::kBodyMotionTimeOffset] = std::log(0.3);
  return theta;
}

std::unique_ptr<CalibrationProblem> Problem(const std::vector<std::string>& free,
                                            std::shared_ptr<const Sequence> log) {
  return Models().Create("accgyro")->CreateProblem(Free(free), std::move(log));
}

// The angle between the true and the estimated gravity in the body frame
// (rad): the attitude error free of the yaw gauge.
double TiltError(const Eigen::Quaterniond& estimate, const Eigen::Quaterniond& truth) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d a = estimate.conjugate() * z, b = truth.conjugate() * z;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The smoothed attitude of the plugin (`pemcal calibrate`, `apply
// --smoothed-orientation`) at the truth on 10 logs with two parts each:
// equal to the filtered one at the last sample of each part, and closer to
// the truth while the body moves. Per log, the ratio of the smoothed tilt's
// mean square error over the moving samples to the filtered one's is
// 0.57 on average with s.d. 0.33 (19 logs, seeds 1-20 but 19, whose second
// part's filter starts 20 mrad off: ratio 0.0003); the covariances predict
// 0.55 (their mean tilt variances). The mean over these 10 (measured 0.646)
// is below 0.9, 3 s.d. of a 10-log mean (0.105) above 0.57; a smoother that
// returned the filtered attitude gives 1.
TEST(MotionSmoother, CloserToTheTruthWhileMovingAndTheFilteredAtEachPartsEnd) {
  const int logs = 10;
  double ratio_sum = 0.0, var_filtered = 0.0, var_smoothed = 0.0;
  for (int seed = 1; seed <= logs; ++seed) {
    accgyro::SimulatedTruth truth;
    const auto log = HandHeldLog(seed, 550, &truth);
    const auto problem = Problem(kMotion, log);
    const Eigen::VectorXd theta = TruthTheta(*problem, truth, 0.0);
    std::vector<AttitudeSample> filtered, smoothed;
    ASSERT_TRUE(problem->Attitude(theta, AttitudeEstimate::kFiltered, &filtered));
    ASSERT_TRUE(problem->Attitude(theta, AttitudeEstimate::kSmoothed, &smoothed));
    ASSERT_EQ(smoothed.size(), filtered.size());
    ASSERT_EQ(log->parts.size(), 2u);
    for (const SampleRange& part : log->parts) {
      const int last = part.end - 1;
      EXPECT_EQ(filtered[last].q.coeffs(), smoothed[last].q.coeffs()) << last;
      EXPECT_EQ(filtered[last].covariance, smoothed[last].covariance) << last;
      // One sample before, the later samples count.
      EXPECT_GT(filtered[last - 1].q.angularDistance(smoothed[last - 1].q), 0.0) << last;
    }
    const std::vector<char> turning = accgyro::SetUpAccGyro(Free(kMotion), log).filter->turning;
    double sq_filtered = 0.0, sq_smoothed = 0.0;
    for (int k = 0; k < log->size(); ++k) {
      if (!turning[k]) continue;
      sq_filtered += std::pow(TiltError(filtered[k].q, truth.orientation[k]), 2);
      sq_smoothed += std::pow(TiltError(smoothed[k].q, truth.orientation[k]), 2);
      var_filtered += filtered[k].covariance(0, 0) + filtered[k].covariance(1, 1);
      var_smoothed += smoothed[k].covariance(0, 0) + smoothed[k].covariance(1, 1);
    }
    std::printf("seed %d: tilt RMS while moving: filtered %.3e, smoothed %.3e rad\n",
                seed,
                std::sqrt(sq_filtered / std::count(turning.begin(), turning.end(), 1)),
                std::sqrt(sq_smoothed / std::count(turning.begin(), turning.end(), 1)));
    ratio_sum += sq_smoothed / sq_filtered;
  }
  std::printf("mean square ratio smoothed / filtered: %.3f (the covariances: %.3f)\n",
              ratio_sum / logs,
              var_smoothed / var_filtered);
  EXPECT_LT(ratio_sum / logs, 0.9);
  // And the smoother's covariance is the smaller one (measured 0.55).
  EXPECT_LT(var_smoothed, 0.75 * var_filtered);
}

// With s_h = s_v = 1e-7 m/s^2 the motion states carry nothing and the
// smoother over them is the 3-state smoother of attitude_trace.h, sample
// for sample: an error in F (phi, the reset into a rest), in C's
// pseudo-inverse or in the retraction shows here.
TEST(MotionSmoother, VanishingMotionIsTheThreeStateSmoother) {
  accgyro::SimulatedTruth truth;
  const auto log = HandHeldLog(5, 550, &truth);
  const auto plain = Problem(kPlain, log);
  const auto motion = Problem(kMotion, log);
  const Eigen::VectorXd theta = TruthTheta(*motion, truth, 1e-7);
  std::vector<AttitudeSample> a, b;
  ASSERT_TRUE(plain->Attitude(theta, AttitudeEstimate::kSmoothed, &a));
  ASSERT_TRUE(motion->Attitude(theta, AttitudeEstimate::kSmoothed, &b));
  ASSERT_EQ(a.size(), b.size());
  std::vector<AttitudeSample> fa;
  ASSERT_TRUE(plain->Attitude(theta, AttitudeEstimate::kFiltered, &fa));
  double worst_tilt = 0.0, worst_cov = 0.0, largest_correction = 0.0, largest_cov = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(b[k].q.coeffs().allFinite() && b[k].covariance.allFinite()) << k;
    worst_tilt = Worse(worst_tilt, TiltError(a[k].q, b[k].q));
    const Eigen::Matrix2d A = a[k].covariance.topLeftCorner<2, 2>();
    worst_cov = Worse(worst_cov, (A - b[k].covariance.topLeftCorner<2, 2>()).cwiseAbs().maxCoeff());
    largest_cov = std::max(largest_cov, A.cwiseAbs().maxCoeff());
    largest_correction = std::max(largest_correction, TiltError(a[k].q, fa[k].q));
  }
  std::printf(
      "vanishing motion: largest tilt difference %.2e rad (the smoother's tilt correction: up to "
      "%.2e), of the tilt covariance %.2e rad^2 (of %.2e)\n",
      worst_tilt,
      largest_correction,
      worst_cov,
      largest_cov);
  // What the vanishing states leave: measured 7.2e-10 rad of tilt (the
  // smoother moves the tilt by up to 2.5e-2 rad) and 1.6e-7 of the tilt
  // covariance; the bounds give 14x and 60x room. The yaw is not compared:
  // with 1 rad^2 of yaw variance even a 1e-7 m/s^2 horizontal a turns it by
  // 1e-6 rad (the yaw column of H is no longer zero).
  EXPECT_LT(worst_tilt, 1e-8);
  EXPECT_LT(worst_cov, 1e-5 * largest_cov);
}

// F_k as the smoother recomputes it from the accgyro motion filter is the
// step the filter ran: I on the attitude; on a, phi = exp(-dt / tau) when
// sample k + 1 moves and 0 into a rest; I on a held step (dt = 0, inside a
// rest) and where a part starts. The same operations in a different order
// (1 / tau then a product): 1 ulp, below 1e-15. A moving flag of the wrong
// sample or a wrong tau is off by O(0.01-1).
TEST(MotionSmoother, TransitionsAreTheFiltersSteps) {
  accgyro::SimulatedTruth truth;
  const auto log = HandHeldLog(6, 550, &truth);
  const accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(Free(kMotion), log);
  auto definition = std::make_shared<accgyro::AccGyroMotionFilter>();
  definition->base = setup.filter;
  const accgyro::AccGyroMotionCost cost(definition);
  Eigen::VectorXd theta = setup.layout.values();
  theta[accgyro::kBodyMotionTimeOffset] = std::log(0.25);
  std::vector<MotionSample> filtered, predicted;
  std::vector<char> has_predicted;
  ASSERT_TRUE(imu::MotionTrace(cost, theta, log->size(), &filtered, &predicted, &has_predicted));
  const std::vector<Mat6> F = imu::MotionTransitions(cost, theta, filtered, has_predicted);
  const std::vector<char>& turning = setup.filter->turning;
  int moving = 0, into_rest = 0, held = 0;
  for (int k = 0; k + 1 < log->size(); ++k) {
    Mat6 expected = Mat6::Identity();
    const double dt = definition->Period(k);
    if (!has_predicted[k + 1] || dt == 0.0) {
      held += has_predicted[k + 1];
    } else {
      (turning[k + 1] ? moving : into_rest) += 1;
      for (int i = 3; i < 6; ++i) expected(i, i) = turning[k + 1] ? std::exp(-dt / 0.25) : 0.0;
    }
    ASSERT_LT((F[k] - expected).cwiseAbs().maxCoeff(), 1e-15) << k;
  }
  std::printf("steps: %d moving, %d into a rest, %d held\n", moving, into_rest, held);
  EXPECT_EQ(has_predicted[550], 0);  // the second part starts there
  EXPECT_GT(moving, 0);
  EXPECT_GT(into_rest, 0);
  EXPECT_GT(held, 0);
}

}  // namespace
}  // namespace pemcal
