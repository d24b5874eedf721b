// PREFIX.md of the fleet and compare kinds, from the parsed table alone (so
// that merged shards give the bytes of one process, but for the measured
// wall times of a comparison).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "apps/pemcal/experiment_fleet.h"

namespace pemcal {

namespace {

std::string Fmt(const char* format, double v) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

std::string Cell(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

int Column(const ExperimentTable& t, const std::string& name) {
  for (std::size_t i = 0; i < t.columns.size(); ++i) {
    if (t.columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string FieldOf(const ExperimentRow& r, int c) { return c < 0 ? "" : r.fields[c]; }

double Value(const std::string& text) {
  return text.empty() ? NAN : std::strtod(text.c_str(), nullptr);
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Statuses(const ExperimentTable& t) {
  std::map<std::string, int> statuses;
  for (const ExperimentRow& r : t.rows)
    ++statuses[r.status + " (exit " + std::to_string(r.exit_status) + ")"];
  std::string out;
  for (const auto& [status, count] : statuses)
    out += " " + status + " " + std::to_string(count) + ";";
  return out;
}

std::string Verdict(const std::string& field, const char* yes, const char* no) {
  return field.empty() ? "-" : field == "1" ? yes : no;
}

void FleetParameters(const ExperimentTable& t, std::ostringstream& md) {
  md << "\n## Parameters\n\nEach sensor's value (standard error) as its result file has them, "
        "in the result's units; (held): not estimated, held at its start; -: not in the result.\n\n"
        "| entry |";
  for (const ExperimentRow& r : t.rows) md << " " << Cell(r.fields[0]) << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < t.rows.size(); ++i) md << "---:|";
  md << "\n";
  for (std::size_t c = 0; c + 1 < t.columns.size(); ++c) {
    if (t.columns[c].find('[') == std::string::npos || t.columns[c + 1] != t.columns[c] + ".se")
      continue;
    md << "| " << t.columns[c] << " |";
    for (const ExperimentRow& r : t.rows) {
      const std::string& v = r.fields[c];
      const std::string& se = r.fields[c + 1];
      md << " "
         << (v.empty() ? "-"
                       : Fmt("%.6g", Value(v)) +
                             (se.empty() ? " (held)" : " (" + Fmt("%.2g", Value(se)) + ")"))
         << " |";
    }
    md << "\n";
  }
}

}  // namespace

bool IsFleetTable(const ExperimentTable& t) {
  return t.columns.size() >= 2 && t.columns[0] == "sensor" && t.columns[1] == "path";
}

bool IsCompareTable(const ExperimentTable& t) {
  return t.columns.size() >= 3 && t.columns[0] == "log" && t.columns[1] == "sensor" &&
         t.columns[2] == "backend";
}

std::string FleetMarkdown(const ExperimentTable& t) {
  const int ident = Column(t, "identifiable"), fit = Column(t, "model_fit");
  const int raw = Column(t, "rest_norm_rms_raw"), cal = Column(t, "rest_norm_rms_calibrated");
  std::ostringstream md;
  md << "# Fleet calibration\n\n"
     << t.rows.size() << " logs; status:" << Statuses(t)
     << "\n\nRest norm: RMS over the rests of |a| - g, raw and calibrated (m/s^2).\n\n"
        "| sensor | status | exit | identifiable | model fit | rest norm raw | rest norm "
        "calibrated |\n"
        "|---|---|---:|---|---|---:|---:|\n";
  std::vector<const ExperimentRow*> failed;
  for (const ExperimentRow& r : t.rows) {
    const bool has_result = r.status != "error" && r.status != "internal_error";
    if (!has_result) failed.push_back(&r);
    md << "| " << Cell(r.fields[0]) << " | " << r.status << " | " << r.exit_status << " | "
       << Verdict(FieldOf(r, ident), "yes", "no") << " | "
       << Verdict(FieldOf(r, fit), "good", "poor") << " | " << Fmt("%.4g", Value(FieldOf(r, raw)))
       << " | " << Fmt("%.4g", Value(FieldOf(r, cal))) << " |\n";
  }
  FleetParameters(t, md);
  md << "\n## Failures\n\n";
  if (failed.empty()) md << "None: every log has a result.\n";
  for (const ExperimentRow* r : failed) {
    md << "- " << Cell(r->fields[0]) << " (" << Cell(r->fields[1]) << "): exit " << r->exit_status
       << ", " << r->fields[2] << "\n";
  }
  return md.str();
}

std::string CompareExperimentMarkdown(const ExperimentTable& t) {
  struct Backend {
    int runs = 0, converged = 0;
    std::vector<double> iterations, times;
    double max_gap = NAN;
    std::vector<double> sq;  // per RMS column: sum of squares
    std::vector<int> n;
  };
  std::vector<int> rms;
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    if (t.columns[c].rfind("rms_error.", 0) == 0) rms.push_back(static_cast<int>(c));
  }
  std::vector<std::string> order;
  std::map<std::string, Backend> by;
  std::set<long> logs;
  const int it = Column(t, "iterations"), wall = Column(t, "wall_time_s"),
            gap = Column(t, "cost_gap");
  for (const ExperimentRow& r : t.rows) {
    const std::string& label = r.fields[2];
    if (!by.count(label)) order.push_back(label);
    Backend& b = by[label];
    b.sq.resize(rms.size()), b.n.resize(rms.size());
    logs.insert(static_cast<long>(Value(r.fields[0])));
    b.runs += 1;
    b.converged += r.status == "converged";
    if (!r.fields[it].empty()) b.iterations.push_back(Value(r.fields[it]));
    if (!r.fields[wall].empty()) b.times.push_back(Value(r.fields[wall]));
    const double g = Value(r.fields[gap]);
    if (std::isfinite(g)) b.max_gap = std::isfinite(b.max_gap) ? std::max(b.max_gap, g) : g;
    for (std::size_t k = 0; k < rms.size(); ++k) {
      const double e = Value(r.fields[rms[k]]);
      if (std::isfinite(e)) b.sq[k] += e * e, b.n[k] += 1;
    }
  }
  std::ostringstream md;
  md << "# Optimizer comparison\n\n"
     << logs.size() << " logs x " << order.size() << " backends; status:" << Statuses(t)
     << "\n\nPer backend: converged = rows that converged; iterations over the rows that ran; "
        "max cost gap = the largest final cost minus the least final cost of any backend on the "
        "same log (0: the best on every log)";
  if (!rms.empty())
    md << "; RMSE = sqrt of the mean over the logs of the squared RMS error of the block against "
          "the simulation's truth";
  md << ". The median wall time is measured (with the other runs going on), the one column that "
        "differs between runs of the same config and between merged shards and one process.\n\n"
        "| backend | runs | converged | median iterations | max iterations | median wall time (s) "
        "| max cost gap |";
  for (int c : rms) md << " RMSE " << t.columns[c].substr(10) << " |";
  md << "\n|---|---:|---:|---:|---:|---:|---:|";
  for (std::size_t k = 0; k < rms.size(); ++k) md << "---:|";
  md << "\n";
  for (const std::string& label : order) {
    const Backend& b = by[label];
    const double max_it =
        b.iterations.empty() ? NAN : *std::max_element(b.iterations.begin(), b.iterations.end());
    md << "| " << Cell(label) << " | " << b.runs << " | " << b.converged << " | "
       << Fmt("%.4g", Median(b.iterations)) << " | " << Fmt("%.0f", max_it) << " | "
       << Fmt("%.3g", Median(b.times)) << " | " << Fmt("%.3g", b.max_gap) << " |";
    for (std::size_t k = 0; k < rms.size(); ++k)
      md << " " << Fmt("%.4g", b.n[k] ? std::sqrt(b.sq[k] / b.n[k]) : NAN) << " |";
    md << "\n";
  }
  return md.str();
}

}  // namespace pemcal
