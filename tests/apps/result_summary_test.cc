// The result's own explanation (apps/pemcal/result_summary.h): the rest-norm
// figures (models/imu/rest_norm.h) are of the calibration at its estimate,
// and the numbers the terminal summary and the report's headline box show
// are the result file's, in its units, to the digits shown.
#include "apps/pemcal/result_summary.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using testing::ReadFile;

// A simulated log with a known accelerometer error: gains 3 % off, 0.01-0.03
// misalignment, biases 0.1-0.2 m/s^2; sensor noise of a consumer MEMS part
// (0.03 m/s^2, 0.005 rad/s per axis; the simulator's default 0.3 m/s^2
// would leave each rest mean 0.03 m/s^2 off g at the true calibration).
const char* kTruthD = "[[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], [0.01, 0.0, 1.01]]";
const char* kTruthBias = "[0.1, -0.2, 0.15]";

std::string Config(const std::string& free_and_initial) {
  return std::string("data: {path: sim.csv}\nmodel:\n  name: accgyro\n") + free_and_initial +
         "simulation:\n  seed: 4\n  initial_orientation_deg: [10, -20, 0]\n"
         "  noise: {accelerometer_sigma: 0.03, gyroscope_sigma: 0.005}\n"
         "  truth: {accelerometer: {gain_misalignment: " +
         kTruthD + ", bias: " + kTruthBias +
         "}}\noptimizer: {name: gauss_newton}\noutput: {path: result.yaml, report: report.html}\n";
}

// Every number of a text, in order.
std::vector<double> NumbersIn(const std::string& text, std::vector<int>* decimals = nullptr) {
  static const std::regex number(R"([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)");
  std::vector<double> out;
  for (std::sregex_iterator it(text.begin(), text.end(), number), end; it != end; ++it) {
    const std::string s = it->str();
    out.push_back(std::stod(s));
    const std::size_t dot = s.find('.');
    const std::size_t e = s.find_first_of("eE");
    if (decimals) {
      decimals->push_back(
          dot == std::string::npos
              ? 0
              : static_cast<int>((e == std::string::npos ? s.size() : e) - dot - 1));
    }
  }
  return out;
}

std::vector<double> Flat(const YAML::Node& node) {
  std::vector<double> out;
  if (node.IsScalar()) out.push_back(node.as<double>());
  if (node.IsSequence()) {
    for (const auto& item : node) {
      const std::vector<double> inner = Flat(item);
      out.insert(out.end(), inner.begin(), inner.end());
    }
  }
  return out;
}

// Shown numbers against the file's: each within half a unit of its last
// digit shown (the rounding), and as many.
void ExpectShown(const std::string& shown,
                 const std::vector<double>& expected,
                 const std::string& what) {
  std::vector<int> decimals;
  const std::vector<double> got = NumbersIn(shown, &decimals);
  ASSERT_EQ(got.size(), expected.size()) << what << ": " << shown;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double half_unit = 0.5 * std::pow(10.0, -decimals[i]);
    EXPECT_NEAR(got[i], expected[i], half_unit * (1 + 1e-9) + 1e-15) << what << " entry " << i;
  }
}

std::string Unescape(std::string s) {
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"<br>", "\n"}, {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&amp;", "&"}}) {
    for (std::size_t at; (at = s.find(from)) != std::string::npos;) s.replace(at, from.size(), to);
  }
  return s;
}

// The cells of a report table (framework/html_report.h), header row first.
std::vector<std::vector<std::string>> TableCells(const std::string& html, const std::string& id) {
  std::vector<std::vector<std::string>> rows;
  const std::size_t begin = html.find("id=\"" + id + "\"");
  if (begin == std::string::npos) return rows;
  const std::string table = html.substr(begin, html.find("</table>", begin) - begin);
  static const std::regex row(R"(<tr>(.*?)</tr>)"), cell(R"(<t[dh]>(.*?)</t[dh]>)");
  for (std::sregex_iterator r(table.begin(), table.end(), row), end; r != end; ++r) {
    const std::string inner = (*r)[1];
    std::vector<std::string> cells;
    for (std::sregex_iterator c(inner.begin(), inner.end(), cell); c != end; ++c) {
      cells.push_back(Unescape((*c)[1]));
    }
    rows.push_back(cells);
  }
  return rows;
}

