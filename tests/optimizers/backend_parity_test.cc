// Every backend reaches the same maximum-likelihood estimate as Gauss-Newton
// on one simulated log (the poster protocol, nuisance parameters known), and
// every backend solves a small nonlinear problem.
//
// The tolerances in the cases are tighter than the defaults so that the
// first-order methods, which approach the optimum linearly, get to within
// 1e-3 standard errors of it.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "apps/pemcal/commands.h"
#include "optimizers/gauss_newton.h"
#include "tests/optimizers/test_objectives.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct BackendCase {
  std::string label;
  std::string yaml;  ///< the `optimizer` section
};

std::ostream& operator<<(std::ostream& out, const BackendCase& c) { return out << c.label; }

std::unique_ptr<Optimizer> MakeOptimizer(const std::string& yaml) {
  const ConfigNode cfg = ConfigNode::LoadString("optimizer: " + yaml + "\n", "case.yaml");
  const ConfigNode section = cfg.Section("optimizer");
  auto optimizer = Optimizers().Create(section.GetString("name", ""), section);
  cfg.Finish();  // no unknown or invalid keys in the cases
  return optimizer;
}

const BackendCase kCases[] = {
    {"gauss_newton", "{name: gauss_newton}"},
    {"nlopt_LD_LBFGS",
     "{name: nlopt, algorithm: LD_LBFGS, ftol_rel: 1e-15, xtol_rel: 1e-12, "
     "max_evaluations: 5000}"},
    {"nlopt_LD_SLSQP",
     "{name: nlopt, algorithm: LD_SLSQP, ftol_rel: 1e-15, xtol_rel: 1e-12, "
     "max_evaluations: 5000}"},
    {"ceres_LBFGS",
     "{name: ceres, line_search_direction: LBFGS, function_tolerance: 1e-15, "
     "gradient_tolerance: 1e-6, parameter_tolerance: 1e-12, max_num_iterations: 1000}"},
    {"ceres_BFGS",
     "{name: ceres, line_search_direction: BFGS, function_tolerance: 1e-15, "
     "gradient_tolerance: 1e-6, parameter_tolerance: 1e-12, max_num_iterations: 1000}"},
};

class BackendParityTest : public ::testing::TestWithParam<BackendCase> {
 protected:
  // One log and its Gauss-Newton optimum for every case.
  static void SetUpTestSuite() {
    problem_ = new testing::SimulatedProblem(
        testing::MakeSimulatedProblem(testing::PosterSimulation(), 11, /*known_nuisance=*/true));
    objective_ = testing::AutoDiff(*problem_).release();
    x0_ = new Eigen::VectorXd(problem_->setup.layout.FreeValues());
    x_gn_ = new Eigen::VectorXd(*x0_);
    const Summary s = GaussNewtonOptimizer().Minimize(*objective_, x_gn_);
    ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
    cost_gn_ = s.final_cost;
    double cost;
    Eigen::VectorXd g;
    Eigen::MatrixXd fisher;
    ASSERT_TRUE(objective_->Evaluate(*x_gn_, &cost, &g, &fisher));
    se_ = new Eigen::VectorXd(Eigen::MatrixXd(fisher.inverse()).diagonal().cwiseSqrt());
    ASSERT_TRUE(se_->allFinite());
  }
  static void TearDownTestSuite() {
    delete problem_;
    delete objective_;
    delete x0_;
    delete x_gn_;
    delete se_;
  }

  static testing::SimulatedProblem* problem_;
  static Objective* objective_;
  static Eigen::VectorXd *x0_, *x_gn_, *se_;
  static double cost_gn_;
};

testing::SimulatedProblem* BackendParityTest::problem_ = nullptr;
Objective* BackendParityTest::objective_ = nullptr;
Eigen::VectorXd* BackendParityTest::x0_ = nullptr;
Eigen::VectorXd* BackendParityTest::x_gn_ = nullptr;
Eigen::VectorXd* BackendParityTest::se_ = nullptr;
double BackendParityTest::cost_gn_ = 0.0;

