// The outer loop of frozen weights (optimizers/frozen_weights.h): its status
// when the weights settle, when they keep moving, and when they cannot be
// recomputed. A stub problem says what each refreeze changed.
#include "optimizers/frozen_weights.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "optimizers/gauss_newton.h"
#include "tests/optimizers/test_objectives.h"

namespace pemcal {
namespace {

class StubProblem : public CalibrationProblem {
 public:
  explicit StubProblem(std::vector<double> changes) : changes_(std::move(changes)) {
    layout_.Add("x", 3, 1, Eigen::Vector3d::Zero(), "", "test", true);
  }
  const ParameterLayout& layout() const override { return layout_; }
  std::unique_ptr<Objective> MakeObjective(DerivativeMethod) const override { return nullptr; }
  Diagnostics Diagnose(const Eigen::VectorXd&) const override { return {}; }
  std::vector<NamedValue> Report(const Eigen::VectorXd&) const override { return {}; }
  int MaxOuterIterations() const override { return 3; }
  double WeightTolerance() const override { return 0.01; }
  double Refreeze(const Eigen::VectorXd&) override {
    return refreezes_ < static_cast<int>(changes_.size()) ? changes_[refreezes_++] : 0.0;
  }
  int refreezes() const { return refreezes_; }

 private:
  ParameterLayout layout_;
  std::vector<double> changes_;
  int refreezes_ = 0;
};

Summary RunOuterLoop(StubProblem* problem, FrozenWeightsSummary* out) {
  const auto objective = testing::MakeQuadratic();
  Eigen::VectorXd x = Eigen::Vector3d(5.0, 5.0, -5.0);
  *out = MinimizeWithFrozenWeights(*problem, GaussNewtonOptimizer(), objective, &x, nullptr);
  return out->summary;
}

TEST(FrozenWeightsTest, SettledWeightsKeepTheInnerStatus) {
  StubProblem problem({0.5, 0.001});
  FrozenWeightsSummary out;
  const Summary s = RunOuterLoop(&problem, &out);
  EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_TRUE(out.weights_converged);
  EXPECT_EQ(out.outer_iterations, 2);
}

TEST(FrozenWeightsTest, WeightsStillMovingAreNotConverged) {
  StubProblem problem({0.5, 0.5, 0.5, 0.5});
  FrozenWeightsSummary out;
  const Summary s = RunOuterLoop(&problem, &out);
  EXPECT_EQ(s.termination, TerminationType::kMaxIterations) << s.BriefReport();
  EXPECT_FALSE(out.weights_converged);
  EXPECT_NE(s.message.find("robust weights still changed"), std::string::npos) << s.message;
}

TEST(FrozenWeightsTest, WeightsThatCannotBeRecomputedStallTheFit) {
  StubProblem problem({std::numeric_limits<double>::infinity()});
  FrozenWeightsSummary out;
  const Summary s = RunOuterLoop(&problem, &out);
  EXPECT_EQ(s.termination, TerminationType::kStalled) << s.BriefReport();
  EXPECT_FALSE(out.weights_converged);
  EXPECT_EQ(problem.refreezes(), 1);  // no further minimisation on unconfirmed weights
}

}  // namespace
}  // namespace pemcal
