#include "apps/pemcal/experiment_cli.h"

#include <unistd.h>

#include <iostream>

namespace pemcal {

ExperimentCli::ExperimentCli(CLI::App* app) {
  experiment_ = app->add_subcommand(
      "experiment",
      "Run a study of many calibrations (experiment.kind: montecarlo, fleet or compare); writes "
      "PREFIX.csv "
      "(one row per run) and PREFIX.md (per-block RMSE, Fisher bound, coverage, NEES)");
  experiment_
      ->add_option("config",
                   request_.config_path,
                   "experiment YAML (model, optimizer, simulation, experiment)")
      ->required();
  runs_opt_ = experiment_->add_option("--runs", runs_, "number of runs (overrides experiment.runs)")
                  ->check(CLI::Range(1, 100000000));
  experiment_->add_option("--shard",
                          shard_,
                          "I/N: run only the runs with index % N == I - 1 (1 <= I <= N); merge "
                          "the shards' tables with `pemcal merge`");
  experiment_->add_option(
      "--output", output_, "PREFIX of PREFIX.csv and PREFIX.md (overrides experiment.output)");
  threads_opt_ =
      experiment_
          ->add_option(
              "--threads",
              threads_,
              "runs at once, one thread each (overrides experiment.threads; 0: one per core); the "
              "tables are the same for any")
          ->check(CLI::Range(0, 1024));
  experiment_->add_option("--report", report_, "also write an HTML page with the figures");
  slurm_.AddTo(experiment_);
  experiment_->footer(
      "Run i simulates with the seed SplitMix64(SplitMix64(experiment.seed) + i), so the rows\n"
      "do not depend on --threads or --shard. A run that fails is a row with its status and\n"
      "exit status and empty fields. Exit status: 0 when the tables are written (whatever the\n"
      "runs' statuses), 2 for bad input. See docs/experiments.md.\n");

  merge_ = app->add_subcommand(
      "merge",
      "Merge the PREFIX.csv tables of an experiment's shards into the table and summary "
      "of one process");
  merge_->add_option("tables", merge_request_.inputs, "PREFIX.csv of every shard")->required();
  merge_
      ->add_option(
          "--output", merge_request_.output_prefix, "PREFIX of the merged PREFIX.csv and PREFIX.md")
      ->required();
  merge_->add_option("--config",
                     merge_config_,
                     "the experiment's YAML, for its experiment.reference table in PREFIX.md");
  merge_->add_option("--report", merge_report_, "also write an HTML page with the figures");
  merge_->footer(
      "The tables must have the same header and disjoint run indices; the rows are sorted by\n"
      "index, and PREFIX.md is computed from them as `pemcal experiment` computes it.\n");
}

bool ExperimentCli::parsed() const { return experiment_->parsed() || merge_->parsed(); }

int ExperimentCli::Run() {
  if (experiment_->parsed()) {
    if (runs_opt_->count() > 0) request_.runs = runs_;
    if (threads_opt_->count() > 0) request_.threads = threads_;
    if (!shard_.empty()) request_.shard = ParseShard(shard_);
    if (!output_.empty()) request_.output_prefix = output_;
    if (!report_.empty()) request_.report_path = report_;
    if (slurm_.requested()) return slurm_.Run(request_, shard_, &std::cout, &std::cerr);
    // The progress line only where someone watches it.
    if (isatty(STDERR_FILENO)) request_.progress = &std::cerr;
    ExperimentCommand(request_, &std::cerr);
    return 0;
  }
  if (!merge_config_.empty()) merge_request_.config_path = merge_config_;
  if (!merge_report_.empty()) merge_request_.report_path = merge_report_;
  MergeCommand(merge_request_, &std::cerr);
  return 0;
}

}  // namespace pemcal
