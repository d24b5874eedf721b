// `pemcal compare`: several optimizer backends on one log, one table.
//
// YAML: the usual `model` section, `data` (real logs) or `simulation`
// (compare.simulate: true), and
//   compare:
//     simulate: false            # true: simulate the log from `simulation`
//     output_prefix: ../results/compare   # writes PREFIX.csv and PREFIX.md
//     iteration_log: false       # print every backend's iteration table
//     optimizers:                # each entry is an `optimizer` section, plus
//       - {name: gauss_newton}   # an optional `label` for the table
//       - {name: nlopt, algorithm: LD_LBFGS, label: lbfgs}
// The `optimizer` and `output` sections of a calibration config may be
// present and are ignored.
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/compare_backends.h"
#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

namespace {

std::string Fmt(const char* format, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, v);
  return buffer;
}

std::string MarkdownCell(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

// The table as rows of cells; the first row is the header.
std::vector<std::vector<std::string>> Table(const CompareOutcome& o, bool with_message) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header = {"backend",
                                     "derivatives",
                                     "termination",
                                     "iterations",
                                     "cost_evaluations",
                                     "gradient_evaluations",
                                     "curvature_evaluations",
                                     "wall_time_s",
                                     "final_cost",
                                     "cost_minus_best",
                                     "gradient_max_norm",
                                     "scaled_gradient"};
  for (const auto& b : o.truth_blocks) header.push_back("rms_error." + b);
  if (with_message) header.push_back("message");
  rows.push_back(header);
  double best = INFINITY;
  for (const auto& r : o.rows) {
    if (r.summary.IsUsable()) best = std::min(best, r.summary.final_cost);
  }
  for (const auto& r : o.rows) {
    const Summary& s = r.summary;
    std::vector<std::string> row = {
        r.label,
        r.derivatives == DerivativeMethod::kNumeric ? "numeric" : "autodiff",
        ToString(s.termination),
        std::to_string(s.iterations),
        std::to_string(s.evaluations.cost),
        std::to_string(s.evaluations.gradient),
        std::to_string(s.evaluations.curvature),
        Fmt("%.3f", r.wall_time_s),
        Fmt("%.12g", s.final_cost),
        Fmt("%.3e", s.final_cost - best),
        Fmt("%.3e", s.gradient_max_norm),
        Fmt("%.3e", s.scaled_gradient)};
    for (double e : r.rms_errors) row.push_back(Fmt("%.4e", e));
    if (with_message) row.push_back(s.message);
    rows.push_back(row);
  }
  return rows;
}

std::string ToCsv(const std::vector<std::vector<std::string>>& table) {
  std::string out;
  for (const auto& row : table) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + CsvField(row[i]);
    out += "\n";
  }
  return out;
}

std::string ToMarkdown(const std::vector<std::vector<std::string>>& table,
                       const std::string& title) {
  std::ostringstream out;
  out << title << "\n\n";
  for (std::size_t r = 0; r < table.size(); ++r) {
    out << "|";
    for (const auto& cell : table[r]) out << " " << MarkdownCell(cell) << " |";
    out << "\n";
    if (r == 0) {
      out << "|";
      for (std::size_t i = 0; i < table[r].size(); ++i) out << (i < 3 ? " --- |" : " ---: |");
      out << "\n";
    }
  }
  return out.str();
}

}  // namespace