TEST_P(BackendParityTest, ReachesTheGaussNewtonOptimum) {
  const auto optimizer = MakeOptimizer(GetParam().yaml);
  Eigen::VectorXd x = *x0_;
  const Summary s = optimizer->Minimize(*objective_, &x);
  RecordProperty("summary", s.BriefReport());
  std::cout << "[ info     ] " << s.BriefReport() << "\n";
  // Every case is tuned to converge; a usable stop short of that fails here.
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_LE(s.scaled_gradient, s.scaled_gradient_tolerance) << s.BriefReport();
  EXPECT_NEAR(s.final_cost, cost_gn_, 1e-8 * std::abs(cost_gn_)) << s.BriefReport();
  const Eigen::VectorXd z = (x - *x_gn_).cwiseQuotient(*se_);
  EXPECT_LT(z.lpNorm<Eigen::Infinity>(), 1e-3)
      << "parameter offsets in standard errors: " << z.transpose();
  double cost;
  ASSERT_TRUE(objective_->Evaluate(x, &cost, nullptr, nullptr));
  // The summary reports the cost at x (to rounding: a cost-only evaluation
  // runs the double filter, one with the gradient the Jet filter).
  EXPECT_NEAR(cost, s.final_cost, 1e-12 * std::abs(cost));
  EXPECT_LT(s.final_cost, s.initial_cost);
  EXPECT_GT(s.iterations, 0);
  EXPECT_FALSE(s.records.empty());
  EXPECT_GT(s.evaluations.cost + s.evaluations.gradient + s.evaluations.curvature, 0);
}

TEST_P(BackendParityTest, SolvesRosenbrock) {
  const auto optimizer = MakeOptimizer(GetParam().yaml);
  testing::RosenbrockObjective objective;
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = optimizer->Minimize(objective, &x);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_NE(s.termination, TerminationType::kMaxIterations) << s.BriefReport();
  EXPECT_NEAR(x[0], 1.0, 1e-5) << s.BriefReport();
  EXPECT_NEAR(x[1], 1.0, 1e-5) << s.BriefReport();
}

TEST_P(BackendParityTest, IterationLogMatchesRecords) {
  const auto optimizer = MakeOptimizer(GetParam().yaml);
  std::ostringstream log;
  optimizer->set_log(&log);
  testing::RosenbrockObjective objective;
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = optimizer->Minimize(objective, &x);
  int lines = 0;
  for (char c : log.str()) lines += c == '\n';
  EXPECT_EQ(lines, static_cast<int>(s.records.size()) + 2) << log.str();  // header, start, rows
  for (std::size_t i = 1; i < s.records.size(); ++i) {
    EXPECT_LE(s.records[i].cost, s.records[i - 1].cost);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends,
                         BackendParityTest,
                         ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<BackendCase>& info) {
                           return info.param.label;
                         });

// Derivative-free NLopt algorithms solve the small problem too.
TEST(NloptDerivativeFreeTest, SolvesRosenbrock) {
  for (const char* algorithm : {"LN_BOBYQA", "LN_NELDERMEAD", "LN_SBPLX"}) {
    SCOPED_TRACE(algorithm);
    const auto optimizer =
        MakeOptimizer(std::string("{name: nlopt, algorithm: ") + algorithm +
                      ", ftol_rel: 0, ftol_abs: 1e-20, xtol_rel: 1e-10, max_evaluations: 20000, "
                      "initial_step: 0.1}");
    testing::RosenbrockObjective objective;
    Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
    const Summary s = optimizer->Minimize(objective, &x);
    ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
    EXPECT_NEAR(x[0], 1.0, 1e-4) << s.BriefReport();
    EXPECT_NEAR(x[1], 1.0, 1e-4) << s.BriefReport();
    // The gradient only at the start; gradient and Fisher once at the end,
    // for the common convergence test.
    EXPECT_EQ(s.evaluations.gradient, 1);
    EXPECT_EQ(s.evaluations.curvature, 1);
    EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  }
}

}  // namespace
}  // namespace pemcal
