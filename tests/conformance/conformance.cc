#include "tests/conformance/conformance.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "framework/error.h"
#include "framework/statistics.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace testing {
namespace {

// A folder with the experiment file: the case's sections plus data and output.
struct Experiment {
  std::string dir, config, log, truth, result;
};

Experiment WriteExperiment(const std::string& tag, const std::string& yaml) {
  Experiment e;
  e.dir = MakeTempDir(tag);
  e.config = e.dir + "/experiment.yaml";
  e.log = e.dir + "/log.csv";
  e.truth = e.dir + "/truth.yaml";
  e.result = e.dir + "/result.yaml";
  std::ofstream(e.config) << yaml << "\ndata:\n  path: log.csv\noutput:\n  path: result.yaml\n";
  return e;
}

// The values of a dotted name ("accelerometer.bias") under `section`,
// row-major, with the given shape.
// (Recursive: assigning a ConfigNode would assign through yaml-cpp's
// reference semantics into the tree.)
Eigen::VectorXd ReadBlock(const ConfigNode& section,
                          const std::string& dotted,
                          int rows,
                          int cols) {
  const std::size_t dot = dotted.find('.');
  if (dot != std::string::npos) {
    return ReadBlock(section.Section(dotted.substr(0, dot)), dotted.substr(dot + 1), rows, cols);
  }
  if (rows == 3 && cols == 3) {
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m =
        section.GetMatrix3(dotted, Eigen::Matrix3d::Zero());
    return Eigen::Map<const Eigen::VectorXd>(m.data(), 9);
  }
  if (rows * cols == 1) {
    return Eigen::VectorXd::Constant(1, section.GetDouble(dotted, 0.0, -1e300, 1e300));
  }
  return section.GetVector(dotted, Eigen::VectorXd::Zero(rows * cols), rows * cols);
}

// One simulated calibration: the errors of the compared entries against the
// truth and their predicted variances (diagonal of the inverse Fisher).
struct Run {
  bool converged = false;
  Eigen::VectorXd error, predicted_variance;
  Eigen::MatrixXd predicted_covariance;  ///< of the compared entries (inverse Fisher)
  Eigen::VectorXd scale;  ///< max(1, largest |truth| of its block) of each compared entry
};

Run SimulateAndCalibrate(const ConformanceCase& c, const std::string& yaml, std::uint64_t seed) {
  const Experiment e = WriteExperiment("conformance_" + c.name, yaml);
  Run run;
  SimulateCommand({e.config, e.log, e.truth, seed}, nullptr);
  const CalibrationOutcome out =
      Calibrate({e.config, std::nullopt, std::nullopt, 1, std::nullopt}, nullptr);
  run.converged = out.summary.termination == TerminationType::kConverged;
  const ConfigNode truth = ConfigNode::LoadFile(e.truth).Section("parameters");
  const ParameterLayout& layout = out.problem->layout();
  const std::vector<int> free = layout.FreeIndices();
  std::vector<double> error, variance, scale;
  std::vector<int> rows;
  for (const std::string& name : c.compared_blocks) {
    const ParameterBlock* b = layout.Find(name);
    EXPECT_TRUE(b && b->free) << name << " is not a free block of " << c.name;
    if (!b || !b->free) continue;
    const Eigen::VectorXd t = ReadBlock(truth, name, b->rows, b->cols);
    for (int i = 0; i < b->size(); ++i) {
      if (!b->IsEntryFree(i)) continue;
      const int index = b->offset + i;
      const int row = static_cast<int>(std::find(free.begin(), free.end(), index) - free.begin());
      error.push_back(out.theta[index] - t[i]);
      scale.push_back(std::max(1.0, t.cwiseAbs().maxCoeff()));
      variance.push_back(out.fisher_invertible ? out.covariance(row, row) : NAN);
      rows.push_back(row);
    }
  }
  run.error = Eigen::Map<const Eigen::VectorXd>(error.data(), error.size());
  run.predicted_variance = Eigen::Map<const Eigen::VectorXd>(variance.data(), variance.size());
  run.scale = Eigen::Map<const Eigen::VectorXd>(scale.data(), scale.size());
  const int n = static_cast<int>(rows.size());
  run.predicted_covariance = Eigen::MatrixXd::Constant(n, n, NAN);
  for (int i = 0; out.fisher_invertible && i < n; ++i) {
    for (int j = 0; j < n; ++j) run.predicted_covariance(i, j) = out.covariance(rows[i], rows[j]);
  }
  std::filesystem::remove_all(e.dir);
  return run;
}

}  // namespace

void ExpectGradientMatchesCentralDifferences(const ConformanceCase& c, double offset) {
  const Experiment e = WriteExperiment("conformance_gradient_" + c.name, c.experiment_yaml);
  SimulateCommand({e.config, e.log, std::nullopt, 1}, nullptr);
  const ConfigNode cfg = ConfigNode::LoadFile(e.config);
  ModelChoice model = ParseModelSection(cfg.Section("model"));
  auto log = std::make_shared<const Sequence>(LoadSequence(e.log, LoadOptions()));
  const std::unique_ptr<CalibrationProblem> problem = CreateCalibrationProblem(model, log, cfg);
  const auto objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  Eigen::VectorXd x = problem->layout().FreeValues();
  for (int i = 0; i < x.size(); ++i) x[i] += offset * (i % 2 ? -1.0 : 1.0);
  ExpectGradientMatchesCentralDifferences(*objective, x, problem->layout().FreeEntryNames());
  std::filesystem::remove_all(e.dir);
}

