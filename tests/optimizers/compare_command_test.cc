// `pemcal compare` as a library function: one table row per backend, costs
// that agree, files written atomically, and configuration errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

const char* kModelAndSimulation = R"(
model:
  name: accgyro
  gravity: 9.81
  free: [accelerometer.gain_misalignment, accelerometer.bias]
simulation:
  seed: 3
  sample_rate_hz: 100
  profile:
    - {rest: 1.0}
    - {turn: x, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 4.0}
    - {rest: 1.0}
  noise: {accelerometer_sigma: 0.3, gyroscope_sigma: 0.1}
  truth:
    accelerometer:
      gain_misalignment: [[1.05, 0.02, -0.03], [0.01, 0.96, 0.04], [-0.02, 0.03, 1.02]]
      bias: [0.1, -0.2, 0.15]
    gyroscope:
      bias: [0.01, -0.02, 0.015]
)";

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Splits simple CSV (quoted fields may hold commas; no embedded newlines).
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        cells.emplace_back();
      } else {
        cells.back() += c;
      }
    }
    rows.push_back(cells);
  }
  return rows;
}

int Column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return static_cast<int>(i);
  }
  return -1;
}

class CompareCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("compare");
    ASSERT_FALSE(dir_.empty());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string WriteConfig(const std::string& compare_section) {
    const std::string path = dir_ + "/compare.yaml";
    std::ofstream(path) << kModelAndSimulation << compare_section;
    return path;
  }
  std::string ErrorOf(const CompareRequest& request) {
    try {
      CompareCommand(request, nullptr, nullptr);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }

  std::string dir_;
};

TEST_F(CompareCommandTest, OneRowPerBackendAndTheCostsAgree) {
  CompareRequest request;
  request.config_path = WriteConfig(R"(
compare:
  simulate: true
  output_prefix: out/table
  optimizers:
    - {name: gauss_newton}
    - {name: nlopt, algorithm: LD_LBFGS, label: "lbfgs, nlopt"}
    - {name: ceres, line_search_direction: BFGS}
)");
  std::ostringstream log, out;
  const CompareOutcome outcome = CompareCommand(request, &log, &out);
  ASSERT_EQ(outcome.rows.size(), 3u);
  EXPECT_TRUE(outcome.simulated);
  EXPECT_EQ(outcome.csv_path, dir_ + "/out/table.csv");
  EXPECT_EQ(outcome.markdown_path, dir_ + "/out/table.md");
  EXPECT_EQ(outcome.rows[1].label, "lbfgs, nlopt");
  EXPECT_EQ(outcome.rows[2].label, "ceres(BFGS/WOLFE)");

  // The CSV on disk: a header and one row per backend.
  const auto table = ParseCsv(ReadFile(outcome.csv_path));
  ASSERT_EQ(table.size(), 4u) << ReadFile(outcome.csv_path);
  const auto& header = table[0];
  for (const char* name : {"backend",
                           "termination",
                           "iterations",
                           "cost_evaluations",
                           "gradient_evaluations",
                           "curvature_evaluations",
                           "wall_time_s",
                           "final_cost",
                           "gradient_max_norm",
                           "scaled_gradient",
                           "rms_error.accelerometer.gain_misalignment",
                           "rms_error.accelerometer.bias"}) {
    EXPECT_GE(Column(header, name), 0) << name;
  }
  const int cost_col = Column(header, "final_cost");
  const int term_col = Column(header, "termination");
  const int d_col = Column(header, "rms_error.accelerometer.gain_misalignment");
  const int b_col = Column(header, "rms_error.accelerometer.bias");
  const double cost_gn = std::stod(table[1][cost_col]);
  for (std::size_t r = 1; r < table.size(); ++r) {
    ASSERT_EQ(table[r].size(), header.size()) << "row " << r;
    EXPECT_EQ(table[r][term_col], "converged") << "row " << r;
    EXPECT_NEAR(std::stod(table[r][cost_col]), cost_gn, 1e-9 * std::abs(cost_gn)) << "row " << r;
    EXPECT_LT(std::stod(table[r][d_col]), 0.02) << "row " << r;
    EXPECT_LT(std::stod(table[r][b_col]), 0.05) << "row " << r;
  }
  EXPECT_EQ(table[2][0], "lbfgs, nlopt");  // a label with a comma survives quoting

  // Markdown: the same rows, printed and written.
  const std::string md = ReadFile(outcome.markdown_path);
  EXPECT_EQ(md, out.str());
  int table_lines = 0;
  std::istringstream lines(md);
  for (std::string line; std::getline(lines, line);) table_lines += !line.empty() && line[0] == '|';
  EXPECT_EQ(table_lines, 2 + 3);  // header, separator, rows
  // No temporary files left next to the tables.
  int files = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir_ + "/out"))
    files += !f.is_directory();
  EXPECT_EQ(files, 2);
}

