// The comparison of `pemcal check` (check.h): which blocks are tested, the
// Wald statistics with both Fisher informations, and their text and YAML.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "apps/pemcal/check.h"
#include "apps/pemcal/result_yaml.h"
#include "framework/error.h"
#include "framework/parameter_layout.h"
#include "framework/statistics.h"

namespace pemcal {
namespace {

// The inverse of a Fisher information, by Cholesky of its unit-diagonal
// scaling (the entries' scales differ by orders of magnitude: gains are
// dimensionless, gyroscope biases rad/s).
Eigen::MatrixXd Covariance(const Eigen::MatrixXd& fisher, const char* which) {
  const Eigen::VectorXd d = fisher.diagonal();
  if (!fisher.allFinite() || (d.array() <= 0.0).any()) {
    throw Error(std::string(which) +
                " is not positive definite: its estimate has no standard "
                "errors to test against");
  }
  const Eigen::VectorXd s = d.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = s.asDiagonal() * fisher * s.asDiagonal();
  const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (scaled + scaled.transpose()));
  if (llt.info() != Eigen::Success) {
    throw Error(std::string(which) +
                " is not positive definite: its estimate has no standard "
                "errors to test against");
  }
  const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(d.size(), d.size()));
  return s.asDiagonal() * inv * s.asDiagonal();
}

// d_S^T C_SS^-1 d_S over the entries idx.
double Wald(const Eigen::VectorXd& d, const Eigen::MatrixXd& C, const std::vector<int>& idx) {
  const int n = static_cast<int>(idx.size());
  Eigen::VectorXd ds(n);
  Eigen::MatrixXd cs(n, n);
  for (int i = 0; i < n; ++i) {
    ds[i] = d[idx[i]];
    for (int j = 0; j < n; ++j) cs(i, j) = C(idx[i], idx[j]);
  }
  return ds.dot(cs.ldlt().solve(ds));
}

double PValue(double statistic, int dof) {
  return std::clamp(1.0 - ChiSquareCdf(statistic, dof), 0.0, 1.0);
}

std::string Num(double v, int precision = 3) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string PText(double p) { return p < 1e-15 ? "< 1e-15" : Num(p); }

}  // namespace

CheckRole BlockCheckRole(const std::string& block, std::string* reason) {
  std::string why;
  CheckRole role = CheckRole::kCalibration;
  if (block == "gyroscope.bias") {
    // A MEMS gyroscope's bias is set anew at every power-on (turn-on to
    // turn-on repeatability is a datasheet figure of its own, typically many
    // times the in-run bias stability), so a new recording's bias differing
    // from the old one says nothing about the calibration: it is reported,
    // and tested only on request.
    role = CheckRole::kTurnOn;
    why =
        "a turn-on quantity: it changes from power cycle to power cycle on MEMS gyroscopes "
        "(in the overall test with --include-gyroscope-bias)";
  } else if (block == "initial_tilt") {
    role = CheckRole::kNuisance;
    why = "the attitude at the start of this recording";
  } else if (block.find("noise") != std::string::npos) {
    role = CheckRole::kNuisance;
    why = "the noise of this recording (temperature, vibration, handling)";
  } else if (block == "magnetometer.dip_angle") {
    role = CheckRole::kNuisance;
    why = "the inclination of the local field: a property of the place, not of the sensor";
  }
  if (reason) *reason = why;
  return role;
}

CheckOutcome CompareEstimates(const ParameterLayout& layout,
                              const Eigen::VectorXd& x_old,
                              const Eigen::MatrixXd& fisher_old,
                              const Eigen::VectorXd& x_new,
                              const Eigen::MatrixXd& fisher_new,
                              double level,
                              bool include_gyroscope_bias,
                              bool one_covariance) {
  const int n = layout.num_free();
  if (x_old.size() != n || x_new.size() != n || fisher_old.rows() != n || fisher_old.cols() != n ||
      fisher_new.rows() != n || fisher_new.cols() != n) {
    throw Error("check: the estimates and Fisher informations do not have " + std::to_string(n) +
                " free entries");
  }
  const Eigen::MatrixXd c_old = Covariance(
      fisher_old, "the old result's Fisher information (uncertainty.fisher_information)");
  const Eigen::MatrixXd c_new = Covariance(fisher_new, "the new log's Fisher information");
  // one_covariance: the statistic as if the old estimate were exact (the
  // tests show that its false-alarm rate then leaves its band).
  const Eigen::MatrixXd c_sum = one_covariance ? c_new : Eigen::MatrixXd(c_old + c_new);
  const Eigen::VectorXd d = x_new - x_old;
  const std::vector<std::string> names = layout.FreeEntryNames();

  CheckOutcome out;
  out.level = level;
  std::vector<int> overall;
  int i = 0;
  for (const ParameterBlock& b : layout.blocks()) {
    if (!b.free) continue;
    BlockCheck c;
    c.name = b.name;
    c.role = BlockCheckRole(b.name, &c.not_tested_reason);
    c.in_overall = c.role == CheckRole::kCalibration ||
                   (c.role == CheckRole::kTurnOn && include_gyroscope_bias);
    if (c.in_overall) c.not_tested_reason.clear();
    std::vector<int> idx;
    for (int j = 0; j < b.size(); ++j) {
      if (b.IsEntryFree(j)) idx.push_back(i++);
    }
    if (idx.empty()) continue;
    c.dof = static_cast<int>(idx.size());
    c.old_values.resize(c.dof);
    c.new_values.resize(c.dof);
    c.change_in_standard_errors.resize(c.dof);
    for (int k = 0; k < c.dof; ++k) {
      const int e = idx[k];
      c.entries.push_back(names[e]);
      c.old_values[k] = x_old[e];
      c.new_values[k] = x_new[e];
      c.change_in_standard_errors[k] = d[e] / std::sqrt(std::max(c_sum(e, e), 1e-300));
    }
    c.statistic = Wald(d, c_sum, idx);
    c.p_value = PValue(c.statistic, c.dof);
    c.moved = c.p_value < level;
    if (c.in_overall) {
      overall.insert(overall.end(), idx.begin(), idx.end());
      out.overall_blocks.push_back(c.name);
    }
    out.blocks.push_back(std::move(c));
  }
  if (overall.empty()) {
    throw Error(
        "check: no free block of the result is a calibration of the sensor (all are "
        "per-recording quantities); there is nothing to test");
  }
  out.dof = static_cast<int>(overall.size());
  out.statistic = Wald(d, c_sum, overall);
  out.p_value = PValue(out.statistic, out.dof);
  out.valid = out.p_value >= level;
  return out;
}