CompareOutcome CompareCommand(const CompareRequest& request, std::ostream* log, std::ostream* out) {
  const ConfigNode cfg = ConfigNode::LoadFile(request.config_path);
  const ConfigNode compare = cfg.Section("compare");
  const bool simulate = compare.GetBool("simulate", false);

  LoadOptions load;
  std::string data_path;
  if (!simulate) {
    const ConfigNode data = cfg.Section("data");
    load = ParseDataOptions(data);
    data_path = ParseDataPath(data, request.config_path, request.data_path);
  } else {
    cfg.Accept("data");  // a calibration config's log; not used when simulating
    if (request.data_path) {
      compare.AddError("simulate", "is true, so the log is simulated and --data cannot be used");
    }
  }

  const ConfigNode model_section = cfg.Section("model");
  const ModelChoice model = ParseModelSection(model_section);
  std::unique_ptr<Simulator> simulator;
  int seed = 1;
  if (simulate) {
    const ConfigNode simulation = cfg.Section("simulation");
    if (!cfg.Has("simulation")) {
      compare.AddError("simulate", "is true but the config has no `simulation` section");
    }
    seed = simulation.GetInt("seed", 1, 0, 2147483647);
    if (model.plugin) simulator = model.plugin->ParseSimulation(model_section, simulation);
  } else {
    cfg.Accept("simulation");  // read by `pemcal simulate` from the same file
  }

  const std::vector<CompareEntry> entries = ParseCompareEntries(compare, "optimizers");

  std::string prefix = request.output_prefix.value_or("");
  compare.Accept("output_prefix");  // known even when --output-prefix overrides it
  if (!request.output_prefix) {
    if (!compare.Has("output_prefix")) {
      compare.AddError("output_prefix",
                       "missing; give the prefix of the tables here or with --output-prefix");
    }
    prefix = ResolveConfigPath(request.config_path, compare.GetString("output_prefix", ""));
  }
  const bool iteration_log = compare.GetBool("iteration_log", false);
  for (const char* key : {"optimizer", "output"}) cfg.Accept(key);  // calibration sections
  cfg.Finish();  // every configuration problem, at once, before any work

  CompareOutcome outcome;
  outcome.csv_path = prefix + ".csv";
  outcome.markdown_path = prefix + ".md";
  outcome.simulated = simulate;
  CheckWritable(outcome.csv_path);  // the folder is created when the tables are written
  CheckWritable(outcome.markdown_path);
  CheckNotAnInput(outcome.csv_path, "the table", {data_path, request.config_path});
  CheckNotAnInput(outcome.markdown_path, "the table", {data_path, request.config_path});

  std::vector<NamedValue> truth;
  std::shared_ptr<const Sequence> sequence;
  std::string source;
  if (simulate) {
    sequence =
        std::make_shared<const Sequence>(simulator->Run(static_cast<std::uint64_t>(seed), &truth));
    source = "a log simulated from `simulation` (seed " + std::to_string(seed) + ")";
  } else {
    sequence = std::make_shared<const Sequence>(LoadSequence(data_path, load));
    source = data_path;
  }
  // Each backend starts from the same weights (MinimizeWithFrozenWeights
  // resets them), so robust configurations compare like with like.
  const std::unique_ptr<CalibrationProblem> problem =
      CreateCalibrationProblem(model, sequence, cfg);
  const ParameterLayout& layout = problem->layout();
  if (log) *log << problem->Preamble() << "\n";

  // RMS-error columns: the free blocks whose true value the simulator knows.
  outcome.truth_blocks = TruthBlocks(*problem, truth);

  for (const CompareEntry& e : entries) {
    CompareRow row = RunCompareBackend(*problem,
                                       e,
                                       EffectiveThreads(request.threads, e.choice.threads),
                                       iteration_log ? log : nullptr,
                                       outcome.truth_blocks,
                                       truth);
    if (log) {
      if (row.label != row.summary.optimizer) *log << row.label << ": ";
      *log << row.summary.BriefReport() << "\n";
    }
    outcome.rows.push_back(std::move(row));
  }

  std::ostringstream title;
  title << "# Optimizer comparison\n\nLog: " << source << ", " << sequence->size() << " samples; "
        << layout.num_free() << " free parameters; every backend starts from the same point.";
  if (!outcome.truth_blocks.empty()) {
    title << " rms_error: root-mean-square difference from the simulation's truth.";
  }
  outcome.csv = ToCsv(Table(outcome, /*with_message=*/true));
  outcome.markdown = ToMarkdown(Table(outcome, /*with_message=*/false), title.str());
  WriteFileAtomically(outcome.csv_path, outcome.csv);
  WriteFileAtomically(outcome.markdown_path, outcome.markdown);
  if (out) *out << outcome.markdown;
  if (log)
    *log << "tables written to " << outcome.csv_path << " and " << outcome.markdown_path << "\n";
  return outcome;
}

}  // namespace pemcal
