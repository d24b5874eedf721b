// The generic EKF against a textbook Kalman filter on a linear model, and
// its failure contract.
#include "framework/ekf.h"

#include <gtest/gtest.h>

#include <type_traits>

namespace pemcal {
namespace {

// x = (position, velocity), u = acceleration; additive error state.
struct LinearProcess {
  using Scalar = double;
  using State = Eigen::Vector2d;
  static constexpr int kTangentDim = 2;
  static constexpr int kInputDim = 1;
  double q = 0.01;
  State Propagate(const State& x,
                  const Vec<double, 1>& u,
                  double dt,
                  Eigen::Matrix2d* F,
                  Eigen::Matrix2d* Q) const {
    *F << 1, dt, 0, 1;
    *Q << 0.25 * dt * dt * dt * dt * q, 0.5 * dt * dt * dt * q, 0.5 * dt * dt * dt * q, dt * dt * q;
    return *F * x + Eigen::Vector2d(0.5 * dt * dt, dt) * u[0];
  }
  State Retract(const State& x, const Eigen::Vector2d& dx) const { return x + dx; }
};

// The filter keeps a reference to its process model; building it from a
// temporary would leave that reference dangling after the statement, so it
// must not compile (checked here at compile time).
static_assert(
    std::is_constructible_v<ErrorStateEkf<LinearProcess>, const LinearProcess&, const EkfOptions&>);
static_assert(
    !std::is_constructible_v<ErrorStateEkf<LinearProcess>, LinearProcess&&, const EkfOptions&>,
    "an ErrorStateEkf built from a temporary process model would dangle");

struct PositionMeasurement {
  static constexpr int kMeasDim = 1;
  Vec<double, 1> Predict(const Eigen::Vector2d& x, Mat<double, 1, 2>* H) const {
    *H << 1, 0;
    return Vec<double, 1>(x[0]);
  }
};

TEST(Ekf, EqualsTextbookKalmanFilterOnALinearModel) {
  for (CovarianceUpdate mode : {CovarianceUpdate::kSymmetrized, CovarianceUpdate::kJoseph}) {
    LinearProcess process;
    EkfOptions options;
    options.covariance_update = mode;
    ErrorStateEkf<LinearProcess> ekf(process, options);
    Eigen::Vector2d x(0.3, -0.1);
    Eigen::Matrix2d P = Eigen::Matrix2d::Identity() * 0.5;
    ekf.Reset(x, P);
    const Mat<double, 1, 1> R = Mat<double, 1, 1>::Constant(0.04);
    for (int k = 0; k < 200; ++k) {
      const double y = std::sin(0.05 * k) + 0.01 * ((k * 37) % 11 - 5);
      // Textbook update.
      Mat<double, 1, 2> H;
      H << 1, 0;
      const double S = (H * P * H.transpose())(0, 0) + R(0, 0);
      const Eigen::Vector2d K = P * H.transpose() / S;
      const double e = y - x[0];
      x += K * e;
      P = (Eigen::Matrix2d::Identity() - K * H) * P;
      Innovation<double, 1> inn;
      ASSERT_TRUE(ekf.Update(PositionMeasurement(), Vec<double, 1>(y), R, &inn));
      EXPECT_NEAR(inn.e[0], e, 1e-12);
      EXPECT_NEAR(inn.S(0, 0), S, 1e-12);
      EXPECT_NEAR(inn.log_det_S, std::log(S), 1e-12);
      EXPECT_NEAR(inn.mahalanobis2, e * e / S, 1e-12);
      EXPECT_LT((ekf.state() - x).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ekf.covariance() - P).cwiseAbs().maxCoeff(), 1e-12);
      // Textbook predict.
      Eigen::Matrix2d F, Q;
      const double u = 0.2;
      x = process.Propagate(x, Vec<double, 1>(u), 0.1, &F, &Q);
      P = F * P * F.transpose() + Q;
      ekf.Predict(Vec<double, 1>(u), 0.1);
      // P stays symmetric positive definite.
      EXPECT_LT((ekf.covariance() - ekf.covariance().transpose()).norm(), 1e-15);
      EXPECT_GT(ekf.covariance().determinant(), 0.0);
    }
  }
}

TEST(Ekf, UpdateRefusesANonPositiveDefiniteInnovationCovariance) {
  LinearProcess process;
  ErrorStateEkf<LinearProcess> ekf(process, EkfOptions());
  ekf.Reset(Eigen::Vector2d(1, 2), Eigen::Matrix2d::Zero());
  Innovation<double, 1> inn;
  EXPECT_FALSE(ekf.Update(
      PositionMeasurement(), Vec<double, 1>(0.0), Mat<double, 1, 1>::Constant(-1.0), &inn));
  EXPECT_EQ(ekf.state(), Eigen::Vector2d(1, 2));  // untouched
}

}  // namespace
}  // namespace pemcal