TEST_F(CompareCommandTest, OutputPrefixOverridesTheConfig) {
  CompareRequest request;
  request.config_path = WriteConfig(R"(
compare:
  simulate: true
  output_prefix: unused/table
  optimizers: [{name: gauss_newton}]
)");
  request.output_prefix = dir_ + "/elsewhere/t";
  const CompareOutcome outcome = CompareCommand(request, nullptr, nullptr);
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/elsewhere/t.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/elsewhere/t.md"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/unused"));
  ASSERT_EQ(outcome.rows.size(), 1u);
}

TEST_F(CompareCommandTest, ConfigurationErrorsAreReportedTogether) {
  CompareRequest request;
  request.config_path = WriteConfig(R"(
compare:
  simulate: true
  optimizers:
    - {name: gauss_newton}
    - {name: levmar}
    - {name: nlopt, algorithm: LD_NOPE}
    - gauss_newton
)");
  request.data_path = dir_ + "/log.csv";
  const std::string what = ErrorOf(request);
  EXPECT_NE(what.find("compare.optimizers[1].name"), std::string::npos) << what;
  EXPECT_NE(what.find("expected one of: ceres, gauss_newton, nlopt"), std::string::npos) << what;
  EXPECT_NE(what.find("compare.optimizers[2].algorithm"), std::string::npos) << what;
  EXPECT_NE(what.find("LD_LBFGS"), std::string::npos) << what;
  EXPECT_NE(what.find("compare.optimizers[3]"), std::string::npos) << what;
  EXPECT_NE(what.find("compare.output_prefix"), std::string::npos) << what;
  EXPECT_NE(what.find("--data cannot be used"), std::string::npos) << what;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/compare.csv"));
}

TEST_F(CompareCommandTest, MissingOptimizerListIsAnError) {
  CompareRequest request;
  request.config_path = WriteConfig("compare: {simulate: true, output_prefix: t}\n");
  const std::string what = ErrorOf(request);
  EXPECT_NE(what.find("compare.optimizers"), std::string::npos) << what;
}

// The shipped configs pass validation: with a log that does not exist the
// only error is the missing file (configuration problems come first).
TEST_F(CompareCommandTest, ShippedRealConfigIsValid) {
  CompareRequest request;
  request.config_path = testing::SourcePath("configs/compare_optimizers_real.yaml");
  request.data_path = dir_ + "/missing.csv";
  request.output_prefix = dir_ + "/real";
  const std::string what = ErrorOf(request);
  EXPECT_NE(what.find("missing.csv"), std::string::npos) << what;
  EXPECT_EQ(what.find("configuration"), std::string::npos) << what;
}

// The simulated comparison runs as shipped: every backend converges to the
// same cost.
TEST_F(CompareCommandTest, ShippedSimulatedConfigRuns) {
  CompareRequest request;
  request.config_path = testing::SourcePath("configs/compare_optimizers.yaml");
  request.output_prefix = dir_ + "/sim";
  const CompareOutcome outcome = CompareCommand(request, nullptr, nullptr);
  ASSERT_GE(outcome.rows.size(), 5u);
  ASSERT_EQ(outcome.truth_blocks.size(), 2u);
  const double best = outcome.rows[0].summary.final_cost;
  for (const auto& row : outcome.rows) {
    EXPECT_EQ(row.summary.termination, TerminationType::kConverged) << row.label;
    EXPECT_NEAR(row.summary.final_cost, best, 1e-8 * std::abs(best)) << row.label;
    EXPECT_GT(row.wall_time_s, 0.0) << row.label;
  }
}

}  // namespace
}  // namespace pemcal
