// The Gauss-Newton (trust-region) backend on objectives with known minima:
// its statuses, its steps, its evaluations and its option handling.
#include "optimizers/gauss_newton.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <sstream>
#include <vector>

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
  EXPECT_NEAR(s.records[0].ratio, 1.0, 1e-9);  // the model is the cost
  EXPECT_LT((x - objective.minimum()).lpNorm<Eigen::Infinity>(), 1e-10);
  EXPECT_NEAR(s.final_cost, 7.0, 1e-12);
  EXPECT_LT(s.scaled_gradient, 1e-9);
  EXPECT_LT(s.gradient_max_norm, 1e-9);
}

TEST(GaussNewtonTest, RosenbrockConverges) {
  RosenbrockObjective objective;
  Eigen::VectorXd x = Eigen::Vector2d(-1.2, 1.0);
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_LE(s.scaled_gradient, s.scaled_gradient_tolerance);
  EXPECT_NEAR(x[0], 1.0, 1e-4);
  EXPECT_NEAR(x[1], 1.0, 1e-4);
  EXPECT_LT(s.final_cost, 1e-8);
  EXPECT_EQ(static_cast<int>(s.records.size()), s.iterations);
  for (std::size_t i = 1; i < s.records.size(); ++i) {
    EXPECT_LT(s.records[i].cost, s.records[i - 1].cost);  // only decreasing steps are taken
  }
}

TEST(GaussNewtonTest, ConvergedStartTakesNoStep) {
  const auto objective = MakeQuadratic();
  Eigen::VectorXd x = objective.minimum();
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kConverged);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(x, objective.minimum());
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
  EXPECT_FALSE(s.IsConverged());
  EXPECT_GT(s.scaled_gradient, s.scaled_gradient_tolerance);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(x, x0);
  EXPECT_DOUBLE_EQ(s.final_cost, s.initial_cost);
}

// An objective whose gradient is wrong by a constant: the cost cannot be
// lowered along what the gradient says, so no step is ever accepted. The old
// line search ended such runs "roundoff_limited" (reported as usable); the
// status must say the run stalled with a large scaled gradient.
class WrongGradientObjective : public testing::QuadraticObjective {
 public:
  WrongGradientObjective()
      : QuadraticObjective(Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero()) {}

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    QuadraticObjective::Compute(x, cost, gradient, fisher);
    if (gradient) *gradient += Eigen::Vector2d(1.0, 0.0);
  }
};

TEST(GaussNewtonTest, NoDecreaseIsStalledNotConverged) {
  WrongGradientObjective objective;
  Eigen::VectorXd x = Eigen::Vector2d::Zero();  // the true minimum; the gradient says otherwise
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kStalled) << s.BriefReport();
  EXPECT_TRUE(s.IsUsable());
  EXPECT_FALSE(s.IsConverged());
  EXPECT_NEAR(s.scaled_gradient, 1.0, 1e-12);
  EXPECT_NE(s.message.find("scaled gradient"), std::string::npos) << s.message;
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(x, Eigen::VectorXd(Eigen::Vector2d::Zero()));  // nothing worse was taken
}

// V = c + |x|^2 / 2 with a Fisher matrix four times the curvature, so that
// the scaled gradient is |x| / 2. Started at |x| = 0.0057 with c = 1e11, the
// whole decrease left (1.6e-5) is about one ulp of V (1.5e-5): no step can
// show a decrease, while the scaled gradient, 0.0028, is above 1e-3.
class CreepingObjective : public testing::QuadraticObjective {
 public:
  explicit CreepingObjective(double c)
      : QuadraticObjective(Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero(), c) {}

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    QuadraticObjective::Compute(x, cost, gradient, fisher);
    if (fisher) *fisher *= 4.0;
  }
};

TEST(GaussNewtonTest, NoDecreaseBelowTheCostsRoundingIsConverged) {
  CreepingObjective objective(1e11);
  Eigen::VectorXd x = Eigen::Vector2d(0.004, -0.004);
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  // Converged through the rounding floor, not the tolerance: the scaled
  // gradient is above it, and its model decrease below 1e-14 |V| = 1e-3.
  EXPECT_GT(s.scaled_gradient, s.scaled_gradient_tolerance) << s.BriefReport();
  EXPECT_LE(0.5 * s.scaled_gradient * s.scaled_gradient, 1e-3);
  EXPECT_NE(s.message.find("precision of the cost"), std::string::npos) << s.message;
  EXPECT_LT(x.norm(), 0.0057);
}

