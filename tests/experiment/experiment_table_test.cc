// The experiment table: its summary checked against numbers computed by
// hand from a tiny hand-written CSV, and `pemcal merge`'s refusals, each
// naming the file (through the library and the command line).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "apps/pemcal/experiment.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// Two runs and a failed one. Block a.b: run 0 err (0.1, -0.3), se (0.1, 0.2);
// run 1 err (-0.05, 0.25), se (0.05, 0.1). Block s (a 2x2 covariance):
// run 0 estimates log diag L = (0, 0), L(1,0) = 0.5 with se (0.1, 0.1, 0.2)
// against the truth Sigma = I; run 1 has no truth for s.
constexpr const char* kHeader =
    "index,seed,status,exit_status,a.b[0],a.b[0].se,a.b[0].truth,a.b[1],a.b[1].se,a.b[1].truth,"
    "s.noise_log_sd[0],s.noise_log_sd[0].se,s.noise_log_sd[0].truth,"
    "s.noise_log_sd[1],s.noise_log_sd[1].se,s.noise_log_sd[1].truth,"
    "s.noise_cholesky_offdiag[0],s.noise_cholesky_offdiag[0].se,s.noise_cholesky_offdiag[0]."
    "truth\n";
constexpr const char* kRows =
    "2,33,max_iterations,4,,,,,,,,,,,,,,,\n"
    "0,11,converged,0,1.1,0.1,1.0,2.0,0.2,2.3,0,0.1,0,0,0.1,0,0.5,0.2,0\n"
    "1,22,converged,0,0.95,0.05,1.0,2.1,0.1,1.85,0,0.1,,0,0.1,,0.5,0.2,\n";

TEST(ExperimentTable, SummaryMatchesNumbersComputedByHand) {
  const ExperimentTable t = ParseExperimentCsv(std::string(kHeader) + kRows, "hand.csv");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0].index, 0);  // sorted
  const std::vector<BlockStatistics> s = SummarizeExperiment(t);
  ASSERT_EQ(s.size(), 4u);  // a.b, the two s blocks, s.noise_covariance
  const BlockStatistics& ab = s[0];
  EXPECT_EQ(ab.block, "a.b");
  EXPECT_EQ(ab.runs, 2);
  EXPECT_EQ(ab.failures, 1);
  // RMSE = sqrt((0.01 + 0.09 + 0.0025 + 0.0625) / 4); bound = sqrt((0.01 +
  // 0.04 + 0.0025 + 0.01) / 4) = 0.125; |err| <= 1.96 se for 3 of 4
  // (0.25 > 0.196); NEES = mean(1 + 2.25, 1 + 6.25) = 5.25. Tolerances: the
  // rounding of a few sums of doubles.
  EXPECT_NEAR(ab.rmse, std::sqrt(0.165 / 4), 1e-15);
  EXPECT_NEAR(ab.bound, 0.125, 1e-15);
  EXPECT_DOUBLE_EQ(ab.coverage, 0.75);
  EXPECT_NEAR(ab.nees, 5.25, 1e-12);
  EXPECT_EQ(s[1].block, "s.noise_log_sd");
  EXPECT_EQ(s[1].runs, 1);  // run 1 has no truth
  // L = [1 0; 0.5 1], Sigma_hat = [1 0.5; 0.5 1.25], err = [0 0.5; 0.5 0.25]:
  // RMSE = sqrt(0.5625 / 4) = 0.375. Delta method: dSigma/dl0 = [2 .5; .5 0],
  // dSigma/dl1 = [0 0; 0 2], dSigma/do = [0 1; 1 1], so var = [0.04 0.0425;
  // 0.0425 0.08], bound = sqrt(0.205 / 4); covered: 0 and 0.25 (not 0.5).
  const BlockStatistics& cov = s[3];
  EXPECT_EQ(cov.block, "s.noise_covariance");
  EXPECT_TRUE(cov.derived);
  EXPECT_EQ(cov.runs, 1);
  EXPECT_EQ(cov.entries, 4);
  EXPECT_NEAR(cov.rmse, 0.375, 1e-15);
  EXPECT_NEAR(cov.bound, std::sqrt(0.205 / 4), 1e-15);
  EXPECT_DOUBLE_EQ(cov.coverage, 0.5);
  const std::string md = ExperimentMarkdown(t, {"by hand", {{"a.b", 0.2}, {"x.y", 1.0}}});
  EXPECT_NE(md.find("| a.b | 2 | 2 | 0.2031 | 0.125 | 1.625 | 0.75 | 5.25 (2) | 1 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| a.b | 0.2 | 0.2031 | 0.125 | 1.016 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| x.y | 1 | not in this table |"), std::string::npos) << md;
  // Written back, the rows are the text they were (sorted).
  const std::string csv = ExperimentCsv(t);
  EXPECT_EQ(csv.substr(csv.find('\n') + 1, 4), "0,11");
  EXPECT_EQ(ParseExperimentCsv(csv, "again").rows[2].fields, t.rows[2].fields);
}

