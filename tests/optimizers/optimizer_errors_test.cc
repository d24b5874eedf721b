// How the backends report bad names, bad options, points outside the
// objective's domain, and exceptions thrown by the objective.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "optimizers/ceres_optimizer.h"
#include "optimizers/nlopt_optimizer.h"
#include "tests/optimizers/test_objectives.h"

namespace pemcal {
namespace {

using testing::MakeQuadratic;
using testing::RosenbrockObjective;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The Error text of reading `yaml` (an `optimizer` section) through the registry.
std::string ConfigErrorOf(const std::string& yaml) {
  const ConfigNode cfg = ConfigNode::LoadString("optimizer: " + yaml + "\n", "bad.yaml");
  const ConfigNode section = cfg.Section("optimizer");
  try {
    Optimizers().Create(section.GetString("name", ""), section);
    cfg.Finish();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OptimizerRegistryTest, KnowsEveryBackend) {
  for (const char* name : {"gauss_newton", "nlopt", "ceres"}) {
    EXPECT_TRUE(Optimizers().Has(name)) << name;
    EXPECT_FALSE(Optimizers().Description(name).empty()) << name;
  }
}

TEST(OptimizerRegistryTest, UnknownBackendListsAcceptedNames) {
  const std::string what = ConfigErrorOf("{name: levmar}");
  EXPECT_TRUE(Contains(what, "unknown optimizer 'levmar'")) << what;
  EXPECT_TRUE(Contains(what, "expected one of: ceres, gauss_newton, nlopt")) << what;
}

TEST(NloptOptionsTest, UnknownAlgorithmListsNloptNames) {
  const std::string what = ConfigErrorOf("{name: nlopt, algorithm: LD_BFGS}");
  EXPECT_TRUE(Contains(what, "optimizer.algorithm")) << what;
  EXPECT_TRUE(Contains(what, "unknown value 'LD_BFGS'")) << what;
  for (const char* name : {"LD_LBFGS", "LD_SLSQP", "LD_MMA", "LN_BOBYQA", "LN_NELDERMEAD"}) {
    EXPECT_TRUE(Contains(what, name)) << name << " missing from: " << what;
  }
}

TEST(NloptOptionsTest, NamesComeFromNlopt) {
  const auto names = NloptAlgorithmNames();
  EXPECT_GT(names.size(), 40u);
  for (const auto& n : names) EXPECT_TRUE(IsNloptAlgorithm(n)) << n;
  EXPECT_FALSE(IsNloptAlgorithm("LD_BFGS"));
  EXPECT_FALSE(IsNloptAlgorithm(""));
}

TEST(NloptOptionsTest, EveryProblemIsReportedAtOnce) {
  const std::string what = ConfigErrorOf(
      "{name: nlopt, algorithm: GN_DIRECT, max_evaluations: 0, ftol_rel: -1, typo: 1}");
  EXPECT_TRUE(Contains(what, "optimizer.bounds")) << what;  // global algorithms need a box
  EXPECT_TRUE(Contains(what, "optimizer.max_evaluations")) << what;
  EXPECT_TRUE(Contains(what, "optimizer.ftol_rel")) << what;
  EXPECT_TRUE(Contains(what, "optimizer.typo")) << what;
}

TEST(NloptOptionsTest, BoundsTakeOneBoxKind) {
  EXPECT_TRUE(Contains(ConfigErrorOf("{name: nlopt, bounds: {relative_box: 0.5, absolute_box: 1}}"),
                       "not both"));
  EXPECT_TRUE(Contains(ConfigErrorOf("{name: nlopt, bounds: {}}"), "relative_box"));
  EXPECT_EQ(ConfigErrorOf("{name: nlopt, bounds: {relative_box: 0.5}}"), "");
}

TEST(CeresOptionsTest, UnknownNamesListCeresNames) {
  const std::string what =
      ConfigErrorOf("{name: ceres, line_search_direction: lbfgs, line_search_type: MORE}");
  EXPECT_TRUE(Contains(what, "optimizer.line_search_direction")) << what;
  EXPECT_TRUE(Contains(what, "BFGS, LBFGS, NONLINEAR_CONJUGATE_GRADIENT, STEEPEST_DESCENT"))
      << what;
  EXPECT_TRUE(Contains(what, "optimizer.line_search_type")) << what;
  EXPECT_TRUE(Contains(what, "ARMIJO, WOLFE")) << what;
}

TEST(CeresOptionsTest, CeresValidationMessageIsPassedOn) {
  // Ceres requires a Wolfe line search for BFGS.
  const std::string what =
      ConfigErrorOf("{name: ceres, line_search_direction: BFGS, line_search_type: ARMIJO}");
  EXPECT_TRUE(Contains(what, "Ceres rejects the options")) << what;
  CeresOptions options;
  options.line_search_direction = "BFGS";
  options.line_search_type = "ARMIJO";
  const auto objective = MakeQuadratic();
  Eigen::VectorXd x = Eigen::Vector3d::Zero();
  const Summary s = CeresOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kInvalidOptions);
  EXPECT_TRUE(Contains(s.message, "Ceres rejects the options")) << s.message;
  EXPECT_EQ(objective.calls(), 0);
}

TEST(NloptOptimizerTest, InvalidOptionsAreReportedWithoutEvaluating) {
  NloptOptions options;
  options.algorithm = "LD_BFGS";
  const auto objective = MakeQuadratic();
  Eigen::VectorXd x = Eigen::Vector3d::Zero();
  const Summary s = NloptOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kInvalidOptions);
  EXPECT_TRUE(Contains(s.message, "LD_LBFGS")) << s.message;
  EXPECT_EQ(objective.calls(), 0);
}

TEST(NloptOptimizerTest, EvaluationBudgetGivesMaxIterations) {
  NloptOptions options;
  options.max_evaluations = 3;
  RosenbrockObjective objective;
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = NloptOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kMaxIterations) << s.BriefReport();
  EXPECT_TRUE(s.IsUsable());
  // NLopt's L-BFGS checks the budget only between its line searches, so it
  // may overrun max_evaluations by a few.
  EXPECT_GE(s.iterations, 3);
  EXPECT_LT(s.iterations, 20);
  EXPECT_LE(s.final_cost, s.initial_cost);
}

