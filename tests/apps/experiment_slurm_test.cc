// The Slurm scripts of `pemcal experiment --slurm N` (experiment_slurm.h),
// without a cluster: their #SBATCH lines, bash's syntax check, and both
// scripts run by bash with stand-ins for sbatch and pemcal that record their
// arguments, in a folder whose name has a space and an apostrophe. The real
// cluster run is scripts/slurm_test.sh (ctest slurm_job_array). Also the
// program's --slurm: the sbatch command alone on stdout, the scripts running
// the program itself, and --shard refused with it.
#include "apps/pemcal/experiment_slurm.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ExperimentSlurmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = testing::MakeTempDir("slurm");
    dir_ = root_ + "/a study's folder";
    fs::create_directories(dir_);
    config_ = dir_ + "/study.yaml";
    std::ofstream(config_) << "experiment:\n  kind: montecarlo\n  runs: 16\n  output: tables/out\n";
    // Stand-ins: each writes its arguments, one a line, to its own file.
    for (const std::string name : {"pemcal", "sbatch"}) {
      const std::string path = dir_ + "/" + name;
      std::ofstream(path) << "#!/bin/bash\nprintf '%s\\n' \"$@\" >> \"$(dirname \"$0\")/" << name
                          << ".args\"\n";
      fs::permissions(path, fs::perms::owner_all);
    }
  }
  void TearDown() override { fs::remove_all(root_); }

  SlurmRequest Request() const {
    SlurmRequest r;
    r.config_path = config_;
    r.shards = 4;
    r.output_prefix = dir_ + "/out 100%";
    r.pemcal_binary = dir_ + "/pemcal";
    return r;
  }
  // Runs `script` as task `task` of array job 77 with 3 CPUs per task.
  int RunTask(const std::string& script, int task) const {
    const std::string cmd = "cd '" + root_ + "' && env PATH=" + ShellQuote(dir_) +
                            ":/usr/bin:/bin SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                            " SLURM_ARRAY_JOB_ID=77 SLURM_CPUS_PER_TASK=3 bash " +
                            ShellQuote(script) + " >/dev/null 2>&1";
    return std::system(cmd.c_str());
  }

  std::string root_, dir_, config_;
};

TEST_F(ExperimentSlurmTest, DirectivesAndBashSyntax) {
  SlurmRequest r = Request();
  r.options.cpus_per_task = 2;
  r.options.partition = "short";
  r.options.time_limit = "2-00:00:00";
  const SlurmScripts s = WriteSlurmScripts(r);
  EXPECT_EQ(s.array_path, dir_ + "/out 100%.slurm.sh");
  EXPECT_EQ(s.merge_path, dir_ + "/out 100%.merge.slurm.sh");
  EXPECT_EQ(s.sbatch_command, "sbatch " + ShellQuote(s.array_path));
  EXPECT_EQ(Read(s.array_path), s.array_text);
  EXPECT_EQ(Read(s.merge_path), s.merge_text);
  EXPECT_NE((fs::status(s.array_path).permissions() & fs::perms::owner_exec), fs::perms::none);
  for (const std::string line : {"#SBATCH --array=1-4\n",
                                 "#SBATCH --cpus-per-task=2\n",
                                 "#SBATCH --partition=short\n",
                                 "#SBATCH --time=2-00:00:00\n",
                                 "set -euo pipefail\n"}) {
    EXPECT_NE(s.array_text.find(line), std::string::npos) << line;
  }
  // sbatch reads "..." as one word; %% is a literal % in its file names.
  EXPECT_NE(s.array_text.find("#SBATCH --output=\"" + dir_ + "/out 100%%.shard-%a-of-4.log\"\n"),
            std::string::npos);
  EXPECT_NE(s.merge_text.find("#SBATCH --output=\"" + dir_ + "/out 100%%.merge.log\"\n"),
            std::string::npos);
  EXPECT_NE(s.merge_text.find("#SBATCH --partition=short\n"), std::string::npos);
  EXPECT_EQ(s.merge_text.find("--array"), std::string::npos);
  for (const std::string& path : {s.array_path, s.merge_path}) {
    EXPECT_EQ(std::system(("bash -n " + ShellQuote(path)).c_str()), 0) << path;
  }
}

