// Shared by `pemcal compare` and the experiment kind `compare`
// (compare_backends.h).
#include "apps/pemcal/compare_backends.h"

#include <chrono>
#include <cmath>

#include "optimizers/frozen_weights.h"

namespace pemcal {

const NamedValue* FindNamedValue(const std::vector<NamedValue>& values, const std::string& name) {
  for (const auto& v : values) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

namespace {

double RmsError(const Eigen::VectorXd& estimate, const Eigen::VectorXd& truth) {
  return std::sqrt((estimate - truth).squaredNorm() / static_cast<double>(estimate.size()));
}

}  // namespace

std::vector<CompareEntry> ParseCompareEntries(const ConfigNode& section, const std::string& key) {
  std::vector<CompareEntry> entries;
  const YAML::Node raw_list = section.Raw(key);
  const std::vector<ConfigNode> list = section.List(key);
  if (list.empty()) {
    section.AddError(key,
                     "missing or empty; expected a list of optimizer sections, e.g. "
                     "[{name: gauss_newton}, {name: nlopt, algorithm: LD_LBFGS}]");
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (!raw_list[i].IsMap()) {
      list[i].AddError("", "expected an optimizer section, e.g. {name: gauss_newton}");
      continue;
    }
    CompareEntry e;
    e.label = list[i].GetString("label", "");
    e.choice = ParseOptimizerSection(list[i]);
    entries.push_back(std::move(e));
  }
  return entries;
}

std::vector<std::string> TruthBlocks(const CalibrationProblem& problem,
                                     const std::vector<NamedValue>& truth) {
  const ParameterLayout& layout = problem.layout();
  const std::vector<NamedValue> reported_at_start = problem.Report(layout.values());
  std::vector<std::string> blocks;
  for (const auto& b : layout.blocks()) {
    const NamedValue* t = FindNamedValue(truth, b.name);
    const NamedValue* r = FindNamedValue(reported_at_start, b.name);
    if (b.free && t && r && t->values.size() == r->values.size()) blocks.push_back(b.name);
  }
  return blocks;
}

CompareRow RunCompareBackend(CalibrationProblem& problem,
                             const CompareEntry& entry,
                             int threads,
                             std::ostream* iteration_log,
                             const std::vector<std::string>& truth_blocks,
                             const std::vector<NamedValue>& truth) {
  const ParameterLayout& layout = problem.layout();
  CompareRow row;
  row.backend = entry.choice.name;
  row.derivatives = entry.choice.derivatives;
  const std::unique_ptr<Objective> objective = problem.MakeObjective(entry.choice.derivatives);
  objective->SetThreads(threads);
  Optimizer& optimizer = *entry.choice.optimizer;
  optimizer.set_log(iteration_log);
  row.x = layout.FreeValues();
  const auto start = std::chrono::steady_clock::now();
  row.summary = MinimizeWithFrozenWeights(problem, optimizer, *objective, &row.x, nullptr).summary;
  row.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  row.label = entry.label.empty() ? row.summary.optimizer : entry.label;
  const std::vector<NamedValue> reported = problem.Report(layout.Expand(row.x));
  for (const auto& name : truth_blocks) {
    row.rms_errors.push_back(
        RmsError(FindNamedValue(reported, name)->values, FindNamedValue(truth, name)->values));
  }
  return row;
}

}  // namespace pemcal
