// The Slurm scripts of `pemcal experiment --slurm N` (experiment_slurm.h).
#include "apps/pemcal/experiment_slurm.h"

#include <cctype>
#include <filesystem>
#include <string>
#include <system_error>

#include "apps/pemcal/commands.h"
#include "framework/atomic_file.h"
#include "framework/config.h"
#include "framework/error.h"

namespace pemcal {

namespace fs = std::filesystem;

namespace {

// `path` absolute and without . or .. (symbolic links kept: the cluster's
// nodes may see the same folder through another link).
std::string Absolute(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::absolute(fs::path(path), ec);
  if (ec) throw Error(path + ": cannot make the path absolute: " + ec.message());
  return p.lexically_normal().string();
}

// A #SBATCH line's value in double quotes: sbatch reads "..." as one word,
// with no escape for a double quote or backslash, and expands %-patterns of
// file names (%% is a literal %): the prefix's % doubled, then `pattern`.
std::string SbatchFileName(const std::string& prefix, const std::string& pattern) {
  if (prefix.find_first_of("\"\\\n\r") != std::string::npos) {
    throw Error("--output: '" + prefix + "' has a double quote, backslash or line break, which " +
                "a #SBATCH line cannot hold; choose another output prefix");
  }
  std::string out = "\"";
  for (char c : prefix) out += c == '%' ? std::string("%%") : std::string(1, c);
  return out + pattern + "\"";
}

// A job name from the prefix's file name: letters, digits, '.', '_', '-'.
std::string JobName(const std::string& prefix) {
  std::string name = "pemcal-";
  for (char c : fs::path(prefix).filename().string()) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-';
    name += plain ? c : '_';
  }
  return name;
}

void CheckRequest(const SlurmRequest& r) {
  if (r.shards < 1) throw Error("--slurm: the number of shards must be at least 1");
  if (r.options.cpus_per_task < 1) {
    throw Error("--threads: with --slurm it is each task's --cpus-per-task (at least 1; " +
                std::to_string(r.options.cpus_per_task) + " given)");
  }
  for (char c : r.options.partition) {
    const bool ok =
        std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ',';
    if (!ok)
      throw Error("--slurm-partition: '" + r.options.partition + "' is not a partition name");
  }
  const std::string& t = r.options.time_limit;
  if (t.empty() || t.find_first_not_of("0123456789:-") != std::string::npos) {
    throw Error("--slurm-time: '" + t +
                "' is not a Slurm time limit (e.g. 30, 01:00:00, 2-00:00:00)");
  }
  std::error_code ec;
  if (r.pemcal_binary.empty() || !fs::is_regular_file(r.pemcal_binary, ec)) {
    throw Error(r.pemcal_binary + ": no such program (the pemcal the jobs are to run)");
  }
}

// The prefix (--output, else experiment.output) and the run count (--runs,
// else experiment.runs, as `pemcal experiment` reads them); refuses more
// shards than runs.
std::string PrefixAndRuns(const SlurmRequest& r) {
  std::error_code ec;
  if (!fs::is_regular_file(r.config_path, ec)) {
    throw Error(r.config_path + ": no such experiment configuration");
  }
  const ConfigNode cfg = ConfigNode::LoadFile(r.config_path);
  const ConfigNode experiment = cfg.Section("experiment");
  const int runs = r.runs ? *r.runs : experiment.GetInt("runs", 100, 1, 100000000);
  std::string prefix = r.output_prefix.value_or("");
  if (!r.output_prefix) {
    if (!experiment.Has("output")) {
      experiment.AddError("output",
                          "missing; give the tables' prefix here or with --output PREFIX");
    }
    prefix = ResolveConfigPath(r.config_path, experiment.GetString("output", ""));
  }
  cfg.ThrowIfErrors();
  if (r.shards > runs) {
    throw Error("--slurm: " + std::to_string(r.shards) + " shards for " + std::to_string(runs) +
                " runs (" + (r.runs ? "--runs" : experiment.Where("runs")) +
                "); give at most one shard per run");
  }
  return prefix;
}

// The #SBATCH lines both scripts share.
std::string CommonDirectives(const SlurmRequest& r) {
  std::string out = "#SBATCH --ntasks=1\n#SBATCH --time=" + r.options.time_limit + "\n";
  if (!r.options.partition.empty()) out += "#SBATCH --partition=" + r.options.partition + "\n";
  return out;
}

std::string ArrayScript(const SlurmRequest& r,
                        const std::string& prefix,
                        const std::string& merge_path) {
  const std::string n = std::to_string(r.shards);
  const std::string cpus = std::to_string(r.options.cpus_per_task);
  std::string s =
      "#!/bin/bash\n"
      "# A Monte Carlo study in " +
      n +
      " shards on Slurm, written by\n"
      "#   pemcal experiment CONFIG --slurm " +
      n +
      "\n"
      "# Submit it once: sbatch " +
      ShellQuote(prefix + ".slurm.sh") +
      "\n"
      "# Task I of this job array runs shard I/" +
      n + " (the runs whose index % " + n +
      " is I - 1)\n"
      "# and writes $prefix.shard-I-of-" +
      n +
      ".csv and .md. Task 1 first submits the merge\n"
      "# job, $merge_script, with --dependency=afterok on this array: it starts\n"
      "# when every task has succeeded, is cancelled if one fails, and writes\n"
      "# $prefix.csv and $prefix.md, the rows and summary one process gives.\n"
      "# Where jobs may not submit jobs, run the merge once the array is done:\n"
      "#   sbatch " +
      ShellQuote(merge_path) +
      "\n"
      "#SBATCH --job-name=" +
      JobName(prefix) +
      "\n"
      "#SBATCH --array=1-" +
      n +
      "\n"
      "#SBATCH --cpus-per-task=" +
      cpus + "\n" + CommonDirectives(r) +
      "#SBATCH --output=" + SbatchFileName(prefix, ".shard-%a-of-" + n + ".log") +
      "\n"
      "set -euo pipefail\n"
      "pemcal=" +
      ShellQuote(r.pemcal_binary) +
      "\n"
      "config=" +
      ShellQuote(Absolute(r.config_path)) +
      "\n"
      "prefix=" +
      ShellQuote(prefix) +
      "\n"
      "merge_script=" +
      ShellQuote(merge_path) +
      "\n"
      "shards=" +
      n +
      "\n"
      "task=\"$SLURM_ARRAY_TASK_ID\"\n"
      "# Once per submission: not again if Slurm requeues task 1.\n"
      "if [ \"$task\" -eq 1 ] && [ \"${SLURM_RESTART_COUNT:-0}\" -eq 0 ]; then\n"
      "  sbatch --dependency=\"afterok:$SLURM_ARRAY_JOB_ID\" --kill-on-invalid-dep=yes "
      "\"$merge_script\"\n"
      "fi\n"
      "\"$pemcal\" experiment \"$config\"" +
      (r.runs ? " --runs " + std::to_string(*r.runs) : std::string()) +
      " --shard \"$task/$shards\" \\\n"
      "  --output \"$prefix.shard-$task-of-$shards\" --threads \"${SLURM_CPUS_PER_TASK:-" +
      cpus + "}\"\n";
  return s;
}

std::string MergeScript(const SlurmRequest& r,
                        const std::string& prefix,
                        const std::string& array_path) {
  const std::string n = std::to_string(r.shards);
  return "#!/bin/bash\n"
         "# The merge job of " +
         ShellQuote(array_path) +
         "\n"
         "# (its task 1 submits this script, to start when every shard has succeeded):\n"
         "# $prefix.csv and $prefix.md from the " +
         n +
         " shards' CSVs.\n"
         "#SBATCH --job-name=" +
         JobName(prefix) +
         "-merge\n"
         "#SBATCH --cpus-per-task=1\n" +
         CommonDirectives(r) + "#SBATCH --output=" + SbatchFileName(prefix, ".merge.log") +
         "\n"
         "set -euo pipefail\n"
         "pemcal=" +
         ShellQuote(r.pemcal_binary) +
         "\n"
         "prefix=" +
         ShellQuote(prefix) +
         "\n"
         "shards=" +
         n +
         "\n"
         "csvs=()\n"
         "for ((i = 1; i <= shards; i++)); do csvs+=(\"$prefix.shard-$i-of-$shards.csv\"); done\n"
         "# --config: its experiment.reference, printed beside the measured table.\n"
         "\"$pemcal\" merge \"${csvs[@]}\" --config " +
         ShellQuote(Absolute(r.config_path)) + " --output \"$prefix\"" +
         (r.report_path ? " --report " + ShellQuote(Absolute(*r.report_path)) : std::string()) +
         "\n";
}

}  // namespace