TEST_F(ExperimentSlurmTest, TasksRunTheirShardAndTaskOneSubmitsTheMerge) {
  SlurmRequest r = Request();
  r.runs = 12;
  const SlurmScripts s = WriteSlurmScripts(r);
  const std::string prefix = dir_ + "/out 100%";
  ASSERT_EQ(RunTask(s.array_path, 2), 0);
  EXPECT_EQ(Read(dir_ + "/pemcal.args"),
            "experiment\n" + config_ + "\n--runs\n12\n--shard\n2/4\n" + "--output\n" + prefix +
                ".shard-2-of-4\n--threads\n3\n");
  EXPECT_FALSE(fs::exists(dir_ + "/sbatch.args"));  // only task 1 submits
  ASSERT_EQ(RunTask(s.array_path, 1), 0);
  EXPECT_EQ(Read(dir_ + "/sbatch.args"),
            "--dependency=afterok:77\n--kill-on-invalid-dep=yes\n" + s.merge_path + "\n");
  fs::remove(dir_ + "/pemcal.args");
  ASSERT_EQ(RunTask(s.merge_path, 1), 0);
  std::string expected = "merge\n";
  for (int i = 1; i <= 4; ++i) expected += prefix + ".shard-" + std::to_string(i) + "-of-4.csv\n";
  expected += "--config\n" + config_ + "\n--output\n" + prefix + "\n";
  EXPECT_EQ(Read(dir_ + "/pemcal.args"), expected);
}

TEST_F(ExperimentSlurmTest, PrefixFromTheConfigAndRelativePathsMadeAbsolute) {
  SlurmRequest r = Request();
  r.output_prefix.reset();
  r.report_path = "report.html";
  const SlurmScripts s = MakeSlurmScripts(r);
  EXPECT_EQ(s.array_path, dir_ + "/tables/out.slurm.sh");
  EXPECT_NE(
      s.merge_text.find("--report " + ShellQuote((fs::current_path() / "report.html").string())),
      std::string::npos);
}

TEST_F(ExperimentSlurmTest, RefusalsNameTheOption) {
  auto message = [&](SlurmRequest r) -> std::string {
    try {
      MakeSlurmScripts(r);
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  };
  SlurmRequest r = Request();
  r.shards = 0;
  EXPECT_NE(message(r).find("--slurm"), std::string::npos);
  r = Request();
  r.shards = 17;
  EXPECT_NE(message(r).find("17 shards for 16 runs"), std::string::npos);
  r.runs = 20;
  EXPECT_EQ(message(r), "(no error)");
  r = Request();
  r.options.cpus_per_task = 0;
  EXPECT_NE(message(r).find("--threads"), std::string::npos);
  r = Request();
  r.options.partition = "a b";
  EXPECT_NE(message(r).find("--slurm-partition"), std::string::npos);
  r = Request();
  r.options.time_limit = "1 hour";
  EXPECT_NE(message(r).find("--slurm-time"), std::string::npos);
  r = Request();
  r.output_prefix = dir_ + "/say \"hi\"";
  EXPECT_NE(message(r).find("--output"), std::string::npos);
  r = Request();
  r.config_path = dir_ + "/missing.yaml";
  EXPECT_NE(message(r).find("missing.yaml"), std::string::npos);
  r = Request();
  r.pemcal_binary = dir_ + "/no-such-program";
  EXPECT_NE(message(r).find("no-such-program"), std::string::npos);
}

TEST_F(ExperimentSlurmTest, TheProgramWritesTheScriptsAndPrintsTheSbatchCommand) {
  const char* env = std::getenv("PEMCAL_BINARY");
  const std::string bin = fs::absolute(env ? env : "build/pemcal").string();
  auto run = [&](const std::string& args) {
    const std::string cmd = ShellQuote(bin) + " experiment " + ShellQuote(config_) + " " + args +
                            " >" + ShellQuote(dir_ + "/out.txt") + " 2>" +
                            ShellQuote(dir_ + "/err.txt") + " </dev/null";
    const int raw = std::system(cmd.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  };
  const std::string prefix = dir_ + "/s";
  ASSERT_EQ(run("--slurm 2 --threads 4 --slurm-time 30 --output " + ShellQuote(prefix)), 0)
      << Read(dir_ + "/err.txt");
  EXPECT_EQ(Read(dir_ + "/out.txt"), "sbatch " + ShellQuote(prefix + ".slurm.sh") + "\n");
  const std::string script = Read(prefix + ".slurm.sh");
  EXPECT_NE(script.find("pemcal=" + ShellQuote(fs::canonical(bin).string()) + "\n"),
            std::string::npos)
      << script;
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=4\n#SBATCH --ntasks=1\n#SBATCH --time=30\n"),
            std::string::npos)
      << script;
  EXPECT_FALSE(fs::exists(prefix + ".csv"));  // nothing run
  EXPECT_EQ(run("--slurm 2 --shard 1/2 --output " + ShellQuote(prefix)), 2);
  EXPECT_NE(Read(dir_ + "/err.txt").find("--shard: not with --slurm"), std::string::npos);
  EXPECT_EQ(run("--slurm 2 --threads 0 --output " + ShellQuote(prefix)), 2);
  EXPECT_NE(Read(dir_ + "/err.txt").find("--threads"), std::string::npos);
}

}  // namespace
}  // namespace pemcal
