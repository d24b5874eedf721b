// The Gauss-Newton backend on objectives with known minima, and its option
// handling.
#include "optimizers/gauss_newton.h"

#include <gtest/gtest.h>

#include <sstream>

#include "framework/error.h"
#include "tests/optimizers/test_objectives.h"

namespace pemcal {
namespace {

using testing::MakeQuadratic;
using testing::RosenbrockObjective;

TEST(GaussNewtonTest, QuadraticConvergesInOneStep) {
  const auto objective = MakeQuadratic();
  Eigen::VectorXd x = Eigen::Vector3d(5.0, 5.0, -5.0);
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.message;
  EXPECT_EQ(s.iterations, 1) << s.BriefReport();
  ASSERT_EQ(s.records.size(), 1u);
  EXPECT_DOUBLE_EQ(s.records[0].step_size, 1.0);  // the full step, no backtracking
  EXPECT_LT((x - objective.minimum()).lpNorm<Eigen::Infinity>(), 1e-10);
  EXPECT_NEAR(s.final_cost, 7.0, 1e-12);
  EXPECT_LT(s.gradient_max_norm, 1e-9);
}

TEST(GaussNewtonTest, RosenbrockConverges) {
  for (const bool wolfe : {false, true}) {
    SCOPED_TRACE(wolfe ? "wolfe" : "armijo");
    RosenbrockObjective objective;
    GaussNewtonOptions options;
    options.wolfe = wolfe;
    Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
    const Summary s = GaussNewtonOptimizer(options).Minimize(objective, &x);
    ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
    EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
    EXPECT_NEAR(x[0], 1.0, 1e-6);
    EXPECT_NEAR(x[1], 1.0, 1e-6);
    EXPECT_LT(s.final_cost, 1e-12);
    EXPECT_LT(s.final_cost, s.initial_cost);
    EXPECT_EQ(static_cast<int>(s.records.size()), s.iterations);
    EXPECT_GT(s.evaluations.curvature, 0);
  }
}

TEST(GaussNewtonTest, ZeroIterationsGiveMaxIterations) {
  const auto objective = MakeQuadratic();
  GaussNewtonOptions options;
  options.max_iterations = 0;
  const Eigen::VectorXd x0 = Eigen::Vector3d(5.0, 5.0, -5.0);
  Eigen::VectorXd x = x0;
  const Summary s = GaussNewtonOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kMaxIterations);
  EXPECT_TRUE(s.IsUsable());
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(x, x0);
  EXPECT_DOUBLE_EQ(s.final_cost, s.initial_cost);
}

TEST(GaussNewtonTest, InvalidOptionsAreReportedWithoutEvaluating) {
  const auto objective = MakeQuadratic();
  GaussNewtonOptions options;
  options.armijo_c1 = 0.7;
  Eigen::VectorXd x = Eigen::Vector3d::Zero();
  const Summary s = GaussNewtonOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kInvalidOptions);
  EXPECT_FALSE(s.IsUsable());
  EXPECT_NE(s.message.find("armijo_c1"), std::string::npos) << s.message;
  EXPECT_EQ(objective.calls(), 0);
}

TEST(GaussNewtonTest, ConfigErrorsNameEveryBadKey) {
  const ConfigNode cfg = ConfigNode::LoadString(
      "optimizer: {name: gauss_newton, max_iterations: -1, line_search: cubic}\n", "test.yaml");
  GaussNewtonOptions::FromConfig(cfg.Section("optimizer"));
  try {
    cfg.Finish();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("optimizer.max_iterations"), std::string::npos) << what;
    EXPECT_NE(what.find("optimizer.line_search"), std::string::npos) << what;
    EXPECT_NE(what.find("armijo, wolfe"), std::string::npos) << what;
  }
}

TEST(GaussNewtonTest, IterationLogHasOneRowPerIteration) {
  RosenbrockObjective objective;
  GaussNewtonOptimizer optimizer;
  std::ostringstream log;
  optimizer.set_log(&log);
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = optimizer.Minimize(objective, &x);
  int lines = 0;
  for (char c : log.str()) lines += c == '\n';
  EXPECT_EQ(lines, s.iterations + 2);  // header, the start, one row per iteration
}

}  // namespace
}  // namespace pemcal