TEST(GaussNewtonTest, WithoutTheOffsetTheSameCreepConvergesByTolerance) {
  CreepingObjective objective(0.0);
  Eigen::VectorXd x = Eigen::Vector2d(0.004, -0.004);
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_LE(s.scaled_gradient, s.scaled_gradient_tolerance);
  EXPECT_EQ(s.message.find("precision of the cost"), std::string::npos) << s.message;
}

// A real stall on a large cost stays a stall: the decrease the wrong gradient
// promises (1/2) is far above the rounding of V.
TEST(GaussNewtonTest, AStallOnALargeCostIsNotTakenForRounding) {
  class Offset : public WrongGradientObjective {
   protected:
    void Compute(const Eigen::VectorXd& x,
                 double* cost,
                 Eigen::VectorXd* gradient,
                 Eigen::MatrixXd* fisher) const override {
      WrongGradientObjective::Compute(x, cost, gradient, fisher);
      *cost += 1e11;
    }
  } objective;
  Eigen::VectorXd x = Eigen::Vector2d::Zero();
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kStalled) << s.BriefReport();
}

// Fails the evaluations whose call numbers are listed (1 = the first call).
class FailingCalls : public testing::QuadraticObjective {
 public:
  explicit FailingCalls(std::set<long> failing)
      : QuadraticObjective(MakeQuadratic()), failing_(std::move(failing)) {}
  bool HasCurvature() const override { return true; }

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    QuadraticObjective::Compute(x, cost, gradient, fisher);
    if (failing_.count(calls())) *cost = std::nan("");
  }

 private:
  std::set<long> failing_;
};

// After a rejected step, trial points are evaluated for the cost alone; once
// steps are accepted again with a good ratio, the next trial point is
// evaluated with its derivatives at once. The line-search version never went
// back to that after its first rejection: every later iteration cost an
// extra pass over the data.
TEST(GaussNewtonTest, SpeculationResumesAfterARejection) {
  FailingCalls objective({2});  // call 1: the start; call 2: the first trial point
  Eigen::VectorXd x = Eigen::Vector3d(50.0, 50.0, -50.0);
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_LT((x - objective.minimum()).norm(), 1e-9);
  ASSERT_GE(s.iterations, 2) << "the rejection must shrink the first step";
  // The one cost-only evaluation is the trial right after the rejection.
  EXPECT_EQ(s.evaluations.cost, 1) << s.BriefReport();
  EXPECT_EQ(s.evaluations.gradient, 0);
  // The start, the failed speculative trial, the derivatives at the point
  // accepted after it, then one speculative evaluation per later iteration.
  EXPECT_EQ(s.evaluations.curvature, 3 + (s.iterations - 1)) << s.BriefReport();
}

// A noise log-s.d. started far below the residuals: per sample the cost is
// s + r e^(-2 s) / 2 (r the mean squared residual), its Fisher information 2.
// The first Gauss-Newton step is (r e^(-2 s0) - 1) / 2, about e^10 / 2 here,
// and lowers the cost; a line search or a lax acceptance takes it and then
// crawls back at 1/2 per iteration. The trust region must reach the optimum
// without ever standing far above it.
class LogSdObjective : public testing::TestObjective {
 public:
  int NumParameters() const override { return 1; }
  static constexpr double kSamples = 1000.0, kR = 4.0;
  static double Optimum() { return 0.5 * std::log(kR); }

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    const double s = x[0], e = kR * std::exp(-2.0 * s);
    *cost = kSamples * (s + 0.5 * e);
    if (gradient) *gradient = Eigen::VectorXd::Constant(1, kSamples * (1.0 - e));
    if (fisher) *fisher = Eigen::MatrixXd::Constant(1, 1, 2.0 * kSamples);
  }
};

TEST(GaussNewtonTest, NoiseLogSdFromFarBelowReachesTheOptimumWithoutOvershooting) {
  LogSdObjective objective;
  Eigen::VectorXd x = Eigen::VectorXd::Constant(1, LogSdObjective::Optimum() - 5.0);
  const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_NEAR(x[0], LogSdObjective::Optimum(), 1e-6);
  EXPECT_LE(s.iterations, 25) << s.BriefReport();
  // Every point the run stood on (the run stopped after k iterations) lies
  // below the optimum + 1.5, a noise s.d. 4.5 times too large at most.
  for (int k = 1; k <= s.iterations; ++k) {
    GaussNewtonOptions options;
    options.max_iterations = k;
    Eigen::VectorXd xk = Eigen::VectorXd::Constant(1, LogSdObjective::Optimum() - 5.0);
    GaussNewtonOptimizer(options).Minimize(objective, &xk);
    EXPECT_LT(xk[0], LogSdObjective::Optimum() + 1.5) << "after " << k << " iterations";
  }
}