TEST(ExperimentTable, ExactNumbersReadBackToTheSameBits) {
  for (double v : {0.1, 1.0 / 3.0, -2.718281828459045e-300, 6.02214076e23}) {
    EXPECT_EQ(std::strtod(ExactNumber(v).c_str(), nullptr), v) << ExactNumber(v);
  }
}

TEST(ExperimentTable, ShardArgument) {
  const Shard s = ParseShard("3/8");
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 8);
  EXPECT_TRUE(s.Contains(2));
  EXPECT_TRUE(s.Contains(10));
  EXPECT_FALSE(s.Contains(3));
  for (const char* bad : {"0/2", "3/2", "1", "1/0", "a/b", "1/2x"}) {
    EXPECT_THROW(ParseShard(bad), Error) << bad;
  }
}

class MergeTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("merge"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ + "/" + name) << text;
    return dir_ + "/" + name;
  }
  std::string MergeError(const std::vector<std::string>& inputs) {
    MergeRequest r;
    r.inputs = inputs;
    r.output_prefix = dir_ + "/merged";
    try {
      MergeCommand(r, nullptr);
    } catch (const Error& e) {
      EXPECT_FALSE(std::filesystem::exists(dir_ + "/merged.csv"));
      return e.what();
    }
    return "no error";
  }
  std::string dir_;
};

TEST_F(MergeTest, DuplicateIndexNamesBothFilesAndTheIndex) {
  const std::string a = Write("a.csv", std::string(kHeader) + kRows);
  const std::string b = Write("b.csv",
                              std::string(kHeader) +
                                  "5,1,converged,0,1,1,1,1,1,1,0,1,0,0,1,0,0,1,0\n"
                                  "1,22,converged,0,1,1,1,1,1,1,0,1,0,0,1,0,0,1,0\n");
  const std::string what = MergeError({a, b});
  EXPECT_NE(what.find(b + ": run index 1 is also in " + a), std::string::npos) << what;
  // Within one file too, with both lines.
  const std::string c = Write(
      "c.csv", std::string(kHeader) + kRows + "1,22,converged,0" + std::string(15, ',') + "\n");
  EXPECT_NE(MergeError({c}).find(c + ":5: run index 1 is also on line 4"), std::string::npos)
      << MergeError({c});
}

TEST_F(MergeTest, DifferentHeadersNameTheFile) {
  const std::string a = Write("a.csv", std::string(kHeader) + kRows);
  std::string other = kHeader;
  other.replace(other.find("a.b[1]"), 6, "a.c[1]");
  const std::string b = Write("b.csv", other);
  const std::string what = MergeError({a, b});
  EXPECT_NE(
      what.find(b + ": its header differs from " + a + "'s (column 8: 'a.c[1]' against 'a.b[1]')"),
      std::string::npos)
      << what;
}

TEST_F(MergeTest, AFileThatIsNotAnExperimentTableIsNamed) {
  const std::string a = Write("a.csv", std::string(kHeader) + kRows);
  const std::string log = Write("log.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,9.81,0,0,0\n");
  EXPECT_NE(MergeError({a, log}).find(log + ": not a pemcal experiment table"), std::string::npos);
  const std::string ragged = Write("ragged.csv", std::string(kHeader) + "0,1,converged,0,1\n");
  EXPECT_NE(MergeError({ragged}).find(ragged + ":2: 5 fields; the header has 19"),
            std::string::npos);
  const std::string text =
      Write("text.csv", std::string(kHeader) + "0,1,converged,0,x" + std::string(14, ',') + "\n");
  EXPECT_NE(MergeError({text}).find(text + ":2: column 'a.b[0]': 'x' is not a number"),
            std::string::npos)
      << MergeError({text});
  EXPECT_NE(MergeError({dir_ + "/missing.csv"}).find(dir_ + "/missing.csv: cannot be read"),
            std::string::npos);
}

// Through the command line: exit status 2 and the file in the message.
TEST_F(MergeTest, CommandLineReportsTheFile) {
  const char* bin = std::getenv("PEMCAL_BINARY");
  const std::string binary = bin ? bin : "build/pemcal";
  const std::string a = Write("a.csv", std::string(kHeader) + kRows);
  const auto run = [&](const std::string& args) {
    const std::string cmd = binary + " " + args + " 2>" + dir_ + "/err.txt >/dev/null </dev/null";
    const int raw = std::system(cmd.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  };
  EXPECT_EQ(run("merge " + a + " " + a + " --output " + dir_ + "/m"), 2);
  EXPECT_NE(testing::ReadFile(dir_ + "/err.txt").find(a + ": run index 0 is also in " + a),
            std::string::npos)
      << testing::ReadFile(dir_ + "/err.txt");
  EXPECT_EQ(run("merge " + a + " --output " + dir_ + "/m"), 0);
  EXPECT_EQ(testing::ReadFile(dir_ + "/m.csv"),
            ExperimentCsv(ParseExperimentCsv(testing::ReadFile(a), a)));
  EXPECT_EQ(run("experiment " + a + " --shard 3/2 --output " + dir_ + "/x"), 2);
  EXPECT_NE(testing::ReadFile(dir_ + "/err.txt").find("--shard '3/2'"), std::string::npos);
}

}  // namespace
}  // namespace pemcal
