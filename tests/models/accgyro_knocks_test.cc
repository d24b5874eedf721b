// Knocks in the rests: the rest detector's knock removal
// (framework/stationary.h) on the hand-held protocol, with the mirror run that
// keeps them in.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "models/accgyro/accgyro_plugin.h"
#include "models/accgyro/accgyro_simulator.h"
#include "models/register_models.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::AccGyroConfig;
using accgyro::ProfileSegment;
using accgyro::SimulationOptions;

// Knocks in the rests (framework/stationary.h): the hand-held protocol with
// two one-sample knocks of 0.3 m/s^2 (15 s.d.) in random directions in each
// of its 14 rests, small enough that the windowed rest detector keeps the
// rests whole. With the knocks taken out, D and b_a stay within 4 standard
// errors of the truth and the mean NIS is 3 (within 0.15, its sampling error
// is 0.02). With knock_sigma: 0 (the mirror) the knocks of the first rest
// inflate the accelerometer noise taken from it, and the mean NIS falls to
// 2.55 (measured): the filter then trusts every sample less than it should.
TEST(Knocks, AreLeftOutOfTheRests) {
  SimulationOptions sim = testing::HandHeldSimulation(0.0, 0.0);
  accgyro::SimulatedTruth truth;
  Sequence seq = accgyro::Simulate(sim, 9, &truth);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  double t_rest = 0.0;
  int knocks = 0;
  for (const ProfileSegment& s : sim.profile) {
    if (s.axis < 0) {
      for (double at : {0.6, 1.3}) {
        Eigen::Vector3d u(normal(rng), normal(rng), normal(rng));
        seq.acc[static_cast<int>(std::lround((t_rest + at) * sim.sample_rate_hz))] +=
            0.3 * u.normalized();
        ++knocks;
      }
    }
    t_rest += s.duration_s;
  }
  auto log = std::make_shared<const Sequence>(std::move(seq));
  auto fit = [&](double knock_sigma, double* max_z, double* mean_nis, long* found) {
    AccGyroConfig c;
    c.stationary.window_s = 0.5;
    c.gravity = sim.gravity;
    c.stationary.knock_sigma = knock_sigma;
    ModelRegistry registry("model");
    RegisterBuiltinModels(&registry);
    const std::unique_ptr<CalibrationProblem> problem =
        registry.Create("accgyro")->CreateProblem(c, log);
    const std::unique_ptr<Objective> objective =
        problem->MakeObjective(DerivativeMethod::kAutoDiff);
    Eigen::VectorXd x = problem->layout().FreeValues();
    const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
    ASSERT_TRUE(s.IsConverged()) << s.BriefReport();
    double cost;
    Eigen::VectorXd g;
    Eigen::MatrixXd fisher;
    ASSERT_TRUE(objective->Evaluate(x, &cost, &g, &fisher));
    const Eigen::VectorXd se = fisher.inverse().diagonal().cwiseSqrt();
    Eigen::VectorXd full = problem->layout().Expand(x);
    for (int i = 0; i < 9; ++i) full[accgyro::kGainOffset + i] = truth.gain(i / 3, i % 3);
    full.segment<3>(accgyro::kAccBiasOffset) = truth.acc_bias;
    *max_z = (x - problem->layout().FreeValues(full)).cwiseQuotient(se).cwiseAbs().maxCoeff();
    *mean_nis = problem->Diagnose(problem->layout().Expand(x)).mean_nis;
    *found = 0;
    for (const NamedValue& v : problem->Extras()) {
      if (v.name == "stationary.knocks") *found = std::lround(v.values[0]);
    }
  };
  double z_out, nis_out, z_in, nis_in;
  long found_out, found_in;
  fit(8.0, &z_out, &nis_out, &found_out);
  fit(0.0, &z_in, &nis_in, &found_in);
  std::printf(
      "%d knocks: taken out (%ld samples) max |error| / s.e. %.2f, mean NIS %.2f; kept in "
      "%.2f, %.2f\n",
      knocks,
      found_out,
      z_out,
      nis_out,
      z_in,
      nis_in);
  EXPECT_GE(found_out, knocks);
  EXPECT_EQ(found_in, 0);
  EXPECT_LT(z_out, 4.0);
  EXPECT_NEAR(nis_out, 3.0, 0.15);
  EXPECT_LT(nis_in, 3.0 - 0.3);
}

}  // namespace
}  // namespace pemcal
