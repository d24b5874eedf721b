// The HTML report (apps/pemcal/report.cc): what it is made of is the fit's
// (the NIS of every innovation, the optimizer's cost per iteration), the
// same page from `calibrate --report` and from `pemcal report`, and a
// result that does not belong to the log or configuration given is refused
// without writing anything. (Rendering in a browser: report_browser_test.py.)
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using testing::ReadFile;

std::string Config(const std::string& data, int seed) {
  return "data: {path: " + data +
         "}\n"
         "model:\n  name: accgyro\n  free: auto\n"
         "simulation:\n  seed: " +
         std::to_string(seed) +
         "\n"
         "  initial_orientation_deg: [10, -20, 0]\n"
         "  truth: {accelerometer: {gain_misalignment: [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03],"
         " [0.01, 0.0, 1.01]], bias: [0.1, -0.2, 0.15]}}\n"
         "optimizer: {name: gauss_newton}\n"
         "output: {path: result.yaml, report: report.html}\n";
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("report");
    config_ = dir_ + "/exp.yaml";
    std::ofstream(config_) << Config("sim.csv", 4);
    SimulateRequest sim;
    sim.config_path = config_;
    sim.output_path = dir_ + "/sim.csv";
    SimulateCommand(sim, nullptr);
    CalibrateRequest request;
    request.config_path = config_;
    std::ostringstream log;
    out_ = Calibrate(request, &log);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_, config_;
  CalibrationOutcome out_;
};

TEST_F(ReportTest, NisTraceIsEveryInnovationOfTheDiagnostics) {
  const Diagnostics& d = out_.diagnostics.front();
  ASSERT_EQ(d.nis.size(), d.nis_sample.size());
  EXPECT_EQ(static_cast<long>(d.nis.size()), d.samples);
  // One accelerometer innovation per sample of the log, in filter order.
  EXPECT_EQ(static_cast<long>(d.nis.size()), static_cast<long>(out_.log->size()));
  EXPECT_TRUE(std::is_sorted(d.nis_sample.begin(), d.nis_sample.end()));
  const double mean = std::accumulate(d.nis.begin(), d.nis.end(), 0.0) / d.nis.size();
  EXPECT_NEAR(mean, d.mean_nis, 1e-12 * d.mean_nis);
}

TEST_F(ReportTest, CostPerIterationIsTheOptimizersLog) {
  const YAML::Node result = YAML::LoadFile(dir_ + "/result.yaml");
  const YAML::Node history = result["cost_per_iteration"];
  ASSERT_TRUE(history.IsMap());
  ASSERT_TRUE(history["selection_base"].IsSequence());
  ASSERT_TRUE(history["fit"].IsDefined());
  // The final fit: its start and one cost per iteration, ending at the cost.
  std::vector<double> fit;
  if (history["fit"].IsSequence()) {
    for (const auto& v : history["fit"]) fit.push_back(v.as<double>());
  } else {
    fit.push_back(history["fit"].as<double>());
  }
  EXPECT_EQ(static_cast<int>(fit.size()), result["iterations"].as<int>() + 1);
  EXPECT_NEAR(fit.back(), result["cost"].as<double>(), 1e-9 * std::abs(fit.back()));
  // Gauss-Newton accepts only steps that lower the cost: every minimisation
  // descends, and the base model's from well above its end.
  for (const auto& kv : history) {
    std::vector<double> c;
    if (kv.second.IsSequence()) {
      for (const auto& v : kv.second) c.push_back(v.as<double>());
    }
    for (std::size_t i = 1; i < c.size(); ++i) {
      EXPECT_LE(c[i], c[i - 1] + 1e-9 * std::abs(c[i - 1]))
          << kv.first.as<std::string>() << " " << i;
    }
  }
  const YAML::Node base = history["selection_base"];
  EXPECT_GT(base[0].as<double>() - base[base.size() - 1].as<double>(), 1.0);
}

