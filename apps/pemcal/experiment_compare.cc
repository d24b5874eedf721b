// experiment.kind: compare. Every backend of experiment.optimizers (each an
// `optimizer` section plus an optional `label`, as compare.optimizers of
// `pemcal compare`) on every log: simulated from `simulation` as montecarlo
// simulates them (run i with seed RunSeed(experiment.seed, i), with truth),
// or the logs of a fleet (experiment.logs or experiment.manifest, with
// their overrides). Row index = log * (number of backends) + backend, so a
// shard holds every backend of its logs (log % N == I - 1) and the cost gap
// to the log's best backend is computed here. One thread per (log,
// backend); the wall times are measured with the other runs going on.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/compare_backends.h"
#include "apps/pemcal/experiment_fleet.h"
#include "framework/error.h"

namespace pemcal {

namespace {

constexpr const char* kCompareColumns[] = {"log",
                                           "sensor",
                                           "backend",
                                           "iterations",
                                           "cost_evaluations",
                                           "gradient_evaluations",
                                           "wall_time_s",
                                           "final_cost",
                                           "cost_gap"};
constexpr int kCostColumn = 7, kGapColumn = 8;

struct Setup {
  bool simulated = false;
  std::vector<FleetLog> logs;  // a fleet's; empty when simulated
  std::unique_ptr<Simulator> simulator;
  std::string config_text;          // the file's, for every backend's section
  std::vector<std::string> labels;  // per backend
  std::vector<std::string> truth_blocks;
  long log_count = 0;
};

std::string ReadConfig(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int ExitStatusOf(const Summary& s) {
  switch (s.termination) {
    case TerminationType::kConverged:
      return 0;
    case TerminationType::kMaxIterations:
      return kExitMaxIterations;
    case TerminationType::kStalled:
      return kExitStalled;
    default:
      return kExitNumericalFailure;
  }
}

std::string OneLine(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c != '\r') out += c == '\n' ? ' ' : c;
  }
  return out;
}

// The log `index` (its truth when simulated) and its problem, with the
// config text's model section; everything parsed anew in this thread.
std::unique_ptr<CalibrationProblem> MakeProblem(const Setup& setup,
                                                long index,
                                                std::uint64_t seed,
                                                const std::string& config_path,
                                                std::vector<NamedValue>* truth) {
  const std::string& text = setup.simulated ? setup.config_text : setup.logs[index].config_text;
  const ConfigNode m = ConfigNode::LoadString(text, config_path);
  const ModelChoice model = ParseModelSection(m.Section("model"));
  m.ThrowIfErrors();
  std::shared_ptr<const Sequence> log;
  if (setup.simulated) {
    log = std::make_shared<const Sequence>(setup.simulator->Run(seed, truth));
  } else {
    log = std::make_shared<const Sequence>(
        LoadSequence(setup.logs[index].file, ParseDataOptions(m.Section("data"))));
  }
  return CreateCalibrationProblem(model, log, m);
}

// Reads the sections (problems recorded in cfg), then cfg.Finish().
Setup ParseSetup(const ExperimentContext& ctx) {
  const ConfigNode& cfg = *ctx.cfg;
  const ConfigNode experiment = cfg.Section("experiment");
  Setup setup;
  setup.config_text = ReadConfig(ctx.config_path);
  setup.simulated = !experiment.Has("logs") && !experiment.Has("manifest");
  const ConfigNode model_section = cfg.Section("model");
  const ModelChoice model = ParseModelSection(model_section);
  const std::vector<CompareEntry> entries = ParseCompareEntries(experiment, "optimizers");
  if (setup.simulated) {
    if (!cfg.Has("simulation")) {
      cfg.AddError("simulation",
                   "missing; a compare experiment simulates its logs from it, or "
                   "takes real ones from experiment.logs or experiment.manifest");
    }
    const ConfigNode simulation = cfg.Section("simulation");
    simulation.Accept("seed");  // run i uses RunSeed(experiment.seed, i) instead
    if (model.plugin) setup.simulator = model.plugin->ParseSimulation(model_section, simulation);
    cfg.Accept("data");
  } else {
    if (ctx.runs_given) {
      experiment.AddError("runs",
                          "the logs are a fleet's, one run per log; leave experiment.runs "
                          "and --runs out");
    }
    const ConfigNode data = cfg.Section("data");
    ParseDataOptions(data);
    data.Accept("path");
    setup.logs = ParseFleetLogs(cfg, ctx.config_path);
    cfg.Accept("simulation");
  }
  for (const char* key : {"optimizer", "output"})
    cfg.Accept(key);  // a calibration config's; unused
  cfg.Finish();
  if (model.plugin->Selection(*model.config).enabled) {
    throw Error(model_section.Where("free") +
                ": auto chooses the blocks log by log; the backends "
                "are compared on one set of free blocks, so list them");
  }
  for (const CompareEntry& e : entries) {
    setup.labels.push_back(e.label.empty() ? e.choice.optimizer->name() : e.label);
    for (std::size_t j = 0; j + 1 < setup.labels.size(); ++j) {
      if (setup.labels[j] == setup.labels.back()) {
        throw Error(experiment.Where("optimizers") + ": two entries are '" + setup.labels.back() +
                    "'; give each a distinct `label`");
      }
    }
  }
  setup.log_count = setup.simulated ? ctx.runs : static_cast<long>(setup.logs.size());
  if (setup.simulated) {  // the RMS-error columns, from run 0's log (the same for every shard)
    std::vector<NamedValue> truth;
    setup.truth_blocks =
        TruthBlocks(*MakeProblem(setup, 0, RunSeed(ctx.seed, 0), ctx.config_path, &truth), truth);
  }
  return setup;
}

// One (log, backend) row; a failure is a row with its status and message.
ExperimentRow RunOne(const Setup& setup,
                     const ExperimentContext& ctx,
                     std::size_t columns,
                     long index) {
  const long backends = static_cast<long>(setup.labels.size());
  const long log = index / backends;
  const int b = static_cast<int>(index % backends);
  const std::uint64_t seed = setup.simulated ? RunSeed(ctx.seed, log) : 0;
  ExperimentRow row{index, seed, "", 0, std::vector<std::string>(columns)};
  row.fields[0] = std::to_string(log);
  row.fields[1] = setup.simulated ? "" : setup.logs[log].sensor;
  row.fields[2] = setup.labels[b];
  try {
    std::vector<NamedValue> truth;
    const std::unique_ptr<CalibrationProblem> problem =
        MakeProblem(setup, log, seed, ctx.config_path, &truth);
    if (setup.simulated && TruthBlocks(*problem, truth) != setup.truth_blocks) {
      throw Error("run " + std::to_string(log) + ": its blocks with a truth differ from run 0's");
    }
    const ConfigNode o = ConfigNode::LoadString(setup.config_text, ctx.config_path);
    std::vector<CompareEntry> entries = ParseCompareEntries(o.Section("experiment"), "optimizers");
    o.ThrowIfErrors();
    const CompareRow r =
        RunCompareBackend(*problem, entries[b], 1, nullptr, setup.truth_blocks, truth);
    const Summary& s = r.summary;
    row.status = ToString(s.termination);
    row.exit_status = ExitStatusOf(s);
    row.fields[3] = std::to_string(s.iterations);
    row.fields[4] = std::to_string(s.evaluations.cost);
    row.fields[5] = std::to_string(s.evaluations.gradient);
    row.fields[6] = ExactNumber(r.wall_time_s);
    if (s.IsUsable()) row.fields[kCostColumn] = ExactNumber(s.final_cost);
    for (std::size_t k = 0; k < r.rms_errors.size() && s.IsUsable(); ++k) {
      row.fields[std::size(kCompareColumns) + k] = ExactNumber(r.rms_errors[k]);
    }
    if (!s.IsConverged()) row.fields.back() = OneLine(s.message);
  } catch (const std::exception& e) {
    const Error* error = dynamic_cast<const Error*>(&e);
    row.status = error ? "error" : "internal_error";
    row.exit_status = error ? error->exit_status() : 70;
    row.fields.back() = OneLine(e.what());
  }
  return row;
}

// cost_gap: each usable row's final cost minus the least of its log's.
void FillCostGaps(long backends, std::vector<ExperimentRow>* rows) {
  std::map<long, double> best;
  for (const ExperimentRow& r : *rows) {
    if (r.fields[kCostColumn].empty()) continue;
    const double c = std::strtod(r.fields[kCostColumn].c_str(), nullptr);
    auto [it, inserted] = best.emplace(r.index / backends, c);
    if (!inserted) it->second = std::min(it->second, c);
  }
  for (ExperimentRow& r : *rows) {
    if (r.fields[kCostColumn].empty()) continue;
    const double c = std::strtod(r.fields[kCostColumn].c_str(), nullptr);
    r.fields[kGapColumn] = ExactNumber(c - best.at(r.index / backends));
  }
}

}  // namespace

ExperimentTable RunCompareExperiment(const ExperimentContext& ctx) {
  const Setup setup = ParseSetup(ctx);
  ExperimentTable table;
  table.columns.assign(std::begin(kCompareColumns), std::end(kCompareColumns));
  for (const std::string& b : setup.truth_blocks) table.columns.push_back("rms_error." + b);
  table.columns.push_back("message");
  const long backends = static_cast<long>(setup.labels.size());
  std::vector<long> indices;
  for (long log = 0; log < setup.log_count; ++log) {
    if (!ctx.shard.Contains(log)) continue;
    for (long b = 0; b < backends; ++b) indices.push_back(log * backends + b);
  }
  const auto run = [&](long index, std::uint64_t) {
    return RunOne(setup, ctx, table.columns.size(), index);
  };
  table.rows =
      RunInParallel(indices, ctx.seed, ctx.threads, table.columns.size(), run, ctx.progress);
  for (ExperimentRow& r : table.rows) {  // the log's seed, not the row's
    r.seed = setup.simulated ? RunSeed(ctx.seed, r.index / backends) : 0;
  }
  FillCostGaps(backends, &table.rows);
  return table;
}

}  // namespace pemcal