TEST(NloptOptimizerTest, UnevaluableStartFails) {
  auto objective = MakeQuadratic();
  objective.set_domain_max(-1.0);
  Eigen::VectorXd x = Eigen::Vector3d::Zero();
  const Summary s = NloptOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kNumericalFailure);
  EXPECT_TRUE(Contains(s.message, "initial parameters")) << s.message;
}

// The minimum (1, -2, 0.5) lies inside the domain x[0] <= 1.5, but the first
// steps from far away overshoot it; those points are refused and counted.
TEST(NloptOptimizerTest, PointsOutsideTheDomainAreSurvivedAndCounted) {
  for (const char* algorithm : {"LD_LBFGS", "LN_BOBYQA"}) {
    SCOPED_TRACE(algorithm);
    auto objective = MakeQuadratic();
    objective.set_domain_max(1.5);
    NloptOptions options;
    options.algorithm = algorithm;
    options.initial_step = 20.0;
    Eigen::VectorXd x = Eigen::Vector3d(-20.0, 20.0, 20.0);
    const Summary s = NloptOptimizer(options).Minimize(objective, &x);
    ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
    EXPECT_LT((x - objective.minimum()).norm(), 1e-4) << s.BriefReport();
    EXPECT_TRUE(Contains(s.message, "failed (outside the objective's domain)")) << s.message;
  }
}

// An exception in Evaluate must not unwind through NLopt's C code: the run
// stops and a failed Summary carries the exception's message (no rethrow).
TEST(NloptOptimizerTest, ExceptionInObjectiveBecomesFailedSummary) {
  for (const char* algorithm : {"LD_LBFGS", "LD_SLSQP", "LN_BOBYQA", "LN_NELDERMEAD"}) {
    SCOPED_TRACE(algorithm);
    RosenbrockObjective objective;
    objective.set_throw_after(6);
    NloptOptions options;
    options.algorithm = algorithm;
    Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
    Summary s;
    EXPECT_NO_THROW(s = NloptOptimizer(options).Minimize(objective, &x));
    EXPECT_EQ(s.termination, TerminationType::kNumericalFailure) << s.BriefReport();
    EXPECT_FALSE(s.IsUsable());
    EXPECT_TRUE(Contains(s.message, "evaluation budget spent")) << s.message;
    EXPECT_TRUE(x.allFinite());
    EXPECT_LE(s.final_cost, s.initial_cost);  // x is the best point before the exception
    EXPECT_EQ(objective.calls(), 7);          // nothing evaluated after the exception
  }
}

TEST(CeresOptimizerTest, ExceptionInObjectiveBecomesFailedSummary) {
  for (const char* direction : {"LBFGS", "BFGS", "STEEPEST_DESCENT"}) {
    SCOPED_TRACE(direction);
    RosenbrockObjective objective;
    objective.set_throw_after(6);
    CeresOptions options;
    options.line_search_direction = direction;
    Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
    Summary s;
    EXPECT_NO_THROW(s = CeresOptimizer(options).Minimize(objective, &x));
    EXPECT_EQ(s.termination, TerminationType::kNumericalFailure) << s.BriefReport();
    EXPECT_TRUE(Contains(s.message, "evaluation budget spent")) << s.message;
    EXPECT_TRUE(x.allFinite());
    EXPECT_EQ(objective.calls(), 7);
  }
}

