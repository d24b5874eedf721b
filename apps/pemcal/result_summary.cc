#include "apps/pemcal/result_summary.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/result_nodes.h"
#include "framework/error.h"
#include "framework/model_fit.h"

namespace pemcal {
namespace {

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

using result_nodes::Find;
using result_nodes::Fmt;
using result_nodes::Leaves;
using result_nodes::NumberAt;
using result_nodes::Root;
using result_nodes::Split;
using result_nodes::TextAt;

// Two significant digits of the smallest positive standard error, at most
// 12 decimals (a standard error of 1e-15 is a gauge's rounding, not a digit).
int DecimalsFor(const std::vector<double>& errors) {
  double smallest = HUGE_VAL;
  for (double e : errors) {
    if (e > 0.0 && std::isfinite(e)) smallest = std::min(smallest, e);
  }
  if (!std::isfinite(smallest)) return -1;
  return std::clamp(1 - static_cast<int>(std::floor(std::log10(smallest))), 0, 12);
}

std::string Number(double v, int decimals) {
  if (decimals < 0) return Fmt(v, 6);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::vector<double> Flat(const YAML::Node& node) {
  try {
    return result_nodes::Numbers(node, "");
  } catch (const Error&) {
    return {};
  }
}

// The blocks with standard errors, or the free ones when the fit gave none.
std::vector<SummaryBlock> ReadBlocks(const ConfigNode& result) {
  const YAML::Node params = Root(result, "parameters");
  const YAML::Node se = Root(result, "standard_errors");
  const YAML::Node units = Root(result, "units");
  std::vector<std::string> names;
  if (se.IsMap() && se.size() > 0) {
    std::vector<std::pair<std::string, YAML::Node>> leaves;
    Leaves(se, "", &leaves);
    for (const auto& leaf : leaves) names.push_back(leaf.first);
  } else {
    const YAML::Node free = Find(Root(result, "reproduce"), {"free_blocks"});
    if (free.IsSequence()) {
      for (const auto& f : free) names.push_back(f.Scalar());
    }
  }
  // The biases and gains `apply` uses that the fit held (e.g. the
  // gyroscope bias at its rest mean): part of the calibration the user
  // gets, shown without a standard error and said to be held.
  std::vector<std::pair<std::string, YAML::Node>> reported;
  Leaves(params, "", &reported);
  std::vector<std::string> held;
  for (const auto& leaf : reported) {
    const std::string& n = leaf.first;
    const bool calibration = EndsWith(n, ".bias") || EndsWith(n, ".gain_misalignment");
    if (calibration && std::find(names.begin(), names.end(), n) == names.end()) {
      held.push_back(n);
    }
  }
  names.insert(names.end(), held.begin(), held.end());
  std::vector<SummaryBlock> out;
  for (const std::string& name : names) {
    const YAML::Node value = Find(params, Split(name));
    if (!value.IsDefined() || value.IsMap()) continue;  // reported in another form
    SummaryBlock b;
    b.name = name;
    b.values = Flat(value);
    if (b.values.empty()) continue;
    if (value.IsSequence() && value.size() > 0 && value[0].IsSequence()) {
      b.rows = static_cast<int>(value.size());
    } else {
      b.rows = 1;
    }
    b.cols = static_cast<int>(b.values.size()) / b.rows;
    if (b.rows * b.cols != static_cast<int>(b.values.size())) b.rows = 1, b.cols = b.values.size();
    const YAML::Node e = Find(se, Split(name));
    if (e.IsDefined()) b.errors = Flat(e);
    if (b.errors.size() != b.values.size()) b.errors.clear();
    const YAML::Node u = Find(units, Split(name));
    if (u.IsDefined() && u.IsScalar()) b.unit = u.Scalar();
    b.decimals = DecimalsFor(b.errors);
    b.held = std::find(held.begin(), held.end(), name) != held.end();
    out.push_back(std::move(b));
  }
  return out;
}

SummaryVerdict StatusVerdict(const ConfigNode& result, std::vector<std::string>* improve) {
  const std::string status = TextAt(result, "status");
  const double iterations = NumberAt(result, "iterations");
  if (status == "converged") {
    std::string text = "converged";
    if (std::isfinite(iterations)) {
      text += Root(result, "model_selection").IsDefined()
                  ? " (the fitting was done in the model selection; the final fit took " +
                        Fmt(iterations) + " iterations from its estimate)"
                  : " (" + Fmt(iterations) + " iterations)";
    }
    return {"status", text, true};
  }
  improve->push_back(
      std::string(status == "max_iterations" ? "raise optimizer.max_iterations, or " : "") +
      "free fewer blocks (model.free), or start closer (model.initial)");
  return {"status",
          "did not converge: " + (status.empty() ? std::string("?") : status) +
              (TextAt(result, "message").empty() ? "" : " (" + TextAt(result, "message") + ")") +
              "; no standard errors",
          false};
}

SummaryVerdict IdentifiabilityVerdict(const ConfigNode& result, std::vector<std::string>* improve) {
  const YAML::Node id = Root(result, "identifiability");
  const YAML::Node flag = Find(id, {"identifiable"});
  if (flag.IsDefined() && flag.Scalar() == "true") {
    const YAML::Node smallest = Find(id, {"smallest_scaled_eigenvalues"});
    const std::vector<double> e = Flat(smallest);
    return {
        "identifiable",
        "yes" + (e.empty() ? std::string()
                           : " (smallest scaled eigenvalue " + Fmt(e.front(), 3) + ", threshold " +
                                 Fmt(NumberAt(result, "identifiability.threshold"), 3) + ")"),
        true};
  }
  const std::string reason = TextAt(result, "identifiability.reason");
  if (!reason.empty()) return {"identifiable", reason, false};
  std::string text = "no; weak directions:";
  for (int w = 1;; ++w) {
    const YAML::Node d = Find(id, {"weak_direction_" + std::to_string(w)});
    if (!d.IsDefined()) break;
    std::string list;
    const YAML::Node p = Find(d, {"parameters"});
    if (p.IsSequence()) {
      for (const auto& name : p) list += (list.empty() ? "" : ", ") + name.Scalar();
    }
    text += (w > 1 ? ";" : "") + std::string(" ") + std::to_string(w) + ": " + list;
    const std::string advice = Find(d, {"advice"}).IsDefined() ? Find(d, {"advice"}).Scalar() : "";
    if (!advice.empty() && std::find(improve->begin(), improve->end(), advice) == improve->end()) {
      improve->push_back(advice);
    }
  }
  return {"identifiable", text, false};
}

SummaryVerdict FitVerdict(const ConfigNode& result, std::vector<std::string>* improve) {
  const std::string verdict = TextAt(result, "diagnostics.model_fit.verdict");
  if (verdict.empty()) return {"model fit", "not assessed (not in the result)", true};
  if (verdict != "poor") return {"model fit", "good: " + ModelFitExplanation(result, false), true};
  const std::string to_try = TextAt(result, "diagnostics.model_fit.to_try");
  if (!to_try.empty()) improve->push_back(to_try);
  return {"model fit", "poor: " + TextAt(result, "diagnostics.model_fit.reason"), false};
}

// A path as one shell word.
std::string Shell(const std::string& path) {
  const bool plain = !path.empty() && std::all_of(path.begin(), path.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string("_./-+:=@%").find(c) != std::string::npos;
  });
  if (plain) return path;
  std::string out = "'";
  for (char c : path) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<std::string> Commands(const ConfigNode& result,
                                  const std::string& result_path,
                                  const std::string& report_path) {
  if (result_path.empty()) return {};  // the result was only returned, not written
  const std::string r = Shell(result_path);
  const std::string data = TextAt(result, "data");
  std::vector<std::string> out = {"pemcal apply " + r + " --data " +
                                  (data.empty() ? std::string("LOG") : Shell(data)) +
                                  " --output calibrated.csv"};
  const std::string model = TextAt(result, "model");
  std::vector<std::pair<std::string, std::string>> formats;
  if (Models().Has(model)) formats = Models().Create(model)->ExportFormats();
  if (!formats.empty()) {
    std::string others;
    for (std::size_t i = 1; i < formats.size(); ++i) {
      others += (others.empty() ? "" : ", ") + formats[i].first;
    }
    out.push_back("pemcal export " + r + " --format " + formats.front().first +
                  " --output imu.yaml" + (others.empty() ? "" : "   (or --format " + others + ")"));
  }
  if (report_path.empty()) out.push_back("pemcal report " + r + " --output report.html");
  return out;
}

}  // namespace

std::string UnitText(const std::string& unit) { return unit == "1" ? "dimensionless" : unit; }

std::string BlockRowText(const SummaryBlock& block, int row, bool errors) {
  const std::vector<double>& v = errors ? block.errors : block.values;
  if (block.rows * block.cols == 1) return v.empty() ? "" : Number(v[0], block.decimals);
  std::string out = "[";
  for (int c = 0; c < block.cols; ++c) {
    const std::size_t i = static_cast<std::size_t>(row * block.cols + c);
    out += (c ? ", " : "") + (i < v.size() ? Number(v[i], block.decimals) : std::string("?"));
  }
  return out + "]";
}

std::string ModelFitExplanation(const ConfigNode& result, bool with_bound) {
  const YAML::Node diag = Root(result, "diagnostics");
  if (!diag.IsMap()) return "";
  // Channel 0's figures directly under diagnostics, every other channel's
  // in a map of its name (apps/pemcal/calibrate.cc).
  std::vector<std::pair<std::string, YAML::Node>> channels = {{"", diag}};
  for (const auto& kv : diag) {
    if (kv.second.IsMap() && kv.second["mean_nis"].IsDefined()) {
      channels.push_back({kv.first.as<std::string>(), kv.second});
    }
  }
  auto num = [](const YAML::Node& n, const char* key) {
    const YAML::Node v = n[key];
    return v.IsDefined() && v.IsScalar() ? v.as<double>() : result_nodes::kNaN;
  };
  std::string out;
  for (const auto& [name, d] : channels) {
    if (!d["mean_nis"].IsDefined()) continue;
    const double m = num(d, "expected_mean_nis");
    const bool windowed = d["max_autocorrelation"].IsDefined();
    const double a = num(d, windowed ? "max_autocorrelation" : "max_autocorrelation_lags_1_10");
    const double bound = num(d, "autocorrelation_bound");
    out += (out.empty() ? "" : "; ") + (name.empty() ? "" : name + ": ") + "mean NIS " +
           Fmt(num(d, "mean_nis"), 3) + " (" + Fmt(m) + " expected, poor above " +
           Fmt(kMisfitNisFactor * m) + "), largest autocorrelation of the whitened innovations " +
           Fmt(a, 3) + " at " + (windowed ? "10-100 ms" : "lags 1-10") + " (poor above " +
           Fmt(kMisfitAutocorrelation) + ")";
    if (!with_bound || !std::isfinite(bound)) continue;
    out += a > bound ? ", above the bound " + Fmt(bound, 3) +
                           " = 3 / sqrt(samples) that a white sequence of this length stays "
                           "below, as the innovations of every real log are"
                     : ", below the bound " + Fmt(bound, 3) +
                           " = 3 / sqrt(samples) of a white sequence of this length";
  }
  return out;
}

ResultSummary SummarizeResult(const ConfigNode& result,
                              const std::string& result_path,
                              const std::string& report_path) {
  ResultSummary s;
  s.blocks = ReadBlocks(result);
  s.verdicts.push_back(StatusVerdict(result, &s.improve));
  s.verdicts.push_back(IdentifiabilityVerdict(result, &s.improve));
  s.verdicts.push_back(FitVerdict(result, &s.improve));
  const double raw = NumberAt(result, "diagnostics.rest_norm.rms_raw");
  const double cal = NumberAt(result, "diagnostics.rest_norm.rms_calibrated");
  const double rests = NumberAt(result, "diagnostics.rest_norm.rests");
  if (std::isfinite(raw) && std::isfinite(cal) && rests > 0) {
    s.rests = static_cast<int>(rests);
    s.rest_norm_raw = raw;
    s.rest_norm_calibrated = cal;
    s.verdicts.push_back({"rest norm",
                          "RMS of |rest mean| - g over " + std::to_string(s.rests) + " rests: " +
                              Fmt(raw, 3) + " m/s^2 raw -> " + Fmt(cal, 3) + " m/s^2 calibrated",
                          cal <= raw});
  }
  s.commands = Commands(result, result_path, report_path);
  return s;
}

std::string SummaryText(const ResultSummary& s) {
  std::ostringstream out;
  out << "calibration (estimate +- standard error; they assume the model describes the log):\n";
  std::size_t width = 0;
  for (const SummaryBlock& b : s.blocks) width = std::max(width, b.name.size());
  for (const SummaryBlock& b : s.blocks) {
    const std::string unit = UnitText(b.unit);
    for (int r = 0; r < b.rows; ++r) {
      std::string name = r == 0 ? b.name : "";
      name.resize(width, ' ');
      out << "  " << name << "  " << BlockRowText(b, r, false);
      if (!b.errors.empty()) out << " +- " << BlockRowText(b, r, true);
      if (r + 1 == b.rows && !unit.empty()) out << (b.unit == "1" ? " (" + unit + ")" : " " + unit);
      if (r + 1 == b.rows && b.held) out << " (held, not fitted)";
      out << "\n";
    }
  }
  for (const SummaryVerdict& v : s.verdicts) out << "  " << v.label << ": " << v.text << "\n";
  if (!s.improve.empty()) {
    out << "  before relying on it: see the warning" << (s.improve.size() > 1 ? "s" : "")
        << " on stderr (what to record or change)\n";
  }
  if (!s.commands.empty()) out << "next:\n";
  for (const std::string& c : s.commands) out << "  " << c << "\n";
  return out.str();
}

}  // namespace pemcal