// A mean mu and a noise log-s.d. s: per sample the cost is
// s + (sigma0^2 + (mu - m)^2) e^(-2 s) / 2, the mean squared residual being
// the noise sigma0^2 plus the mean's error. The Fisher information is
// diag(e^(-2 s), 2): no cross term, although the cost has one. Started with
// the mean 10 sigma0 off and s at the noise (as the rests give it), the
// joint Gauss-Newton step moves mu to m and s up by (101 - 1) / 2 = 50:
// the residuals the mean step removes are read as noise. The split step
// (StepGroups {0, 1}) must find that the model part alone is the better
// step.
class MeanAndLogSdObjective : public testing::TestObjective {
 public:
  explicit MeanAndLogSdObjective(bool groups) : groups_(groups) {}
  int NumParameters() const override { return 2; }
  std::vector<int> StepGroups() const override {
    return groups_ ? std::vector<int>{0, 1} : std::vector<int>{};
  }
  static constexpr double kSamples = 1000.0, kMean = 3.0, kSigma0 = 0.1;
  static Eigen::Vector2d Optimum() { return {kMean, std::log(kSigma0)}; }
  static Eigen::VectorXd Start() {
    return Eigen::Vector2d(kMean + 10.0 * kSigma0, std::log(kSigma0));
  }

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    const double w = std::exp(-2.0 * x[1]), d = x[0] - kMean;
    const double r = kSigma0 * kSigma0 + d * d;
    *cost = kSamples * (x[1] + 0.5 * r * w);
    if (gradient) *gradient = kSamples * Eigen::Vector2d(d * w, 1.0 - r * w);
    if (fisher) *fisher = kSamples * Eigen::Vector2d(w, 2.0).asDiagonal();
  }

 private:
  bool groups_;
};

TEST(GaussNewtonTest, SplitStepKeepsTheNoiseWhereTheModelStepLeavesNoResidual) {
  MeanAndLogSdObjective split(true), joint(false);
  Eigen::VectorXd xs = MeanAndLogSdObjective::Start(), xj = MeanAndLogSdObjective::Start();
  const Summary s = GaussNewtonOptimizer().Minimize(split, &xs);
  const Summary j = GaussNewtonOptimizer().Minimize(joint, &xj);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  ASSERT_EQ(j.termination, TerminationType::kConverged) << j.BriefReport();
  // Converged means within about 1e-3 standard errors (the scaled-gradient
  // tolerance): 3e-6 in mu, 2.2e-5 in s.
  EXPECT_LT((xs - MeanAndLogSdObjective::Optimum()).norm(), 3e-5);
  EXPECT_LT((xj - MeanAndLogSdObjective::Optimum()).norm(), 3e-5);
  // The first split step is the mean's part alone, which lands on the
  // optimum: one iteration, and its derivatives are those of the start and
  // of the one accepted point.
  EXPECT_EQ(s.iterations, 1) << s.BriefReport();
  EXPECT_EQ(s.evaluations.curvature, 2) << s.BriefReport();
  // Without the groups the same problem needs more passes with derivatives
  // (the joint step is rejected or overshoots in s), so the test above
  // cannot pass by the problem being easy.
  EXPECT_GT(j.evaluations.curvature, s.evaluations.curvature) << j.BriefReport();
}

TEST(GaussNewtonTest, SplitStepIsNotTriedNearTheOptimum) {
  // Standard errors at the optimum: 1 / sqrt(N e^(-2 s)) = 0.00316 in mu,
  // 1 / sqrt(2 N) = 0.0224 in s.
  const Eigen::Vector2d se(0.1 / std::sqrt(1000.0), 1.0 / std::sqrt(2000.0));
  for (const double k : {0.3, 3.0}) {
    // 0.3: both parts of the step are shorter than one standard error; 3:
    // both are longer, but the scaled gradient (about 4) is below 10.
    MeanAndLogSdObjective objective(true);
    Eigen::VectorXd x = MeanAndLogSdObjective::Optimum() + k * se;
    const Summary s = GaussNewtonOptimizer().Minimize(objective, &x);
    ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
    EXPECT_EQ(s.evaluations.cost, 0) << k << ": " << s.BriefReport();
  }
}

TEST(GaussNewtonTest, InvalidOptionsAreReportedWithoutEvaluating) {
  const auto objective = MakeQuadratic();
  GaussNewtonOptions options;
  options.min_trust_radius = 2.0 * options.max_trust_radius;
  Eigen::VectorXd x = Eigen::Vector3d::Zero();
  const Summary s = GaussNewtonOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(s.termination, TerminationType::kInvalidOptions);
  EXPECT_FALSE(s.IsUsable());
  EXPECT_NE(s.message.find("min_trust_radius"), std::string::npos) << s.message;
  EXPECT_EQ(objective.calls(), 0);
}

