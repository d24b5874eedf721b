// `pemcal experiment CONFIG --slurm N`: the Slurm batch scripts that run a
// Monte Carlo study as N shards on a cluster and merge them, submitted with
// one `sbatch` (docs/experiments.md, "Slurm"). Nothing is run or submitted
// here: the scripts are written and the command that submits them returned.
//
// PREFIX.slurm.sh is a job array of N tasks; task I runs
//   pemcal experiment CONFIG --shard I/N --output PREFIX.shard-I-of-N
//       --threads $SLURM_CPUS_PER_TASK
// and task 1 first submits PREFIX.merge.slurm.sh with
// --dependency=afterok:$SLURM_ARRAY_JOB_ID (it starts once every task has
// succeeded, and is cancelled if one fails), which runs
//   pemcal merge PREFIX.shard-1-of-N.csv ... --output PREFIX
// so that PREFIX.csv and PREFIX.md are those one process would write.
#ifndef PEMCAL_APPS_PEMCAL_EXPERIMENT_SLURM_H_
#define PEMCAL_APPS_PEMCAL_EXPERIMENT_SLURM_H_

#include <optional>
#include <string>

namespace pemcal {

struct SlurmOptions {
  /// --cpus-per-task of each array task, passed on as its --threads.
  int cpus_per_task = 1;
  /// --partition of both jobs; empty: the cluster's default partition.
  std::string partition;
  /// --time of each array task and of the merge job ([D-]HH:MM:SS or MM).
  std::string time_limit = "01:00:00";
};

struct SlurmRequest {
  std::string config_path;  ///< the experiment YAML
  int shards = 0;           ///< N: array tasks 1..N (at most the runs)
  /// PREFIX: the merged PREFIX.csv and PREFIX.md; unset: experiment.output
  /// (relative to the config's folder).
  std::optional<std::string> output_prefix;
  std::string pemcal_binary;               ///< the program the jobs run
  std::optional<int> runs;                 ///< passed on as each task's --runs
  std::optional<std::string> report_path;  ///< passed on as the merge's --report
  SlurmOptions options;
};

struct SlurmScripts {
  std::string array_path;  ///< PREFIX.slurm.sh (absolute)
  std::string merge_path;  ///< PREFIX.merge.slurm.sh (absolute)
  std::string array_text, merge_text;
  std::string sbatch_command;  ///< the one command that submits everything
};

/// The scripts' paths and texts, every path in them absolute and quoted for
/// bash. Reads experiment.output and experiment.runs of the config (the
/// rest is read by the tasks). Throws Error naming the option (--slurm,
/// --output, --threads, --slurm-partition, --slurm-time), the key or the
/// file (config, program) at fault.
SlurmScripts MakeSlurmScripts(const SlurmRequest& request);

/// MakeSlurmScripts, then both files written (atomically, executable).
SlurmScripts WriteSlurmScripts(const SlurmRequest& request);

/// `text` as one bash word: single-quoted, each ' written '\''.
std::string ShellQuote(const std::string& text);

/// The absolute path of the running program (/proc/self/exe); throws Error
/// if the system does not tell it.
std::string RunningProgramPath();

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_EXPERIMENT_SLURM_H_
