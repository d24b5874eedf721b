// The magnetometer model's own pieces: the measurement Jacobian in the
// filter's error-state convention (and not its mirror), the ellipsoid fit
// (exact on noise-free samples, refused when the directions do not cover
// the sphere), the misalignment and dip from the vertical, held samples
// counted once, the checks of the magnetometer columns, and apply.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "framework/model_fit.h"
#include "framework/rotation.h"
#include "framework/spd_parameters.h"
#include "models/imu/attitude_trace.h"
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
                   model.Predict(ExpQuat<double>(-e) * q, &unused)) /
                  (2 * h);
    right.col(j) = (model.Predict(q * ExpQuat<double>(e), &unused) -
                    model.Predict(q * ExpQuat<double>(-e), &unused)) /
                   (2 * h);
  }
  EXPECT_LT((H - left).norm(), 1e-6 * H.norm());
  EXPECT_GT((H - right).norm(), 0.1 * H.norm());  // the mirror convention differs
}

std::vector<Eigen::Vector3d> FieldSamples(const Eigen::Matrix3d& D,
                                          const Eigen::Vector3d& o,
                                          double sigma,
                                          bool one_axis,
                                          unsigned seed) {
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
  EXPECT_LT((fit.D * fit.D.transpose() - D * D.transpose()).norm(),
            1e-8 * (D * D.transpose()).norm());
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

// A log whose middle third sees another field (a magnet fixed near the
// sensor: a hard-iron offset of 40 % of the field and some soft iron) while
// the sensor turns the same way as in the rest. The plain fit blends the two
// ellipsoids; the windowed fit leaves the magnet's windows out and recovers
// the sensor's own calibration from the others.
TEST(EllipsoidFit, WindowsOfAnotherFieldAreLeftOut) {
  const Eigen::Matrix3d D = SoftIron();
  const Eigen::Vector3d o(3.0, -5.0, 2.0);
  std::vector<Eigen::Vector3d> samples = FieldSamples(D, o, 0.27, false, 5);
  std::vector<double> t(samples.size());
  const int n = static_cast<int>(samples.size());
  Eigen::Matrix3d magnet_iron = Eigen::Matrix3d::Identity();
  magnet_iron(0, 1) = 0.1;
  for (int i = 0; i < n; ++i) {
    t[i] = 60.0 * i / n;  // a minute: 12 windows of 5 s
    if (t[i] >= 20.0 && t[i] < 40.0) {
      samples[i] = magnet_iron * (samples[i] - o) + o + Eigen::Vector3d(11.0, -4.0, 6.0);
    }
  }
  const imu::EllipsoidFit plain = imu::FitEllipsoid(samples);
  const imu::EllipsoidFit robust = imu::FitEllipsoidRobust(samples, t);
  ASSERT_TRUE(robust.ok) << robust.why;
  EXPECT_EQ(robust.dropped_windows, 4);
  ASSERT_EQ(static_cast<int>(robust.kept.size()), n);
  for (int i = 0; i < n; ++i) EXPECT_EQ(robust.kept[i] != 0, t[i] < 20.0 || t[i] >= 40.0) << t[i];
  EXPECT_LT((robust.o - o).norm(), 0.15);
  EXPECT_LT((robust.D * robust.D.transpose() - D * D.transpose()).norm(),
            0.02 * (D * D.transpose()).norm());
  EXPECT_NEAR(robust.rms_residual, 0.01, 0.003);
  // The plain fit is pulled by metres of uT: what the windows are for.
  EXPECT_GT(plain.ok ? (plain.o - o).norm() : 1e9, 2.0);
  // Undisturbed: nothing is left out, and the fit is the plain one's.
  const std::vector<Eigen::Vector3d> clean = FieldSamples(D, o, 0.27, false, 6);
  const imu::EllipsoidFit same = imu::FitEllipsoidRobust(clean, t);
  ASSERT_TRUE(same.ok);
  EXPECT_EQ(same.dropped_windows, 0);
  EXPECT_LT((same.o - imu::FitEllipsoid(clean).o).norm(), 0.05);
}

TEST(EllipsoidFit, SphereStartWhenTheEllipsoidIsNotDetermined) {
  // Samples on a cone (turns about the vertical only): no ellipsoid, but the
  // sphere of a scaled field offset by o is found from a wide enough cap.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d o(3.0, -5.0, 2.0);
  std::vector<Eigen::Vector3d> cap;
  for (int k = 0; k < 3000; ++k) {
    Eigen::Vector3d x(n(rng), n(rng), n(rng) - 2.0);  // the lower part of the sphere
    cap.push_back(27.0 * x.normalized() + o);
  }
  const imu::EllipsoidFit sphere = imu::FitSphereStart(cap, {});
  ASSERT_TRUE(sphere.ok);
  EXPECT_EQ(sphere.why, "sphere");
  EXPECT_LT((sphere.o - o).norm(), 1e-9);
  EXPECT_NEAR(sphere.D(0, 0), 27.0, 1e-9);
  EXPECT_LT(sphere.rms_residual, 1e-12);
  // One direction only: neither determined; the median norm, no offset.
  const imu::EllipsoidFit flat =
      imu::FitSphereStart(std::vector<Eigen::Vector3d>(50, Eigen::Vector3d(0, 3, 4)), {});
  ASSERT_TRUE(flat.ok);
  EXPECT_EQ(flat.why, "median norm");
  EXPECT_NEAR(flat.D(1, 1), 5.0, 1e-12);
  EXPECT_EQ(flat.o, Eigen::Vector3d::Zero());
}

TEST(AlignField, MisalignmentAndDipFromTheVertical) {
  // h = U R^T m_n for random attitudes R: the vertical component of U^T h
  // in the body's up direction R^T e_z is sin(delta).
  const double dip = -68.0 * M_PI / 180.0;
  const Eigen::Vector3d m_n(std::cos(dip), 0.0, std::sin(dip));
  const Eigen::Matrix3d U = ExpQuat<double>(Eigen::Vector3d(0.05, -0.08, 0.12)).toRotationMatrix();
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
  o.inertial.profile = {{2.0, -1, 0},
                        {4.0, 0, turn},
                        {1.0, -1, 0},
                        {4.0, 1, turn},
                        {1.0, -1, 0},
                        {4.0, 2, turn},
                        {1.0, -1, 0},
                        {1.5, 0, M_PI / 2},
                        {1.0, -1, 0},
                        {4.0, 1, turn},
                        {1.0, -1, 0}};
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

// The true parameters of a simulated log (noise s.d. acc 0.05, gyro 0.005,
// as the tests below simulate), with the magnetometer noise s.d. mag_sd.
void SetTrueParameters(const MagSimulationOptions& o,
                       const accgyro::SimulatedTruth& truth,
                       const MagTruth& mag_truth,
                       double mag_sd,
                       Eigen::VectorXd* theta) {
  theta->head(accgyro::kNumParameters) =
      accgyro::PackTheta(truth.gain,
                         truth.acc_bias,
                         truth.gyro_bias,
                         Eigen::Matrix3d::Identity() * 0.05 * 0.05,
                         Eigen::Matrix3d::Identity() * 0.005 * 0.005,
                         truth.gyro_gain);
  SetBlock(theta, kMagGainOffset, mag_truth.gain);
  SetBlock(theta, kMagBiasOffset, mag_truth.bias);
  (*theta)[kDipOffset] = o.dip;
  const auto chol =
      CholeskyParameters<3>(Eigen::Matrix3d(Eigen::Matrix3d::Identity() * mag_sd * mag_sd));
  SetBlock(theta, kMagNoiseLogSdOffset, chol.head<3>());
  SetBlock(theta, kMagNoiseOffdiagOffset, chol.tail<3>());
}

// The filter and the RTS smoother at the true parameters of a noisy log:
// the smoother uses the whole log, so it is closer to the true attitude
// than the causal filter (by about 1/sqrt(2) when both directions carry the
// same information), never less certain, and equal to it at the last
// sample. A smoother that applied its correction with the wrong sign or
// the wrong gain would be farther from the truth than the filter.
TEST(AttitudeTrace, SmoothedIsCloserToTheTruthThanFiltered) {
  MagSimulationOptions o = TurnsEverywhere(1);
  o.inertial.acc_sigma = 0.05;
  o.inertial.gyro_sigma = 0.005;
  o.sigma = 0.2;
  double sq_filtered = 0.0, sq_smoothed = 0.0, var_filtered = 0.0, var_smoothed = 0.0;
  long count = 0;
  // Eight logs: a held rest is one draw of the error for all its samples,
  // so one log has few independent errors.
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    accgyro::SimulatedTruth truth;
    MagTruth mag_truth;
    auto log = std::make_shared<const Sequence>(SimulateMagnetometer(o, seed, &truth, &mag_truth));
    const ConfigNode model = ConfigNode::LoadString("name: magnetometer\n", "test");
    const MagSetup setup = SetUpMagnetometer(ParseMagConfig(model), log);
    Eigen::VectorXd theta = setup.layout.values();
    SetTrueParameters(o, truth, mag_truth, o.sigma, &theta);

    const MagCost cost(setup.filter);
    std::vector<AttitudeSample> filtered, smoothed;
    ASSERT_TRUE(imu::FilteredAttitudes(cost, theta, log->t, &filtered));
    ASSERT_TRUE(imu::SmoothedAttitudes(cost, theta, log->t, &smoothed));
    ASSERT_EQ(filtered.size(), smoothed.size());
    const std::size_t n = filtered.size();
    EXPECT_LT(filtered[n - 1].q.angularDistance(smoothed[n - 1].q), 1e-12);
    EXPECT_LT((filtered[n - 1].covariance - smoothed[n - 1].covariance).norm(), 1e-15);
    for (std::size_t k = 0; k < n; ++k) {
      sq_filtered += std::pow(filtered[k].q.angularDistance(truth.orientation[k]), 2);
      sq_smoothed += std::pow(smoothed[k].q.angularDistance(truth.orientation[k]), 2);
      var_filtered += filtered[k].covariance.trace();
      var_smoothed += smoothed[k].covariance.trace();
      ASSERT_LE(smoothed[k].covariance.trace(), filtered[k].covariance.trace() * (1 + 1e-9)) << k;
    }
    count += n;
  }
  const double rms_filtered = std::sqrt(sq_filtered / count);
  const double rms_smoothed = std::sqrt(sq_smoothed / count);
  // Each error is about what its covariance says (a quarter either way:
  // 8 logs of a few dozen independent errors each), and the smoother's
  // mean square error is at most 3/4 of the filter's (its covariance says
  // about 1/2).
  EXPECT_NEAR(rms_filtered / std::sqrt(var_filtered / count), 1.0, 0.25);
  EXPECT_NEAR(rms_smoothed / std::sqrt(var_smoothed / count), 1.0, 0.25);
  EXPECT_LT(sq_smoothed, 0.75 * sq_filtered) << rms_smoothed << " vs " << rms_filtered;
}

// Each measurement model is assessed on its own innovations (the misfit
// gate, framework/model_fit.h). At the true parameters of a noisy log both
// channels' mean NIS are near their dimension 3; with the magnetometer's
// noise s.d. held at a quarter of the truth its NIS grows about 16 times and
// the gate names the magnetometer. A gate that read channel 0 only (the
// accelerometer) would not see it.
TEST(ModelFit, EachChannelIsAssessedOnItsOwnInnovations) {
  MagSimulationOptions o = TurnsEverywhere(2);
  o.inertial.acc_sigma = 0.05;
  o.inertial.gyro_sigma = 0.005;
  o.sigma = 0.2;
  accgyro::SimulatedTruth truth;
  MagTruth mag_truth;
  auto log = std::make_shared<const Sequence>(SimulateMagnetometer(o, 3, &truth, &mag_truth));
  const ConfigNode model = ConfigNode::LoadString("name: magnetometer\n", "test");
  const auto plugin = Models().Create("magnetometer");
  const auto config = plugin->ParseCalibration(model);
  const auto problem = plugin->CreateProblem(*config, log);
  Eigen::VectorXd theta = problem->layout().values();
  SetTrueParameters(o, truth, mag_truth, o.sigma, &theta);
  const std::vector<Diagnostics> good = problem->DiagnoseChannels(theta);
  ASSERT_EQ(good.size(), 2u);
  EXPECT_EQ(good[0].channel, "accelerometer");
  EXPECT_EQ(good[1].channel, "magnetometer");
  EXPECT_EQ(good[0].samples, log->size());
  EXPECT_EQ(good[1].samples, (log->size() + 1) / 2);  // every other sample is held
  // Means of 2,450 and 1,225 chi-square(3) values, of variance 6: sampling
  // s.d. sqrt(6 / samples) = 0.049 and 0.070, and 4 of them either way
  // (measured: 3.016 and 3.105; with the magnetometer's s.d. taken 1.1x too
  // large, 2.567, which the former 0.5 either way let pass).
  std::printf("mean NIS at the truth: accelerometer %.3f (%ld samples), magnetometer %.3f (%ld)\n",
              good[0].mean_nis,
              good[0].samples,
              good[1].mean_nis,
              good[1].samples);
  EXPECT_NEAR(good[0].mean_nis, 3.0, 4.0 * std::sqrt(6.0 / good[0].samples));
  EXPECT_NEAR(good[1].mean_nis, 3.0, 4.0 * std::sqrt(6.0 / good[1].samples));
  EXPECT_FALSE(AssessModelFit(good).poor) << AssessModelFit(good).reason;

  SetTrueParameters(o, truth, mag_truth, o.sigma / 4, &theta);
  const std::vector<Diagnostics> bad = problem->DiagnoseChannels(theta);
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_GT(bad[1].mean_nis, 8.0 * good[1].mean_nis);
  const ModelFit fit = AssessModelFit(bad);
  EXPECT_TRUE(fit.poor);
  EXPECT_EQ(fit.reason.rfind("magnetometer: the mean NIS", 0), 0u) << fit.reason;
  EXPECT_FALSE(AssessModelFit(bad[0]).poor) << AssessModelFit(bad[0]).reason;
}

// The disturbance gate on a simulated log with another field from 8 s to
// 12 s: every fresh sample there is set aside, and for hold_s
// after; nothing before it (the gate is causal: it cannot see the magnet
// coming) nor after the window and the hold.
TEST(DisturbanceGate, SetsAsideTheDisturbedSamplesAndTheHold) {
  MagSimulationOptions o = TurnsEverywhere(1);
  o.sigma = 0.2;
  Sequence log = SimulateMagnetometer(o, 2, nullptr, nullptr);
  const std::vector<char> fresh(log.size(), 1);
  const double start = 8.0, end = 12.0;
  for (int k = 0; k < log.size(); ++k) {
    // A field 30 % stronger (steel that concentrates it): the calibrated
    // norm is 1.3 in every direction. (An offset perpendicular to the
    // field moves the norm only to second order: a gate on the norm does
    // not see it; the robust weights on the innovations do.)
    if (log.t[k] >= start && log.t[k] < end) log.mag[k] = o.bias + 1.3 * (log.mag[k] - o.bias);
  }
  DisturbanceGate gate;
  const std::vector<char> gated = GateDisturbances(gate, log, fresh, o.gain, o.bias);
  int inside = 0, inside_gated = 0;
  for (int k = 0; k < log.size(); ++k) {
    const double t = log.t[k];
    // After the field returns the trailing window still holds it for up to
    // window_s, then the hold.
    if (t < start || t > end + gate.window_s + gate.hold_s + 0.02) {
      EXPECT_EQ(gated[k], 0) << t;
    } else if (t >= start + gate.window_s && t < end + gate.hold_s - 0.02) {
      ++inside;
      inside_gated += gated[k] != 0;
    }
  }
  // Inside (after the first window, while the trailing mean rises): all.
  EXPECT_GT(inside, 500);
  EXPECT_EQ(inside_gated, inside);
  // Off: nothing gated; and a clean log gates nothing.
  gate.norm_tolerance = 0.0;
  const std::vector<char> off = GateDisturbances(gate, log, fresh, o.gain, o.bias);
  EXPECT_EQ(std::count(off.begin(), off.end(), char{1}), 0);
  const Sequence clean = SimulateMagnetometer(o, 2, nullptr, nullptr);
  const std::vector<char> none = GateDisturbances(DisturbanceGate{}, clean, fresh, o.gain, o.bias);
  EXPECT_EQ(std::count(none.begin(), none.end(), char{1}), 0);
}

// Turns about the vertical only: the start falls back to the sphere (here
// the median norm) and holds D_m (and o_m) instead of failing, and says so.
TEST(MagnetometerSetUp, WithoutAnEllipsoidTheFieldBlocksAreHeld) {
  MagSimulationOptions o = TurnsEverywhere(1);
  o.inertial.profile = {{2.0, -1, 0}, {8.0, 2, 4 * M_PI}, {1.0, -1, 0}};
  o.inertial.initial_rpy_deg = Eigen::Vector3d(0, 0, 0);
  o.sigma = 0.1;
  auto log = std::make_shared<const Sequence>(SimulateMagnetometer(o, 1, nullptr, nullptr));
  const ConfigNode model = ConfigNode::LoadString("name: magnetometer\n", "test");
  const MagSetup setup = SetUpMagnetometer(ParseMagConfig(model), log);
  EXPECT_NE(setup.start_warning.find("not determined"), std::string::npos) << setup.start_warning;
  EXPECT_FALSE(setup.layout.Find(kBlockMagGain)->free);
  EXPECT_TRUE(setup.layout.Find(kBlockDip)->free);
  EXPECT_NE(setup.start_warning.find("magnetometer.gain_misalignment held"), std::string::npos);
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
  // A tenth empty: used where it has values, and said (no error).
  Sequence gaps = base;
  for (std::size_t k = 0; k < gaps.mag.size(); k += 10)
    gaps.mag[k] = Eigen::Vector3d::Constant(NAN);
  const MagSetup setup = SetUpMagnetometer(config, std::make_shared<const Sequence>(gaps));
  EXPECT_NE(
      setup.start_warning.find("mx,my,mz: " + std::to_string((gaps.mag.size() + 9) / 10) + " of " +
                               std::to_string(gaps.mag.size()) + " samples are empty"),
      std::string::npos)
      << setup.start_warning;
  EXPECT_TRUE(
      SetUpMagnetometer(config, std::make_shared<const Sequence>(base)).start_warning.empty());
}

}  // namespace
}  // namespace magnetometer
}  // namespace pemcal