// "over 9 rests: 0.213 m/s^2 raw -> 0.00123 m/s^2 calibrated"
void ExpectRestNorm(const std::string& text, const YAML::Node& rest_norm) {
  static const std::regex figures(
      R"(over (\d+) rests: (\S+) m/s\^2 raw -> (\S+) m/s\^2 calibrated)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, figures)) << text;
  EXPECT_EQ(std::stoi(m[1]), rest_norm["rests"].as<int>());
  // Three significant digits: within 0.5 % of the file's value.
  for (const auto& [shown, key] : {std::pair<std::string, const char*>{m[2], "rms_raw"},
                                   std::pair<std::string, const char*>{m[3], "rms_calibrated"}}) {
    const double v = rest_norm[key].as<double>();
    EXPECT_NEAR(std::stod(shown), v, 5e-3 * std::abs(v)) << key;
  }
}

class ResultSummaryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::MakeTempDir("result_summary"));
    std::ofstream(*dir_ + "/exp.yaml") << Config("  free: auto\n");
    SimulateRequest sim;
    sim.config_path = *dir_ + "/exp.yaml";
    sim.output_path = *dir_ + "/sim.csv";
    SimulateCommand(sim, nullptr);
    CalibrateRequest request;
    request.config_path = *dir_ + "/exp.yaml";
    std::ostringstream log;
    out_ = new CalibrationOutcome(Calibrate(request, &log));
    stderr_ = new std::string(log.str());
    result_ = new YAML::Node(YAML::LoadFile(*dir_ + "/result.yaml"));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_, delete out_, delete stderr_, delete result_;
  }
  static YAML::Node At(const YAML::Node& root, const std::string& dotted) {
    if (!root.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const std::size_t dot = dotted.find('.');
    const YAML::Node child = root[dotted.substr(0, dot)];
    if (dot == std::string::npos || !child) return child;
    return At(child, dotted.substr(dot + 1));
  }
  static void Leaves(const YAML::Node& node,
                     const std::string& prefix,
                     std::vector<std::string>* out) {
    if (!node.IsMap()) return out->push_back(prefix);
    for (const auto& kv : node) {
      Leaves(kv.second, (prefix.empty() ? "" : prefix + ".") + kv.first.as<std::string>(), out);
    }
  }
  // The blocks the summary must show: those of `parameters` with standard errors.
  static std::vector<std::string> CalibratedBlocks() {
    std::vector<std::string> se, names;
    Leaves((*result_)["standard_errors"], "", &se);
    for (const std::string& name : se) {
      if (At((*result_)["parameters"], name)) names.push_back(name);
    }
    return names;
  }
  // The biases and gains `apply` uses that the fit held (no standard
  // error: e.g. the gyroscope bias at the rests' mean), shown after them.
  static std::vector<std::string> HeldBlocks() {
    std::vector<std::string> params, se, held;
    Leaves((*result_)["parameters"], "", &params);
    Leaves((*result_)["standard_errors"], "", &se);
    auto ends = [](const std::string& s, const std::string& t) {
      return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
    };
    for (const std::string& name : params) {
      if ((ends(name, ".bias") || ends(name, ".gain_misalignment")) &&
          std::find(se.begin(), se.end(), name) == se.end()) {
        held.push_back(name);
      }
    }
    return held;
  }
  // The unit the result gives a block, as shown; "-" when it gives none.
  static std::string ShownUnit(const std::string& name) {
    const YAML::Node u = At((*result_)["units"], name);
    return u && u.IsScalar() ? UnitText(u.Scalar()) : "-";
  }
  static std::string* dir_;
  static CalibrationOutcome* out_;
  static std::string* stderr_;
  static YAML::Node* result_;
};
std::string* ResultSummaryTest::dir_ = nullptr;
CalibrationOutcome* ResultSummaryTest::out_ = nullptr;
std::string* ResultSummaryTest::stderr_ = nullptr;
YAML::Node* ResultSummaryTest::result_ = nullptr;

