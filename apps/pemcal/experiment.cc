// `pemcal experiment`: the common settings, the kinds, the runs on threads
// and the progress line; `pemcal merge`. The tables are in
// experiment_table.cc, the summary in experiment_summary.cc, the kinds in
// experiment_<kind>.cc.
//
// YAML (section `experiment`):
//   kind: montecarlo          # montecarlo | fleet | compare (ExperimentKinds())
//   runs: 1000                # --runs overrides (not for a fleet: one run per log)
//   seed: 1                   # run i simulates with RunSeed(seed, i)
//   output: ../results/mc     # PREFIX of PREFIX.csv, PREFIX.md; --output overrides
//   threads: 0                # runs at once (0: one per core); --threads overrides
//   reference: {source: TEXT, rmse: {BLOCK: value, ...}}   # optional
#include "apps/pemcal/experiment.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <fstream>
#include <mutex>
#include <ostream>
#include <sstream>
#include <thread>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/experiment_fleet.h"
#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

namespace {

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// "\r 120/1000 runs, 38.2 runs/s, 23 s left" until every run is done.
void ShowProgress(std::ostream* out,
                  const std::atomic<long>& done,
                  long total,
                  std::chrono::steady_clock::time_point start) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const long n = done.load();
  const double rate = elapsed > 0.0 ? n / elapsed : 0.0;
  char line[160];
  if (rate > 0.0) {
    std::snprintf(line,
                  sizeof line,
                  "\rexperiment: %ld/%ld runs, %.1f runs/s, %.0f s left   ",
                  n,
                  total,
                  rate,
                  (total - n) / rate);
  } else {
    std::snprintf(line, sizeof line, "\rexperiment: %ld/%ld runs   ", n, total);
  }
  *out << line << std::flush;
}

}  // namespace

std::uint64_t RunSeed(std::uint64_t seed, long index) {
  return SplitMix64(SplitMix64(seed) + static_cast<std::uint64_t>(index));
}

