// The magnetometer model's own pieces: the measurement Jacobian in the
// filter's error-state convention (and not its mirror), the ellipsoid fit
// (exact on noise-free samples, refused when the directions do not cover
// the sphere), the misalignment and dip from the vertical, held samples
// counted once, the checks of the magnetometer columns, and apply.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "framework/error.h"
#include "framework/rotation.h"
#include "models/imu/ellipsoid_fit.h"
#include "models/magnetometer/magnetometer_plugin.h"
#include "models/magnetometer/magnetometer_simulator.h"

namespace pemcal {
namespace magnetometer {
namespace {

Eigen::Matrix3d SoftIron() {
  Eigen::Matrix3d D;
  D << 28.0, 1.5, -0.8, 0.6, 25.5, 1.1, -1.2, 0.4, 27.0;
  return D;
}

TEST(FieldMeasurement, JacobianIsTheLeftErrorStates) {
  const Eigen::Matrix3d D = SoftIron();
  const Eigen::Vector3d o(3.0, -5.0, 2.0), m_n(std::cos(-1.2), 0.0, std::sin(-1.2));
  const FieldMeasurement<double> model(D, o, m_n);
  const Quat<double> q = ExpQuat<double>(Eigen::Vector3d(0.3, -0.5, 1.1));
  Mat3<double> H;
  model.Predict(q, &H);
  const double h = 1e-6;
  Mat3<double> left, right, unused;
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[j] = h;
    // q = Exp(eta) (.) q~: the filter's convention (accgyro_model.h).
    left.col(j) = (model.Predict(ExpQuat<double>(e) * q, &unused) -
                   model.Predict(ExpQuat<double>(-e) * q, &unused)) / (2 * h);
    right.col(j) = (model.Predict(q * ExpQuat<double>(e), &unused) -
                    model.Predict(q * ExpQuat<double>(-e), &unused)) / (2 * h);
  }
  EXPECT_LT((H - left).norm(), 1e-6 * H.norm());
  EXPECT_GT((H - right).norm(), 0.1 * H.norm());  // the mirror convention differs
}

std::vector<Eigen::Vector3d> FieldSamples(const Eigen::Matrix3d& D, const Eigen::Vector3d& o,
                                          double sigma, bool one_axis, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < 2000; ++k) {
    Eigen::Vector3d x;
    if (one_axis) {
      const double a = 2 * M_PI * k / 2000.0;  // turns about z: a cone
      x = Eigen::Vector3d(0.37 * std::cos(a), 0.37 * std::sin(a), -0.93);
    } else {
      x = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    }
    out.push_back(D * x + o + sigma * Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  return out;
}

TEST(EllipsoidFit, ExactOnNoiseFreeSamples) {
  const Eigen::Matrix3d D = SoftIron();
  const Eigen::Vector3d o(3.0, -5.0, 2.0);
  const imu::EllipsoidFit fit = imu::FitEllipsoid(FieldSamples(D, o, 0.0, false, 1));
  ASSERT_TRUE(fit.ok) << fit.why;
  EXPECT_LT((fit.o - o).norm(), 1e-9);
  // D up to a rotation on the right: D D^T is determined.
  EXPECT_LT((fit.D * fit.D.transpose() - D * D.transpose()).norm(), 1e-8 * (D * D.transpose()).norm());
  EXPECT_LT((fit.D - fit.D.transpose()).norm(), 1e-12 * fit.D.norm());  // symmetric
  EXPECT_LT(fit.rms_residual, 1e-10);
  EXPECT_LT(fit.eigenvalue_ratio, 1e-12);
  // With noise of 1 % of the field: close, and the residual says so.
  const imu::EllipsoidFit noisy = imu::FitEllipsoid(FieldSamples(D, o, 0.27, false, 2));
  ASSERT_TRUE(noisy.ok) << noisy.why;
  EXPECT_LT((noisy.o - o).norm(), 0.1);
  EXPECT_NEAR(noisy.rms_residual, 0.01, 0.003);
  EXPECT_LT(noisy.eigenvalue_ratio, 1e-3);
}

TEST(EllipsoidFit, RefusedWhenTheDirectionsDoNotCoverTheSphere) {
  const imu::EllipsoidFit cone =
      imu::FitEllipsoid(FieldSamples(SoftIron(), Eigen::Vector3d::Zero(), 0.27, true, 3));
  EXPECT_FALSE(cone.ok);
  EXPECT_NE(cone.why.find("cover too little"), std::string::npos) << cone.why;
  EXPECT_FALSE(imu::FitEllipsoid(std::vector<Eigen::Vector3d>(5, Eigen::Vector3d(1, 2, 3))).ok);
}

TEST(AlignField, MisalignmentAndDipFromTheVertical) {
  // h = U R^T m_n for random attitudes R: the vertical component of U^T h
  // in the body's up direction R^T e_z is sin(delta).
  const double dip = -68.0 * M_PI / 180.0;
  const Eigen::Vector3d m_n(std::cos(dip), 0.0, std::sin(dip));
  const Eigen::Matrix3d U =
      ExpQuat<double>(Eigen::Vector3d(0.05, -0.08, 0.12)).toRotationMatrix();
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Vector3d> up, h;
  for (int k = 0; k < 500; ++k) {
    const Eigen::Matrix3d R =
        ExpQuat<double>(Eigen::Vector3d(n(rng), n(rng), n(rng))).toRotationMatrix();
    up.push_back(R.transpose() * Eigen::Vector3d::UnitZ());
    h.push_back(U * R.transpose() * m_n);
  }
  const FieldAlignment a = AlignField(up, h);
  ASSERT_TRUE(a.ok) << a.why;
  EXPECT_NEAR(a.dip, dip, 1e-10);
  // Attitudes turned about every axis leave no rotation of U free.
  EXPECT_LT((a.U - U).norm(), 1e-9);
}

MagSimulationOptions TurnsEverywhere(int hold) {
  MagSimulationOptions o;
  o.inertial.sample_rate_hz = 100;
  o.inertial.initial_rpy_deg = Eigen::Vector3d(20, -30, 40);
  o.inertial.acc_sigma = 0.0;
  o.inertial.gyro_sigma = 0.0;
  const double turn = 2 * M_PI;
  o.inertial.profile = {{2.0, -1, 0}, {4.0, 0, turn}, {1.0, -1, 0}, {4.0, 1, turn},
                        {1.0, -1, 0}, {4.0, 2, turn}, {1.0, -1, 0}, {1.5, 0, M_PI / 2},
                        {1.0, -1, 0}, {4.0, 1, turn}, {1.0, -1, 0}};
  o.gain = SoftIron();
  o.bias = Eigen::Vector3d(3.0, -5.0, 2.0);
  o.sigma = 0.0;
  o.hold_samples = hold;
  return o;
}

TEST(MagnetometerSetUp, StartsFromTheDataAndCountsHeldSamplesOnce) {
  MagSimulationOptions o = TurnsEverywhere(3);
  o.sigma = 1e-10;  // noise-free but for exact repeats at rest, which would read as held
  auto log = std::make_shared<const Sequence>(SimulateMagnetometer(o, 1, nullptr, nullptr));
  const ConfigNode model = ConfigNode::LoadString("name: magnetometer\n", "test");
  const MagSetup setup = SetUpMagnetometer(ParseMagConfig(model), log);
  // Every third sample is new; the repeats in between are not measurements.
  EXPECT_EQ(setup.fresh_samples, (log->size() + 2) / 3);
  // Noise-free: the ellipsoid is exact, so is the start of D_m D_m^T and o_m.
  ASSERT_TRUE(setup.ellipsoid.ok);
  const Eigen::VectorXd theta = setup.layout.values();
  const Eigen::Matrix3d D_m = BlockMatrix<3, 3>(theta.data(), kMagGainOffset);
  EXPECT_LT((D_m * D_m.transpose() - o.gain * o.gain.transpose()).norm(), 1e-6);
  EXPECT_LT((theta.segment<3>(kMagBiasOffset) - o.bias).norm(), 1e-8);
  // The attitudes come from the inertial filter (exact here): so are the
  // misalignment and the dip.
  EXPECT_TRUE(setup.alignment.ok) << setup.alignment.why;
  EXPECT_NEAR(theta[kDipOffset], o.dip, 1e-6);
  EXPECT_LT((D_m - o.gain).norm(), 1e-5 * o.gain.norm());
}

TEST(MagnetometerSetUp, ColumnsWithoutASignalAreNamed) {
  const MagSimulationOptions o = TurnsEverywhere(1);
  Sequence base = SimulateMagnetometer(o, 1, nullptr, nullptr);
  const ConfigNode model = ConfigNode::LoadString("name: magnetometer\n", "test");
  const MagConfig config = ParseMagConfig(model);
  auto expect_error = [&](Sequence seq, const std::string& part) {
    try {
      SetUpMagnetometer(config, std::make_shared<const Sequence>(std::move(seq)));
      ADD_FAILURE() << "accepted; expected " << part;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  Sequence stuck = base;
  for (auto& m : stuck.mag) m[1] = 12.5;  // my saturated
  expect_error(stuck, "my: only 1 distinct value");
  Sequence empty = base;
  for (std::size_t k = 0; k < empty.mag.size(); k += 1) {
    if (k % 4 != 0) empty.mag[k] = Eigen::Vector3d::Constant(NAN);
  }
  expect_error(empty, "samples are empty");
  Sequence none = base;
  none.mag.clear();
  expect_error(none, "no magnetometer columns");
}

}  // namespace
}  // namespace magnetometer
}  // namespace pemcal