TEST_F(ResultSummaryTest, ReportHeadlineShowsTheResultsNumbersAndUnits) {
  const std::string html = ReadFile(*dir_ + "/report.html");
  // The headline opens the page: before the summary table and every figure.
  const std::size_t headline = html.find("id=\"headline\"");
  ASSERT_NE(headline, std::string::npos);
  EXPECT_LT(headline, html.find("id=\"summary\""));
  EXPECT_LT(headline, html.find("<figure"));

  const auto rows = TableCells(html, "headline-parameters");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows[0], (std::vector<std::string>{"quantity", "estimate", "standard error", "unit"}));
  const std::vector<std::string> blocks = CalibratedBlocks();
  // D and b_a always (free: auto adds what the log supports); all of them
  // in the box, nothing else.
  ASSERT_GE(blocks.size(), 2u);
  const std::vector<std::string> held = HeldBlocks();
  ASSERT_EQ(rows.size(), blocks.size() + held.size() + 1);
  for (std::size_t i = 0; i < held.size(); ++i) {
    const std::vector<std::string>& row = rows[blocks.size() + 1 + i];
    ASSERT_EQ(row.size(), 4u);
    EXPECT_EQ(row[0], held[i]);
    ExpectShown(row[1], Flat(At((*result_)["parameters"], held[i])), held[i] + " estimate");
    EXPECT_EQ(row[2], "-") << held[i];
  }
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const std::vector<std::string>& row = rows[i + 1];
    ASSERT_EQ(row.size(), 4u);
    EXPECT_EQ(row[0], blocks[i]);
    ExpectShown(row[1], Flat(At((*result_)["parameters"], blocks[i])), blocks[i] + " estimate");
    ExpectShown(row[2], Flat(At((*result_)["standard_errors"], blocks[i])), blocks[i] + " s.e.");
    EXPECT_EQ(row[3], ShownUnit(blocks[i])) << blocks[i];
  }
  // The parameter table has a unit for every quantity of the result.
  const auto params = TableCells(html, "parameters");
  ASSERT_GT(params.size(), 1u);
  EXPECT_EQ(params[0][1], "unit");
  for (std::size_t i = 1; i < params.size(); ++i) {
    EXPECT_EQ(params[i][1], ShownUnit(params[i][0])) << params[i][0];
  }

  std::string rest_norm;
  for (const auto& row : TableCells(html, "headline-verdicts")) {
    if (row.size() == 2 && row[0] == "rest norm") rest_norm = row[1];
  }
  ExpectRestNorm(rest_norm, (*result_)["diagnostics"]["rest_norm"]);
  // The closing section's commands name the files of this calibration.
  const auto next = TableCells(html, "next-steps");
  ASSERT_GE(next.size(), 3u);
  EXPECT_EQ(next[1][1],
            "pemcal apply " + *dir_ + "/result.yaml --data " +
                (*result_)["data"].as<std::string>() + " --output calibrated.csv");
  EXPECT_NE(html.find("id=\"norm-zoom\""), std::string::npos);
}