std::string ExactNumber(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

Shard ParseShard(const std::string& text) {
  Shard s;
  char slash = 0, rest = 0;
  std::istringstream in(text);
  if (!(in >> s.index >> slash >> s.count) || slash != '/' || (in >> rest) || s.count < 1 ||
      s.index < 1 || s.index > s.count) {
    throw Error("--shard '" + text + "': expected I/N with 1 <= I <= N, e.g. 3/8");
  }
  return s;
}

std::vector<long> ExperimentContext::Indices() const {
  std::vector<long> out;
  for (long i = 0; i < runs; ++i) {
    if (shard.Contains(i)) out.push_back(i);
  }
  return out;
}

const std::vector<std::pair<std::string, ExperimentKind>>& ExperimentKinds() {
  static const std::vector<std::pair<std::string, ExperimentKind>> kinds = {
      {"montecarlo", RunMonteCarlo}, {"fleet", RunFleet}, {"compare", RunCompareExperiment}};
  return kinds;
}

std::vector<ExperimentRow> RunInParallel(
    const std::vector<long>& indices,
    std::uint64_t seed,
    int threads,
    std::size_t field_count,
    const std::function<ExperimentRow(long, std::uint64_t)>& run,
    std::ostream* progress) {
  std::vector<ExperimentRow> rows(indices.size());
  std::atomic<std::size_t> next{0};
  std::atomic<long> done{0};
  std::mutex mutex;
  std::condition_variable finished;
  // Nothing thrown by a run leaves its thread: it becomes the run's row.
  auto worker = [&] {
    for (std::size_t k = next++; k < indices.size(); k = next++) {
      const long index = indices[k];
      const std::uint64_t run_seed = RunSeed(seed, index);
      ExperimentRow row;
      try {
        row = run(index, run_seed);
      } catch (const Error& e) {
        row = {index, run_seed, "error", e.exit_status(), {}};
      } catch (const std::exception& e) {
        row = {index, run_seed, "internal_error", 70, {}};
      }
      row.index = index;
      row.seed = run_seed;
      row.fields.resize(field_count);
      rows[k] = std::move(row);
      ++done;
      std::lock_guard<std::mutex> lock(mutex);
      finished.notify_all();
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(indices.size())));
  std::vector<std::thread> pool;
  for (int t = 0; t < n; ++t) pool.emplace_back(worker);
  if (progress) {
    const auto start = std::chrono::steady_clock::now();
    const long total = static_cast<long>(indices.size());
    std::unique_lock<std::mutex> lock(mutex);
    while (done.load() < total) {
      ShowProgress(progress, done, total, start);
      finished.wait_for(lock, std::chrono::milliseconds(250));
    }
    ShowProgress(progress, done, total, start);
    *progress << "\n";
  }
  for (std::thread& t : pool) t.join();
  return rows;
}

ExperimentReference ParseReference(const ConfigNode& experiment) {
  ExperimentReference ref;
  if (!experiment.Has("reference")) return ref;
  const ConfigNode section = experiment.Section("reference");
  ref.source = section.GetString("source", "");
  const YAML::Node rmse = section.Raw("rmse");
  if (!rmse.IsMap()) {
    section.AddError("rmse",
                     "expected a map of block name to RMSE, e.g. {accelerometer.bias: 0.0858}");
    return ref;
  }
  const ConfigNode values = section.Section("rmse");
  for (const auto& kv : rmse) {
    const std::string block = kv.first.as<std::string>();
    ref.rmse.emplace_back(block, values.GetDouble(block, 0.0, 0.0, 1e300));
  }
  return ref;
}

std::string WriteExperimentOutputs(const ExperimentTable& table,
                                   const ExperimentReference& reference,
                                   const std::string& prefix,
                                   const std::string& report_path) {
  const std::string csv = ExperimentCsv(table);
  // The summary is the parsed table's, as `pemcal merge` computes it.
  const ExperimentTable parsed = ParseExperimentCsv(csv, prefix + ".csv");
  const bool fleet = IsFleetTable(parsed), compare = IsCompareTable(parsed);
  if ((fleet || compare) && !report_path.empty()) {
    throw Error(prefix + ".csv: --report: the HTML report is for montecarlo tables; this is a " +
                std::string(fleet ? "fleet" : "compare") + " table");
  }
  const std::string markdown = fleet     ? FleetMarkdown(parsed)
                               : compare ? CompareExperimentMarkdown(parsed)
                                         : ExperimentMarkdown(parsed, reference);
  const std::string html = report_path.empty() ? "" : ExperimentReportHtml(parsed, reference);
  WriteFileAtomically(prefix + ".csv", csv);
  WriteFileAtomically(prefix + ".md", markdown);
  if (!report_path.empty()) WriteFileAtomically(report_path, html);
  return markdown;
}

ExperimentOutcome ExperimentCommand(const ExperimentRequest& request, std::ostream* log) {
  const ConfigNode cfg = ConfigNode::LoadFile(request.config_path);
  const ConfigNode experiment = cfg.Section("experiment");
  if (!cfg.Has("experiment")) {
    cfg.AddError("experiment",
                 "missing; expected {kind: montecarlo, runs: N, seed: S, output: PREFIX}");
  }
  std::vector<std::string> names;
  for (const auto& [name, kind] : ExperimentKinds()) names.push_back(name);
  const std::string kind_name = experiment.GetChoice("kind", "montecarlo", names);
  ExperimentContext ctx;
  ctx.cfg = &cfg;
  ctx.config_path = request.config_path;
  ctx.seed = static_cast<std::uint64_t>(experiment.GetInt("seed", 1, 0, 2147483647));
  ctx.runs = experiment.GetInt("runs", 100, 1, 100000000);
  if (request.runs) ctx.runs = *request.runs;
  ctx.runs_given = request.runs.has_value() || experiment.Has("runs");
  ctx.shard = request.shard;
  ctx.threads = EffectiveThreads(request.threads, experiment.GetInt("threads", 0, 0, 1024));
  ctx.progress = request.progress;
  experiment.Accept("output");  // also when --output overrides it
  std::string prefix = request.output_prefix.value_or("");
  if (!request.output_prefix) {
    if (!experiment.Has("output")) {
      experiment.AddError("output",
                          "missing; give the tables' prefix here or with --output PREFIX");
    }
    prefix = ResolveConfigPath(request.config_path, experiment.GetString("output", ""));
  }
  const ExperimentReference reference = ParseReference(experiment);
  const std::string report_path = request.report_path.value_or("");
  ctx.output_prefix = prefix;
  if (!report_path.empty() && kind_name != "montecarlo") {
    throw Error("--report: the HTML report is for experiment.kind: montecarlo; a " + kind_name +
                " table has PREFIX.md only");
  }
  // Before any run: the outputs are writable and none of them the config.
  for (const std::string& path : {prefix + ".csv", prefix + ".md", report_path}) {
    if (path.empty()) continue;
    CheckWritable(path);
    CheckNotAnInput(path, "the experiment's output", {request.config_path});
  }
  ExperimentKind kind;
  for (const auto& [name, k] : ExperimentKinds()) {
    if (name == kind_name) kind = k;
  }
  if (!kind) cfg.Finish();  // the unknown kind, with every other problem
  ExperimentOutcome out;
  out.table = kind(ctx);  // reads its sections and calls cfg.Finish()
  out.table.source = prefix + ".csv";
  EnsureParentFolder(prefix + ".csv");
  if (!report_path.empty()) EnsureParentFolder(report_path);
  out.markdown = WriteExperimentOutputs(out.table, reference, prefix, report_path);
  out.csv_path = prefix + ".csv";
  out.markdown_path = prefix + ".md";
  if (log) {
    *log << out.table.rows.size() << " runs written to " << out.csv_path << " and "
         << out.markdown_path << (report_path.empty() ? "" : " and " + report_path) << "\n";
  }
  return out;
}

ExperimentOutcome MergeCommand(const MergeRequest& request, std::ostream* log) {
  if (request.inputs.empty()) throw Error("merge: no table given; expected A.csv B.csv ...");
  ExperimentReference reference;
  if (request.config_path) {
    const ConfigNode cfg = ConfigNode::LoadFile(*request.config_path);
    reference = ParseReference(cfg.Section("experiment"));
    cfg.ThrowIfErrors();
  }
  std::vector<ExperimentTable> tables;
  for (const std::string& path : request.inputs) {
    tables.push_back(ParseExperimentCsv(ReadText(path), path));
  }
  ExperimentOutcome out;
  out.csv_path = request.output_prefix + ".csv";
  out.markdown_path = request.output_prefix + ".md";
  const std::string report_path = request.report_path.value_or("");
  for (const std::string& path : {out.csv_path, out.markdown_path, report_path}) {
    if (path.empty()) continue;
    CheckWritable(path);
    CheckNotAnInput(path, "the merged table", request.inputs);
  }
  out.table = MergeExperimentTables(tables);
  out.table.source = out.csv_path;
  EnsureParentFolder(out.csv_path);
  if (!report_path.empty()) EnsureParentFolder(report_path);
  out.markdown = WriteExperimentOutputs(out.table, reference, request.output_prefix, report_path);
  if (log) {
    *log << out.table.rows.size() << " runs of " << tables.size() << " tables written to "
         << out.csv_path << " and " << out.markdown_path << "\n";
  }
  return out;
}

}  // namespace pemcal
