// `pemcal experiment` and `pemcal merge`: studies of many calibrations
// (docs/experiments.md). An experiment is a kind (experiment.kind; today
// `montecarlo`) that turns a config into a table of runs, one row each; the
// table is PREFIX.csv, and PREFIX.md (and the HTML report) are computed from
// the table's text alone, so that shards merged give the bytes of one
// process. Each run's seed is RunSeed(experiment.seed, index), so no result
// depends on the thread count or the sharding.
#ifndef PEMCAL_APPS_PEMCAL_EXPERIMENT_H_
#define PEMCAL_APPS_PEMCAL_EXPERIMENT_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "framework/config.h"
#include "framework/model_plugin.h"

namespace pemcal {

/// The first columns of every experiment table, in this order.
inline constexpr const char* kExperimentColumns[] = {"index", "seed", "status", "exit_status"};

/// One run: its index (0-based), seed, status ("converged", "max_iterations",
/// ..., "error" for an Error, "internal_error"), exit status (as `pemcal
/// calibrate`'s) and the kind's fields as written (empty: not available).
struct ExperimentRow {
  long index = 0;
  std::uint64_t seed = 0;
  std::string status;
  int exit_status = 0;
  std::vector<std::string> fields;
};

/// A parsed PREFIX.csv: the kind's columns (after the four above) and the
/// rows sorted by index.
struct ExperimentTable {
  std::string source;  ///< the file (or "experiment") named in messages
  std::vector<std::string> columns;
  std::vector<ExperimentRow> rows;
};

/// The seed of run `index`: SplitMix64 of (SplitMix64(seed) + index), a
/// fixed bijective mixing, so neighbouring indices give unrelated streams.
std::uint64_t RunSeed(std::uint64_t seed, long index);
/// A field with 17 significant digits ("%.17g"): read back, the same bits.
std::string ExactNumber(double value);

/// `--shard I/N` (1-based): runs with index % N == I - 1.
struct Shard {
  int index = 1, count = 1;
  bool Contains(long run) const { return run % count == index - 1; }
};
/// "I/N" with 1 <= I <= N; an Error naming --shard otherwise.
Shard ParseShard(const std::string& text);

std::string ExperimentCsv(const ExperimentTable& table);
/// Throws Error naming `source` and the line when the text is not a pemcal
/// experiment table (header, field count, numbers, duplicate index).
ExperimentTable ParseExperimentCsv(const std::string& text, const std::string& source);
/// Rows of every table, sorted; the headers must be the same and the
/// indices disjoint (Errors name the files and the duplicate index).
ExperimentTable MergeExperimentTables(const std::vector<ExperimentTable>& tables);

/// A published table to print beside the measured RMSE
/// (experiment.reference: {source: TEXT, rmse: {BLOCK: value, ...}}).
struct ExperimentReference {
  std::string source;
  std::vector<std::pair<std::string, double>> rmse;  ///< block name, value
};
ExperimentReference ParseReference(const ConfigNode& experiment);

/// Per block of the table (columns NAME[i]..., NAME[i].se, NAME[i].truth),
/// over the runs whose fields are all present.
struct BlockStatistics {
  std::string block;
  int entries = 0;
  int runs = 0;           ///< runs with an estimate, a standard error and a truth
  int failures = 0;       ///< rows without an estimate
  double rmse = 0.0;      ///< sqrt of the mean over runs and entries of err^2
  double bound = 0.0;     ///< sqrt of the mean of se^2 (root-mean Fisher bound)
  double coverage = 0.0;  ///< share of |err| <= 1.96 se
  double nees = 0.0;      ///< mean over runs of sum_entries (err / se)^2; expect `entries`
  /// In a covariance's units (P.noise_covariance from P.noise_log_sd and
  /// P.noise_cholesky_offdiag): bound and coverage by the delta method.
  bool derived = false;
  std::vector<double> run_rms_error, run_rms_se;  ///< per run, for the report
};
std::vector<BlockStatistics> SummarizeExperiment(const ExperimentTable& table);
/// PREFIX.md: the per-block table, the reference table when given.
std::string ExperimentMarkdown(const ExperimentTable& table, const ExperimentReference& reference);
/// The HTML page of --report: the table and figures of error against bound.
std::string ExperimentReportHtml(const ExperimentTable& table,
                                 const ExperimentReference& reference);

/// Writes PREFIX.csv, PREFIX.md (and the report when report_path is not
/// empty), atomically, each only after all are made; returns the markdown.
std::string WriteExperimentOutputs(const ExperimentTable& table,
                                   const ExperimentReference& reference,
                                   const std::string& prefix,
                                   const std::string& report_path);

struct ExperimentRequest {
  std::string config_path;
  std::optional<int> runs;                   ///< overrides experiment.runs
  Shard shard;                               ///< --shard I/N
  std::optional<std::string> output_prefix;  ///< overrides experiment.output
  std::optional<int> threads;                ///< runs at once (0: one per core)
  std::optional<std::string> report_path;    ///< the HTML report; none when unset
  /// A progress line rewritten in place (a terminal); null: none.
  std::ostream* progress = nullptr;
};

struct ExperimentOutcome {
  ExperimentTable table;
  std::string csv_path, markdown_path, markdown;
};

/// What an experiment kind gets: the config (its sections still to be read
/// by the kind, then cfg.Finish()), the common settings, and the runs to do.
struct ExperimentContext {
  const ConfigNode* cfg = nullptr;
  std::string config_path;
  std::uint64_t seed = 1;
  long runs = 0;              ///< of the whole experiment
  bool runs_given = false;    ///< experiment.runs or --runs was given
  std::string output_prefix;  ///< PREFIX (a fleet writes PREFIX/<sensor>.yaml)
  Shard shard;
  int threads = 1;  ///< runs at once
  std::ostream* progress = nullptr;
  /// The indices of this shard, ascending.
  std::vector<long> Indices() const;
};
/// A kind: reads its sections, calls cfg->Finish(), runs ctx.Indices().
using ExperimentKind = std::function<ExperimentTable(const ExperimentContext& ctx)>;
/// The kinds by name (experiment.kind); a new kind is one entry.
const std::vector<std::pair<std::string, ExperimentKind>>& ExperimentKinds();
ExperimentTable RunMonteCarlo(const ExperimentContext& ctx);
/// A simulation's truth (Simulator::Run) in theta space, NaN where it is not
/// known: blocks the truth names as they are; P.noise_log_sd and
/// P.noise_cholesky_offdiag (framework/spd_parameters.h) from the truth's
/// P.noise_covariance.
Eigen::VectorXd TruthTheta(const ParameterLayout& layout, const std::vector<NamedValue>& truth);

/// Runs `run` for every index on `threads` threads; a run that throws
/// becomes a row with status "error" (Error) or "internal_error" and empty
/// fields (`field_count` of them). Rows come back in index order.
std::vector<ExperimentRow> RunInParallel(
    const std::vector<long>& indices,
    std::uint64_t seed,
    int threads,
    std::size_t field_count,
    const std::function<ExperimentRow(long, std::uint64_t)>& run,
    std::ostream* progress);

ExperimentOutcome ExperimentCommand(const ExperimentRequest& request, std::ostream* log);

/// `pemcal merge A.csv B.csv ... --output PREFIX`: the rows and summary of
/// one process. config_path: the experiment's config, for its
/// experiment.reference (the same table as the unsharded run prints).
struct MergeRequest {
  std::vector<std::string> inputs;
  std::string output_prefix;
  std::optional<std::string> config_path;
  std::optional<std::string> report_path;
};
ExperimentOutcome MergeCommand(const MergeRequest& request, std::ostream* log);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_EXPERIMENT_H_