TEST_F(ResultSummaryTest, TerminalSummaryShowsTheResultsNumbers) {
  const std::string& text = *stderr_;
  const std::size_t start = text.find("calibration (estimate +- standard error");
  ASSERT_NE(start, std::string::npos) << text;
  // After the last line of the run ("report written to"), and short.
  EXPECT_GT(start, text.find("report written to"));
  const std::string summary = text.substr(start);
  EXPECT_LT(std::count(summary.begin(), summary.end(), '\n'), 25) << summary;
  std::vector<std::string> lines;
  std::istringstream in(summary);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  for (const std::string& name : CalibratedBlocks()) {
    const YAML::Node value = At((*result_)["parameters"], name);
    const int rows = value.IsSequence() && value[0].IsSequence() ? value.size() : 1;
    std::size_t i = 0;
    while (i < lines.size() && lines[i].rfind("  " + name + " ", 0) != 0) ++i;
    ASSERT_LT(i + rows, lines.size() + 1) << name << " not in\n" << summary;
    std::string shown_values, shown_errors;
    for (int r = 0; r < rows; ++r) {
      std::string line = lines[i + r].substr(r == 0 ? name.size() + 2 : 0);
      const std::size_t pm = line.find(" +- ");
      ASSERT_NE(pm, std::string::npos) << line;
      shown_values += line.substr(0, pm) + " ";
      std::string errors = line.substr(pm + 4);
      // The row's standard errors end at its bracket (a scalar's at the first
      // blank); the unit after them may hold digits ("m/s^2").
      const std::size_t close = errors[0] == '[' ? errors.find(']') + 1 : errors.find(' ');
      shown_errors += errors.substr(0, close) + " ";
      if (r + 1 == rows && ShownUnit(name) != "-") {
        EXPECT_NE(errors.find(ShownUnit(name), close), std::string::npos) << name << ": " << line;
      }
    }
    ExpectShown(shown_values, Flat(value), name + " estimate");
    ExpectShown(shown_errors, Flat(At((*result_)["standard_errors"], name)), name + " s.e.");
  }
  for (const std::string& name : HeldBlocks()) {
    const std::size_t at = summary.find("\n  " + name + " ");
    ASSERT_NE(at, std::string::npos) << name << " not in\n" << summary;
    const std::string line = summary.substr(at + 1, summary.find('\n', at + 1) - at - 1);
    EXPECT_EQ(line.find(" +- "), std::string::npos) << line;
    EXPECT_NE(line.find("(held, not fitted)"), std::string::npos) << line;
  }
  ExpectRestNorm(summary, (*result_)["diagnostics"]["rest_norm"]);
  EXPECT_NE(summary.find("  pemcal apply " + *dir_ + "/result.yaml --data "), std::string::npos);
  EXPECT_NE(summary.find("  pemcal export " + *dir_ + "/result.yaml --format kalibr"),
            std::string::npos);
  // A report was written: the summary does not ask for one.
  EXPECT_EQ(summary.find("pemcal report"), std::string::npos) << summary;
}

TEST_F(ResultSummaryTest, RestNormFallsWithTheCalibrationAndUsesItsDAndBias) {
  const YAML::Node rest_norm = (*result_)["diagnostics"]["rest_norm"];
  const double raw = rest_norm["rms_raw"].as<double>();
  const double calibrated = rest_norm["rms_calibrated"].as<double>();
  std::printf("rest norm RMS over %d rests: raw %.4g, calibrated %.4g m/s^2\n",
              rest_norm["rests"].as<int>(),
              raw,
              calibrated);
  // The simulated protocol rests in several attitudes.
  EXPECT_GE(rest_norm["rests"].as<int>(), 4);
  // Raw: the 3 % gains and 0.1-0.2 m/s^2 biases put an axis-up rest 0.1-0.4
  // m/s^2 off g. Calibrated: a rest mean's noise (sigma_a / sqrt(rest
  // samples), a few mm/s^2) and the estimate's error (standard errors of
  // about 1e-3): a tenth of the raw figure leaves a margin of ten.
  EXPECT_GT(raw, 0.05);
  EXPECT_LT(calibrated, 0.1 * raw);

  // The figures are the problem's at the estimate, as written.
  const CalibrationProblem& problem = *out_->problem;
  auto checks = [&](const Eigen::VectorXd& theta) {
    std::map<std::string, double> out;
    for (const NamedValue& v : problem.FitChecks(theta)) out[v.name] = v.values[0];
    return out;
  };
  std::map<std::string, double> at_estimate = checks(out_->theta);
  EXPECT_NEAR(at_estimate["rest_norm.rms_calibrated"], calibrated, 1e-9 * calibrated);
  EXPECT_NEAR(at_estimate["rest_norm.rms_raw"], raw, 1e-9 * raw);
  // At the true D and b_a the calibrated figure is as small (the rest means'
  // noise only); at D = I, b_a = 0 it is the raw one, to rounding.
  const ParameterLayout& layout = problem.layout();
  const int d = layout.Find("accelerometer.gain_misalignment")->offset;
  const int b = layout.Find("accelerometer.bias")->offset;
  Eigen::VectorXd theta = out_->theta;
  const double truth_d[9] = {1.03, 0.01, -0.02, 0.0, 0.97, 0.03, 0.01, 0.0, 1.01};
  for (int i = 0; i < 9; ++i) theta[d + i] = truth_d[i];
  theta.segment<3>(b) << 0.1, -0.2, 0.15;
  EXPECT_LT(checks(theta)["rest_norm.rms_calibrated"], 0.1 * raw);
  for (int i = 0; i < 9; ++i) theta[d + i] = i % 4 == 0 ? 1.0 : 0.0;
  theta.segment<3>(b).setZero();
  // (Against the unrounded raw figure: the file's has 12 digits.)
  EXPECT_NEAR(
      checks(theta)["rest_norm.rms_calibrated"], at_estimate["rest_norm.rms_raw"], 1e-14 * raw);
}