std::string CheckText(const CheckOutcome& out,
                      const std::string& result_path,
                      const std::string& data_path) {
  std::ostringstream s;
  s << "check of " << result_path << " on " << data_path
    << " (Wald test with both Fisher informations, level " << Num(out.level) << "):\n";
  char line[256];
  std::snprintf(
      line, sizeof line, "  %-36s %4s %10s %9s %9s\n", "block", "dof", "W", "p-value", "max|z|");
  s << line;
  for (const BlockCheck& c : out.blocks) {
    const double zmax = c.change_in_standard_errors.cwiseAbs().maxCoeff();
    std::snprintf(line,
                  sizeof line,
                  "  %-36s %4d %10s %9s %9s  ",
                  c.name.c_str(),
                  c.dof,
                  Num(c.statistic).c_str(),
                  PText(c.p_value).c_str(),
                  Num(zmax).c_str());
    s << line
      << (c.in_overall ? (c.moved ? "MOVED" : "tested") : "reported only: " + c.not_tested_reason)
      << "\n";
    if (!c.moved) continue;
    s << "      change in standard errors, (new - old) / sqrt(se_old^2 + se_new^2):";
    for (int k = 0; k < c.dof; ++k) {
      const std::string& e = c.entries[k];
      const std::size_t bracket = e.find('[');
      s << " " << (bracket == std::string::npos ? e : e.substr(bracket)) << " "
        << (c.change_in_standard_errors[k] >= 0 ? "+" : "") << Num(c.change_in_standard_errors[k]);
    }
    s << "\n";
  }
  std::string list;
  for (const std::string& b : out.overall_blocks) list += (list.empty() ? "" : ", ") + b;
  s << "overall (" << list << "): W = " << Num(out.statistic) << ", " << out.dof
    << " degrees of freedom, p-value " << PText(out.p_value) << "\n";
  if (out.valid) {
    s << "accepted at level " << Num(out.level)
      << ": the new log is consistent with the stored calibration\n";
  } else {
    std::string moved;
    for (const BlockCheck& c : out.blocks) {
      if (c.moved && c.in_overall) {
        moved += (moved.empty() ? "" : ", ") + c.name + " (p-value " + PText(c.p_value) + ")";
      }
    }
    s << "rejected at level " << Num(out.level)
      << ": the stored calibration does not hold for the new log"
      << (moved.empty() ? std::string(" (no single block moved at the level)")
                        : "; moved: " + moved)
      << "\n";
  }
  return s.str();
}

std::string CheckYaml(const CheckOutcome& out,
                      const std::string& result_path,
                      const std::string& data_path) {
  YamlTree t;
  t.Set("pemcal_check", 1.0);
  t.Set("result", result_path);
  t.Set("data", data_path);
  t.Set("level", out.level);
  t.Set("verdict", out.valid ? "accepted" : "rejected");
  t.SetStrings("overall.blocks", out.overall_blocks);
  t.Set("overall.dof", static_cast<double>(out.dof));
  t.Set("overall.statistic", out.statistic);
  t.Set("overall.p_value", out.p_value);
  for (const BlockCheck& c : out.blocks) {
    const std::string key = "blocks." + c.name + ".";
    t.SetBool(key + "in_overall_test", c.in_overall);
    if (!c.in_overall) t.Set(key + "not_tested_because", c.not_tested_reason);
    t.Set(key + "dof", static_cast<double>(c.dof));
    t.Set(key + "statistic", c.statistic);
    t.Set(key + "p_value", c.p_value);
    t.SetBool(key + "moved", c.moved);
    t.SetStrings(key + "entries", c.entries);
    t.Set(key + "old", NamedValue{"", c.dof, 1, c.old_values, ""});
    t.Set(key + "new", NamedValue{"", c.dof, 1, c.new_values, ""});
    t.Set(key + "change_in_standard_errors",
          NamedValue{"", c.dof, 1, c.change_in_standard_errors, ""});
  }
  return t.Emit(
      "pemcal check: a stored calibration tested against a new log (Wald test, W = "
      "d^T (C_old + C_new)^-1 d over the free entries)");
}

}  // namespace pemcal
