// `pemcal check` (apps/pemcal/check.h) on the five bundled MPU-9150 units
// and on bad input. The 5 x 5 table (docs/check.md) is printed by
//   build/tests/apps/check_test --gtest_filter=CheckMpu9150.*
#include "apps/pemcal/check.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

std::string Log(int unit) {
  return testing::SourcePath("data/mikoff_mpu9150/imu" + std::to_string(unit) + ".csv");
}

// Units #2-#5 have configs/real/mpu9150_imu{1..4}.yaml; unit #1 (imu0.csv)
// gets the same configuration with its own log (configs/accgyro.yaml
// selects its blocks with model.free: auto instead).
std::string Config(int unit, const std::string& dir) {
  if (unit > 0)
    return testing::SourcePath("configs/real/mpu9150_imu" + std::to_string(unit) + ".yaml");
  const std::string text = testing::ReadFile(testing::SourcePath("configs/real/mpu9150_imu1.yaml"));
  const std::string path = dir + "/mpu9150_imu0.yaml";
  std::ofstream(path) << std::regex_replace(
      text,
      std::regex("path: \\.\\./\\.\\./data/mikoff_mpu9150/imu1\\.csv"),
      "path: " + std::filesystem::absolute(Log(0)).string());
  return path;
}

std::string Calibrated(int unit, const std::string& dir) {
  CalibrateRequest request;
  request.config_path = Config(unit, dir);
  request.output_path = dir + "/imu" + std::to_string(unit) + "_result.yaml";
  const CalibrationOutcome out = Calibrate(request, nullptr);
  EXPECT_EQ(CalibrationExitStatus(out), 0) << "unit " << unit;
  return *request.output_path;
}

TEST(CheckMpu9150, EachUnitAcceptedOnItsOwnLogAndRejectedOnTheOthers) {
  const std::string dir = testing::MakeTempDir("check_mpu9150");
  ASSERT_FALSE(dir.empty());
  std::string results[5];
  for (int u = 0; u < 5; ++u) results[u] = Calibrated(u, dir);
  std::printf(
      "pemcal check, level 0.001; row: the stored calibration, column: the log; "
      "W (18 degrees of freedom), overall p-value, verdict\n");
  std::printf("| calibration \\ log | #1 | #2 | #3 | #4 | #5 |\n|---|---|---|---|---|---|\n");
  for (int u = 0; u < 5; ++u) {
    std::printf("| unit #%d |", u + 1);
    for (int v = 0; v < 5; ++v) {
      CheckRequest request;
      request.result_path = results[u];
      request.data_path = Log(v);
      const CheckOutcome out = CheckCommand(request, nullptr);
      char p[32];
      std::snprintf(p, sizeof p, out.p_value < 1e-15 ? "< 1e-15" : "%.2g", out.p_value);
      std::printf(" %.3g, p %s, %s |", out.statistic, p, out.valid ? "accepted" : "**rejected**");
      EXPECT_EQ(out.dof, 18);  // D upper triangular (6), b_a (3), G (9); b_g reported only
      if (u == v) {
        // The same log and configuration: the fit is repeated bit for bit.
        EXPECT_TRUE(out.valid) << "unit " << u + 1;
        EXPECT_LT(out.statistic, 1e-6);
      } else {
        EXPECT_FALSE(out.valid) << "calibration of unit " << u + 1 << " on the log of unit "
                                << v + 1;
      }
    }
    std::printf("\n");
  }
  std::filesystem::remove_all(dir);
}

class CheckBadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = testing::MakeTempDir("check_bad_input");
    result_ = Calibrated(1, dir_);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  // The message of the Error CheckCommand throws (status 2), "" if none.
  static std::string ErrorOf(const CheckRequest& request) {
    try {
      CheckCommand(request, nullptr);
    } catch (const Error& e) {
      EXPECT_EQ(e.exit_status(), 2) << e.what();
      return e.what();
    }
    ADD_FAILURE() << "no error";
    return "";
  }
  static CheckRequest Request(const std::string& result, const std::string& log) {
    CheckRequest request;
    request.result_path = result;
    request.data_path = log;
    return request;
  }
  // The result with the lines from `key:` up to the next top-level key cut.
  static std::string Without(const std::string& key) {
    const std::string text = testing::ReadFile(result_);
    const std::string cut =
        std::regex_replace(text, std::regex("\n" + key + ":\n(  [^\n]*\n)*"), "\n");
    EXPECT_NE(cut, text) << key;
    const std::string path = dir_ + "/without_" + key + ".yaml";
    std::ofstream(path) << cut;
    return path;
  }
  static std::string dir_, result_;
};
std::string CheckBadInput::dir_, CheckBadInput::result_;

TEST_F(CheckBadInput, AResultWithoutReproduceIsRefusedNamingTheKey) {
  const std::string path = Without("reproduce");
  const std::string message = ErrorOf(Request(path, Log(2)));
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("key 'reproduce': missing"), std::string::npos) << message;
}

TEST_F(CheckBadInput, AResultWithoutItsFisherInformationIsRefusedNamingTheKey) {
  const std::string message = ErrorOf(Request(Without("uncertainty"), Log(2)));
  EXPECT_NE(message.find("key 'uncertainty.fisher_information': missing"), std::string::npos)
      << message;
}

TEST_F(CheckBadInput, ALogOfAnotherModelIsRefusedNamingTheFile) {
  // A log without the gyroscope's columns (an accelerometer-only model's):
  // the accgyro result cannot be fitted on it.
  const std::string log = dir_ + "/accelerometer_only.csv";
  std::ofstream(log) << "t,ax,ay,az\n0,0,0,9.81\n0.01,0,0,9.81\n0.02,0,0,9.81\n";
  const std::string message = ErrorOf(Request(result_, log));
  EXPECT_NE(message.find(log), std::string::npos) << message;
  EXPECT_NE(message.find("gx"), std::string::npos) << message;
}

TEST_F(CheckBadInput, AConfigurationOfAnotherModelIsRefusedNamingItsKey) {
  CheckRequest request = Request(result_, Log(2));
  request.config_path = testing::SourcePath("configs/magnetometer.yaml");
  ASSERT_TRUE(std::filesystem::exists(*request.config_path));
  const std::string message = ErrorOf(request);
  EXPECT_NE(message.find("model.name"), std::string::npos) << message;
  EXPECT_NE(message.find("is of model 'accgyro'"), std::string::npos) << message;
}

TEST_F(CheckBadInput, AMissingLogAndAnOutputOverAnInputAreRefusedBeforeAnyFit) {
  const std::string missing = dir_ + "/no_such_log.csv";
  EXPECT_NE(ErrorOf(Request(result_, missing)).find(missing), std::string::npos);
  CheckRequest request = Request(result_, Log(2));
  request.output_path = result_;
  EXPECT_NE(ErrorOf(request).find("is also an input"), std::string::npos);
  request.output_path.reset();
  request.level = 1.5;
  EXPECT_NE(ErrorOf(request).find("--level"), std::string::npos);
}

TEST_F(CheckBadInput, TheCommandLineExitsWithEightOnRejectionAndWritesTheCheck) {
  const char* binary = std::getenv("PEMCAL_BINARY");
  if (binary == nullptr) GTEST_SKIP() << "PEMCAL_BINARY not set (run through ctest)";
  const std::string out = dir_ + "/check.yaml";
  const std::string base = std::string(binary) + " check " + result_ + " --output " + out;
  auto status = [](const std::string& command) {
    const int s = std::system((command + " 2>/dev/null").c_str());
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  };
  EXPECT_EQ(status(base + " --data " + Log(1)), 0);
  EXPECT_NE(testing::ReadFile(out).find("verdict: \"accepted\""), std::string::npos);
  EXPECT_EQ(status(base + " --data " + Log(3)), kExitCalibrationRejected);
  EXPECT_NE(testing::ReadFile(out).find("verdict: \"rejected\""), std::string::npos);
  EXPECT_EQ(status(base + " --data " + dir_ + "/no_such_log.csv"), 2);
}

}  // namespace
}  // namespace pemcal