// The configuration errors of an `optimizer` section, as one text ("" if none).
std::string ConfigErrors(const std::string& section) {
  const ConfigNode cfg = ConfigNode::LoadString("optimizer: " + section + "\n", "test.yaml");
  GaussNewtonOptions::FromConfig(cfg.Section("optimizer"));
  try {
    cfg.Finish();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(GaussNewtonTest, ConfigErrorsNameEveryBadKey) {
  const std::string what =
      ConfigErrors("{name: gauss_newton, max_iterations: -1, scaled_gradient_tolerance: 0}");
  EXPECT_NE(what.find("optimizer.max_iterations"), std::string::npos) << what;
  EXPECT_NE(what.find("optimizer.scaled_gradient_tolerance"), std::string::npos) << what;
}

// The keys of the line-search version are refused at parse time, before any
// log is read, each named (armijo_c1: 0.5 used to pass the parser and fail
// only when the optimizer started).
TEST(GaussNewtonTest, RemovedLineSearchKeysAreRefusedWhenRead) {
  for (const char* key : {"line_search: wolfe",
                          "armijo_c1: 0.5",
                          "wolfe_c2: 1.0",
                          "max_line_search_evaluations: 3",
                          "decrement_tolerance: 1e-10",
                          "parameter_tolerance: 1e-10"}) {
    SCOPED_TRACE(key);
    const std::string what = ConfigErrors(std::string("{name: gauss_newton, ") + key + "}");
    const std::string name = std::string(key).substr(0, std::string(key).find(':'));
    EXPECT_NE(what.find("optimizer." + name), std::string::npos) << what;
    EXPECT_NE(what.find("no longer used"), std::string::npos) << what;
  }
}

// Whatever FromConfig accepts, Validate accepts: the boundary values of
// every key, and a mix of them.
TEST(GaussNewtonTest, EveryAcceptedConfigurationIsValid) {
  const char* cases[] = {
      "{max_iterations: 0, scaled_gradient_tolerance: 1e-12, stall_iterations: 1}",
      "{max_iterations: 100000, scaled_gradient_tolerance: 1000, function_tolerance: 1}",
      "{initial_trust_radius: 0, min_trust_radius: 0, max_trust_radius: 1e-300}",
      "{initial_trust_radius: 5, max_trust_radius: 5, min_trust_radius: 4.999}",
      "{max_consecutive_rejections: 1, function_tolerance: 0}",
  };
  for (const char* c : cases) {
    SCOPED_TRACE(c);
    const ConfigNode cfg = ConfigNode::LoadString(std::string("optimizer: ") + c + "\n", "t.yaml");
    const GaussNewtonOptions o = GaussNewtonOptions::FromConfig(cfg.Section("optimizer"));
    EXPECT_NO_THROW(cfg.Finish());
    EXPECT_EQ(o.Validate(), "");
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

// The subproblem: inside the region the Gauss-Newton step; on the boundary
// the step has the radius' length and beats every other point of the ball
// sampled along the boundary; a singular matrix (a gauge) is no problem.
TEST(TrustRegionModelTest, SolvesTheSubproblem) {
  Eigen::MatrixXd A(3, 3);
  A << 4.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1e-14;  // a gauge: (0, 0, 1), no gradient along it
  const Eigen::Vector3d c(1.0, -2.0, 0.0);
  const internal::TrustRegionModel model(A, c);
  ASSERT_TRUE(model.ok());
  auto m = [&](const Eigen::VectorXd& p) { return c.dot(p) + 0.5 * p.dot(A * p); };
  double predicted;
  bool boundary;
  const Eigen::VectorXd inside = model.Step(1e6, &predicted, &boundary);
  EXPECT_FALSE(boundary);
  EXPECT_LT((A * inside + c).norm(), 1e-9);  // the unconstrained minimiser
  EXPECT_NEAR(predicted, -m(inside), 1e-9);
  for (const double radius : {0.01, 0.1, 0.5}) {
    SCOPED_TRACE(radius);
    const Eigen::VectorXd p = model.Step(radius, &predicted, &boundary);
    EXPECT_TRUE(boundary);
    EXPECT_NEAR(p.norm(), radius, 1e-9 * radius);
    EXPECT_NEAR(predicted, -m(p), 1e-12);
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d q = Eigen::Vector3d::Random().normalized() * radius;
      EXPECT_LE(m(p), m(q) + 1e-12);
    }
  }
}

}  // namespace
}  // namespace pemcal