TEST_F(ReportTest, PageHoldsEveryFigureAndNothingExternal) {
  const std::string html = ReadFile(dir_ + "/report.html");
  for (const char* id : {"id=\"summary\"",
                         "id=\"selection\"",
                         "<figure class=\"figure\" id=\"sphere\"",
                         "<figure class=\"figure\" id=\"norm\"",
                         "<figure class=\"figure\" id=\"nis\"",
                         "<figure class=\"figure\" id=\"cost\"",
                         "id=\"parameters\"",
                         "<figure class=\"figure\" id=\"correlation\"",
                         "<figure class=\"figure\" id=\"eigenvalues\""}) {
    EXPECT_NE(html.find(id), std::string::npos) << id;
  }
  // Three projections of the sphere; rests shaded in the norm figure.
  for (const char* panel : {"id=\"sphere-1\"", "id=\"sphere-2\"", "id=\"sphere-3\""}) {
    EXPECT_NE(html.find(panel), std::string::npos) << panel;
  }
  EXPECT_NE(html.find("class=\"span\""), std::string::npos);
  EXPECT_NE(html.find("class=\"band\""), std::string::npos);
  // Self-contained: no script, no link, no external resource.
  for (const char* external :
       {"<script", "<link", "src=", "href=", "http:", "https:", "url(http"}) {
    EXPECT_EQ(html.find(external), std::string::npos) << external;
  }
  // Every parameter of the result is in the table.
  EXPECT_NE(html.find("accelerometer.gain_misalignment"), std::string::npos);
  EXPECT_NE(html.find("gyroscope.noise_covariance"), std::string::npos);
  // Bounded by pixels, not samples (1,600 samples here; the bundled example's
  // 16,000 give about 340 KB).
  EXPECT_LT(html.size(), 400u * 1024u);
}

TEST_F(ReportTest, ReportCommandGivesTheCalibrationsPage) {
  ReportRequest r;
  r.result_path = dir_ + "/result.yaml";
  r.output_path = dir_ + "/again.html";
  ReportCommand(r, nullptr);
  EXPECT_EQ(ReadFile(dir_ + "/again.html"), ReadFile(dir_ + "/report.html"));
}

TEST_F(ReportTest, AnotherLogOrConfigurationIsRefusedAndNothingWritten) {
  // A log of another seed, same protocol: the result does not describe it.
  const std::string other = dir_ + "/other.yaml";
  std::ofstream(other) << Config("sim2.csv", 5);
  SimulateRequest sim;
  sim.config_path = other;
  sim.output_path = dir_ + "/sim2.csv";
  SimulateCommand(sim, nullptr);
  const std::string kept = dir_ + "/kept.html";
  std::ofstream(kept) << "existing";
  ReportRequest r;
  r.result_path = dir_ + "/result.yaml";
  r.output_path = kept;
  r.data_path = dir_ + "/sim2.csv";
  try {
    ReportCommand(r, nullptr);
    ADD_FAILURE() << "another log accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not the one calibrated"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("sim2.csv"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(kept), "existing");

  // A configuration with another local gravity describes another problem.
  const std::string changed = dir_ + "/changed.yaml";
  std::string text = Config("sim.csv", 4);
  text.replace(text.find("  free: auto\n"), 12, "  free: auto\n  gravity: 9.78\n");
  std::ofstream(changed) << text;
  r.data_path.reset();
  r.config_path = changed;
  EXPECT_THROW(ReportCommand(r, nullptr), Error);
  EXPECT_EQ(ReadFile(kept), "existing");

  r.config_path = dir_ + "/missing.yaml";
  try {
    ReportCommand(r, nullptr);
    ADD_FAILURE() << "missing configuration accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--config"), std::string::npos) << e.what();
  }

  // A result without its reproduce section names the key.
  YAML::Node result = YAML::LoadFile(dir_ + "/result.yaml");
  result.remove("reproduce");
  std::ofstream(dir_ + "/old.yaml") << result;
  r.result_path = dir_ + "/old.yaml";
  r.config_path.reset();
  try {
    ReportCommand(r, nullptr);
    ADD_FAILURE() << "result without reproduce accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("reproduce"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(kept), "existing");
}

}  // namespace
}  // namespace pemcal
