// The command-line options of `pemcal experiment CONFIG --slurm N`
// (apps/pemcal/experiment_slurm.h), added to the experiment subcommand by
// apps/pemcal/experiment_cli.cc. Header only: it is compiled with the
// command line, which links CLI11.
#ifndef PEMCAL_APPS_PEMCAL_EXPERIMENT_SLURM_CLI_H_
#define PEMCAL_APPS_PEMCAL_EXPERIMENT_SLURM_CLI_H_

#include <CLI/CLI.hpp>
#include <ostream>
#include <string>

#include "apps/pemcal/experiment.h"
#include "apps/pemcal/experiment_slurm.h"
#include "framework/error.h"

namespace pemcal {

struct SlurmCli {
  int shards = 0;
  SlurmOptions options;
  CLI::Option* slurm = nullptr;

  void AddTo(CLI::App* experiment) {
    slurm = experiment
                ->add_option("--slurm",
                             shards,
                             "write PREFIX.slurm.sh, a Slurm job array of N shards whose task 1 "
                             "submits PREFIX.merge.slurm.sh (the merge, after every shard), print "
                             "the one sbatch command that submits them, and run nothing; "
                             "--threads is then each task's CPUs (default 1)")
                ->check(CLI::Range(1, 1000000));
    experiment->add_option("--slurm-partition",
                           options.partition,
                           "with --slurm: the partition of both jobs (default: the cluster's)");
    experiment->add_option("--slurm-time",
                           options.time_limit,
                           "with --slurm: the time limit of each task and of the merge "
                           "(default 01:00:00)");
  }
  bool requested() const { return slurm != nullptr && slurm->count() > 0; }

  /// Writes the scripts for `request` (its runs, threads, output prefix and
  /// report); the sbatch command on `out`, what was written on `log`.
  int Run(const ExperimentRequest& request,
          const std::string& shard,
          std::ostream* out,
          std::ostream* log) const {
    if (!shard.empty()) throw Error("--shard: not with --slurm, whose tasks each run one shard");
    SlurmRequest r;
    r.config_path = request.config_path;
    r.shards = shards;
    r.output_prefix = request.output_prefix;
    r.pemcal_binary = RunningProgramPath();
    r.runs = request.runs;
    r.report_path = request.report_path;
    r.options = options;
    if (request.threads) r.options.cpus_per_task = *request.threads;
    const SlurmScripts s = WriteSlurmScripts(r);
    *log << "wrote " << s.array_path << " (a job array of " << shards << " shards) and "
         << s.merge_path << " (their merge); submit both with:\n";
    *out << s.sbatch_command << "\n";
    return 0;
  }
};

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_EXPERIMENT_SLURM_CLI_H_