// A real calibration with D = I and b_a = 0 held (only the gyroscope bias
// free) on the same log: its calibrated figure is the raw one.
TEST_F(ResultSummaryTest, CalibrationWithIdentityGainAndNoBiasGivesTheRawFigure) {
  const std::string dir = *dir_ + "/identity";
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(*dir_ + "/sim.csv", dir + "/sim.csv");
  std::ofstream(dir + "/exp.yaml") << Config(
      "  free: [gyroscope.bias]\n  initial: {accelerometer: {gain_misalignment: "
      "[[1, 0, 0], [0, 1, 0], [0, 0, 1]], bias: [0, 0, 0]}}\n");
  CalibrateRequest request;
  request.config_path = dir + "/exp.yaml";
  Calibrate(request, nullptr);
  const YAML::Node fixed = YAML::LoadFile(dir + "/result.yaml")["diagnostics"]["rest_norm"];
  const double raw = (*result_)["diagnostics"]["rest_norm"]["rms_raw"].as<double>();
  // The rests are detected on the raw log: the same ones, the same raw figure.
  EXPECT_EQ(fixed["rests"].as<int>(), (*result_)["diagnostics"]["rest_norm"]["rests"].as<int>());
  EXPECT_NEAR(fixed["rms_raw"].as<double>(), raw, 1e-9 * raw);
  EXPECT_NEAR(fixed["rms_calibrated"].as<double>(), raw, 1e-9 * raw);
}

// An older result (no units section): the summary shows no unit rather
// than one guessed from the name.
TEST_F(ResultSummaryTest, ResultWithoutUnitsShowsNone) {
  YAML::Node old = YAML::Clone(*result_);
  old.remove("units");
  std::ostringstream text;
  text << old;
  const ResultSummary s =
      SummarizeResult(ConfigNode::LoadString(text.str(), "old.yaml"), "old.yaml", "");
  ASSERT_FALSE(s.blocks.empty());
  for (const SummaryBlock& b : s.blocks) EXPECT_EQ(b.unit, "") << b.name;
  const std::string shown = SummaryText(s);
  // m/s^2 only in the rest-norm line (a figure whose unit the IMU layer
  // defines), twice; no block's unit.
  int acc_units = 0;
  for (std::size_t at = 0; (at = shown.find("m/s^2", at)) != std::string::npos; ++at) ++acc_units;
  EXPECT_EQ(acc_units, 2) << shown;
  EXPECT_EQ(shown.find("rad/s"), std::string::npos) << shown;
  EXPECT_EQ(shown.find("dimensionless"), std::string::npos) << shown;
  EXPECT_NE(shown.find("pemcal report old.yaml --output report.html"), std::string::npos);
}

}  // namespace
}  // namespace pemcal
