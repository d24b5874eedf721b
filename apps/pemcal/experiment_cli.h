// The command-line binding of `pemcal experiment` and `pemcal merge`
// (apps/pemcal/experiment.h), kept apart from main.cc's other commands.
#ifndef PEMCAL_APPS_PEMCAL_EXPERIMENT_CLI_H_
#define PEMCAL_APPS_PEMCAL_EXPERIMENT_CLI_H_

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "apps/pemcal/experiment.h"
#include "apps/pemcal/experiment_slurm_cli.h"

namespace pemcal {

class ExperimentCli {
 public:
  /// Adds the two subcommands to `app`.
  explicit ExperimentCli(CLI::App* app);
  bool parsed() const;
  /// Runs the parsed one; returns the exit status (throws Error on bad input).
  int Run();

 private:
  CLI::App* experiment_ = nullptr;
  CLI::App* merge_ = nullptr;
  ExperimentRequest request_;
  std::string shard_, output_, report_;
  int runs_ = 0, threads_ = 0;
  CLI::Option* runs_opt_ = nullptr;
  CLI::Option* threads_opt_ = nullptr;
  MergeRequest merge_request_;
  std::string merge_config_, merge_report_;
  SlurmCli slurm_;  // --slurm N and its options (experiment_slurm_cli.h)
};

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_EXPERIMENT_CLI_H_