void ExpectNoiseFreeRecovery(const ConformanceCase& c) {
  const Run run = SimulateAndCalibrate(c, c.noise_free_yaml, 1);
  EXPECT_TRUE(run.converged);
  ASSERT_GT(run.error.size(), 0);
  EXPECT_LT(run.error.cwiseAbs().cwiseQuotient(run.scale).maxCoeff(), c.noise_free_tolerance)
      << run.error.transpose();
}

namespace {
// The NEES e^T P^-1 e of every run over the compared entries (P: its
// inverse Fisher times `scale`), summed over the runs and divided by the
// degrees of freedom runs x entries.
double PooledNees(const std::vector<Run>& runs, double scale) {
  double sum = 0.0;
  for (const Run& r : runs) {
    const Eigen::LDLT<Eigen::MatrixXd> p((scale * r.predicted_covariance).eval());
    sum += r.error.dot(p.solve(r.error));
  }
  return sum / (static_cast<double>(runs.size()) * runs.front().error.size());
}
}  // namespace

void ExpectSpreadMatchesFisher(const ConformanceCase& c, double entry_slack, double pooled_slack) {
  const int R = c.monte_carlo_runs;
  std::vector<Run> runs;
  for (int m = 1; m <= R; ++m) {
    runs.push_back(SimulateAndCalibrate(c, c.experiment_yaml, static_cast<std::uint64_t>(m)));
    ASSERT_TRUE(runs.back().converged) << "seed " << m;
  }
  const int n = static_cast<int>(runs.front().error.size());
  ASSERT_GT(n, 0);
  // (R - 1) s^2 / sigma^2 is chi-square with R - 1 degrees of freedom.
  const double low = ChiSquareQuantile(0.001, R - 1) / (R - 1) / entry_slack;
  const double high = ChiSquareQuantile(0.999, R - 1) / (R - 1) * entry_slack;
  double lowest = 1e300, highest = 0.0;
  for (int i = 0; i < n; ++i) {
    double mean = 0.0, predicted = 0.0;
    for (const Run& r : runs) {
      mean += r.error[i] / R;
      predicted += r.predicted_variance[i] / R;
    }
    double var = 0.0;
    for (const Run& r : runs) var += (r.error[i] - mean) * (r.error[i] - mean) / (R - 1);
    const double ratio = var / predicted;
    lowest = std::min(lowest, ratio);
    highest = std::max(highest, ratio);
    EXPECT_GT(ratio, low) << c.name << " entry " << i << ": spread below the bound";
    EXPECT_LT(ratio, high) << c.name << " entry " << i << ": spread above the bound";
    EXPECT_LT(std::abs(mean), 4.0 * std::sqrt(var / R)) << c.name << " entry " << i << ": biased";
  }
  // The runs' NEES sum is chi-square with R n degrees of freedom.
  const int dof = R * n;
  const double nees_low = ChiSquareQuantile(0.001, dof) / dof / pooled_slack;
  const double nees_high = ChiSquareQuantile(0.999, dof) / dof * pooled_slack;
  const double nees = PooledNees(runs, 1.0);
  EXPECT_GT(nees, nees_low) << c.name << ": the inverse Fisher is larger than the spread";
  EXPECT_LT(nees, nees_high) << c.name << ": the inverse Fisher is smaller than the spread";
  // The band's power on these runs: standard errors 1.2 times too small or
  // too large (the covariance off by 1.44) fall outside it.
  const double too_small = PooledNees(runs, 1.0 / 1.44), too_large = PooledNees(runs, 1.44);
  EXPECT_GT(too_small, nees_high) << c.name;
  EXPECT_LT(too_large, nees_low) << c.name;
  std::printf(
      "%s: Monte Carlo variance / bound in [%.2f, %.2f] over %d entries, %d runs "
      "(accepted: [%.2f, %.2f]); NEES / dof %.3f over %d degrees of freedom (accepted: "
      "[%.3f, %.3f]; with the standard errors off by 1.2x: %.3f, %.3f)\n",
      c.name.c_str(),
      lowest,
      highest,
      n,
      R,
      low,
      high,
      nees,
      dof,
      nees_low,
      nees_high,
      too_small,
      too_large);
}

void ExpectBadConfigsRefused(const ConformanceCase& c) {
  for (const BadConfig& bad : c.bad_configs) {
    const Experiment e = WriteExperiment("conformance_bad_" + c.name, c.experiment_yaml);
    SimulateCommand({e.config, e.log, std::nullopt, 1}, nullptr);  // a good log
    const Experiment b = WriteExperiment("conformance_bad_" + c.name, bad.experiment_yaml);
    std::filesystem::copy_file(e.log, b.log);
    try {
      Calibrate({b.config, std::nullopt, std::nullopt, 1, std::nullopt}, nullptr);
      ADD_FAILURE() << "accepted: " << bad.experiment_yaml;
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(bad.expected), std::string::npos)
          << "message: " << error.what() << "\nexpected it to contain: " << bad.expected;
      EXPECT_EQ(error.exit_status(), 2) << error.what();
    }
    EXPECT_FALSE(std::filesystem::exists(b.result)) << "a result was written for a bad config";
    std::filesystem::remove_all(e.dir);
    std::filesystem::remove_all(b.dir);
  }
}

}  // namespace testing
}  // namespace pemcal