TEST(CeresOptimizerTest, ExceptionAtTheStartBecomesFailedSummary) {
  RosenbrockObjective objective;
  objective.set_throw_after(0);
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = CeresOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kNumericalFailure);
  EXPECT_TRUE(Contains(s.message, "evaluation budget spent")) << s.message;
  EXPECT_EQ(x, Eigen::Vector2d(-1.2, 1.0));
}

TEST(CeresOptimizerTest, IterationBudgetGivesMaxIterations) {
  CeresOptions options;
  options.max_num_iterations = 2;
  RosenbrockObjective objective;
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = CeresOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kMaxIterations) << s.BriefReport();
  EXPECT_EQ(s.iterations, 2);
  EXPECT_LT(s.final_cost, s.initial_cost);
  double cost;
  ASSERT_TRUE(objective.Evaluate(x, &cost, nullptr, nullptr));
  EXPECT_DOUBLE_EQ(cost, s.final_cost);  // x is the last iterate even when not converged
}

TEST(CeresOptimizerTest, UnevaluableStartFails) {
  auto objective = MakeQuadratic();
  objective.set_domain_max(-1.0);
  Eigen::VectorXd x = Eigen::Vector3d::Zero();
  const Summary s = CeresOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kNumericalFailure);
  EXPECT_TRUE(Contains(s.message, "initial parameters")) << s.message;
}

// A backend's own loose stopping test ends the run but is not convergence:
// with the scaled gradient still far above its tolerance the status is
// stalled (NLopt and Ceres used to report such stops as converged).
TEST(BackendStatusTest, LooseOwnToleranceIsStalledNotConverged) {
  NloptOptions nlopt;
  nlopt.ftol_rel = 0.5;
  CeresOptions ceres;
  ceres.function_tolerance = 0.5;
  const Optimizer* optimizers[] = {new NloptOptimizer(nlopt), new CeresOptimizer(ceres)};
  for (const Optimizer* optimizer : optimizers) {
    SCOPED_TRACE(optimizer->name());
    RosenbrockObjective objective;
    Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
    const Summary s = optimizer->Minimize(objective, &x);
    EXPECT_EQ(s.termination, TerminationType::kStalled) << s.BriefReport();
    EXPECT_TRUE(s.IsUsable());
    EXPECT_GT(s.scaled_gradient, s.scaled_gradient_tolerance);
    EXPECT_TRUE(Contains(s.message, "above scaled_gradient_tolerance")) << s.message;
    delete optimizer;
  }
}

// The same run with the tolerance met at the end is converged, whatever the
// backend's own reason for stopping was (here its budget).
TEST(BackendStatusTest, BudgetStopAtTheOptimumIsConverged) {
  CeresOptions options;
  options.max_num_iterations = 200;
  options.function_tolerance = 0.0;
  options.gradient_tolerance = 0.0;
  options.parameter_tolerance = 0.0;
  const auto objective = MakeQuadratic();
  Eigen::VectorXd x = Eigen::Vector3d(5.0, 5.0, -5.0);
  const Summary s = CeresOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_LE(s.scaled_gradient, s.scaled_gradient_tolerance);
}

TEST(ScaledGradientTest, IsTheNewtonDecrementAndIgnoresAGauge) {
  Eigen::MatrixXd I(3, 3);
  I << 4.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0;  // the third parameter: no information
  const Eigen::Vector3d g(1.0, -1.0, 0.0);
  const double expected = std::sqrt(g.head<2>().dot(I.topLeftCorner(2, 2).inverse() * g.head<2>()));
  EXPECT_NEAR(ScaledGradient(g, I), expected, 1e-12);
  EXPECT_TRUE(std::isnan(ScaledGradient(Eigen::Vector3d(1.0, std::nan(""), 0.0), I)));
  // Units do not matter: rescaling a parameter leaves nu unchanged.
  const Eigen::Vector3d scale(1e3, 1e-4, 1.0);
  EXPECT_NEAR(
      ScaledGradient(scale.cwiseInverse().cwiseProduct(g),
                     scale.cwiseInverse().asDiagonal() * I * scale.cwiseInverse().asDiagonal()),
      expected,
      1e-9);
}

}  // namespace
}  // namespace pemcal