std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

SlurmScripts MakeSlurmScripts(const SlurmRequest& request) {
  CheckRequest(request);
  const std::string prefix = Absolute(PrefixAndRuns(request));
  SlurmRequest r = request;
  r.pemcal_binary = Absolute(request.pemcal_binary);
  SlurmScripts out;
  out.array_path = prefix + ".slurm.sh";
  out.merge_path = prefix + ".merge.slurm.sh";
  out.array_text = ArrayScript(r, prefix, out.merge_path);
  out.merge_text = MergeScript(r, prefix, out.array_path);
  out.sbatch_command = "sbatch " + ShellQuote(out.array_path);
  return out;
}

SlurmScripts WriteSlurmScripts(const SlurmRequest& request) {
  SlurmScripts out = MakeSlurmScripts(request);
  CheckWritable(out.array_path);
  WriteFileAtomically(out.merge_path, out.merge_text);
  WriteFileAtomically(out.array_path, out.array_text);
  for (const std::string& path : {out.merge_path, out.array_path}) {
    std::error_code ec;
    fs::permissions(path,
                    fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add,
                    ec);
    if (ec) throw Error(path + ": cannot make it executable: " + ec.message());
  }
  return out;
}

std::string RunningProgramPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec || !self.is_absolute()) {
    throw Error("/proc/self/exe: cannot tell the running program's path (" + ec.message() +
                "), which the Slurm scripts run");
  }
  return self.string();
}

}  // namespace pemcal
