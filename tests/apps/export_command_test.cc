// `pemcal export` beyond the formats' numbers (tests/models/imu_export_test.cc):
// --rostopic sets the topic of the kalibr and openvins files (default /imu0)
// and is refused for formats without one and for names ROS refuses; a file
// lacking keys its reader requires (models/imu/imu_export.h) is written with
// a warning naming exactly those keys, the reader and what to do, and a file
// with every key gets none. Also `pemcal calibrate --help` on where each
// output goes, and that --output moves only the result.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "models/imu/imu_export.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

const char* const kResult =
    "pemcal_result: 1\nmodel: accgyro\nsample_rate_hz: 200\nparameters:\n"
    "  accelerometer:\n"
    "    gain_misalignment: [[1.01, 0.002, 0], [0, 0.99, 0.001], [0, 0, 1.0]]\n"
    "    bias: [0.1, -0.2, 0.05]\n"
    "    noise_covariance: [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]\n"
    "  gyroscope:\n    bias: [0.01, 0, -0.01]\n"
    "    noise_covariance: [[1e-6, 0, 0], [0, 1e-6, 0], [0, 0, 1e-6]]\n";

class ExportCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("export");
    result_ = dir_ + "/result.yaml";
    std::ofstream(result_) << kResult;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Exports to dir_/NAME; the warnings in *warnings.
  std::string Export(const std::string& format,
                     const std::string& name,
                     std::optional<std::string> topic = std::nullopt,
                     std::string* warnings = nullptr) {
    ExportRequest request{result_, format, dir_ + "/" + name, std::move(topic)};
    std::ostringstream log;
    ExportCommand(request, &log);
    if (warnings) *warnings = log.str();
    return testing::ReadFile(request.output_path);
  }
  // The yaml of an exported file (OpenVINS' files start with OpenCV's
  // "%YAML:1.0", which is no YAML directive).
  static YAML::Node Load(std::string text) {
    if (text.rfind("%YAML:1.0\n", 0) == 0) text.erase(0, 10);
    return YAML::Load(text);
  }

  std::string dir_, result_;
};

TEST_F(ExportCommandTest, RosTopicIsTheGivenOneAndImu0ByDefault) {
  for (const std::string format : {"kalibr", "openvins"}) {
    SCOPED_TRACE(format);
    const std::string plain = Export(format, format + ".yaml");
    const std::string topical = Export(format, format + "_topic.yaml", "/camera/imu");
    const YAML::Node a = Load(plain), b = Load(topical);
    const YAML::Node ta = format == "kalibr" ? a["rostopic"] : a["imu0"]["rostopic"];
    const YAML::Node tb = format == "kalibr" ? b["rostopic"] : b["imu0"]["rostopic"];
    EXPECT_EQ(ta.as<std::string>(), "/imu0");
    EXPECT_EQ(tb.as<std::string>(), "/camera/imu");
    // Nothing else changes.
    std::string back = topical;
    back.replace(back.find("/camera/imu"), 11, "/imu0");
    EXPECT_EQ(back, plain);
  }
}

TEST_F(ExportCommandTest, RosTopicIsRefusedWhereTheFormatHasNoneOrTheNameIsNotRos) {
  for (const std::string format : {"imu_tk", "imucal"}) {
    try {
      Export(format, "x", "/imu1");
      FAIL() << format << ": expected an error";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("--rostopic: the format '" + format + "' names no ROS topic"),
                std::string::npos)
          << m;
      EXPECT_NE(m.find("kalibr and openvins"), std::string::npos) << m;
    }
  }
  for (const std::string bad : {"imu 0", "", "9imu", "/imu0/", "/a//b", "/imu:0"}) {
    try {
      Export("kalibr", "x", bad);
      FAIL() << "'" << bad << "': expected an error";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--rostopic: '" + bad + "' ", 0), 0u) << e.what();
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/x"));  // nothing written
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/x_acc.calib"));
}

// The names of the warning's "requires: a, b." list.
std::set<std::string> NamedKeys(const std::string& warning) {
  const std::size_t from = warning.find("requires: ");
  const std::size_t to = warning.find(".\n", from);
  std::set<std::string> names;
  if (from == std::string::npos || to == std::string::npos) return names;
  std::stringstream list(warning.substr(from + 10, to - from - 10));
  for (std::string name; std::getline(list, name, ',');) {
    name = name.substr(name.find_first_not_of(' '));
    names.insert(name.substr(0, name.find(" (")));  // without the unit
  }
  return names;
}

TEST_F(ExportCommandTest, WarnsOfExactlyTheRequiredKeysTheFileLacks) {
  const std::set<std::string> random_walks{"accelerometer_random_walk", "gyroscope_random_walk"};
  for (const auto& [format, reader] :
       {std::pair<std::string, std::string>{"kalibr", "Kalibr"}, {"openvins", "OpenVINS"}}) {
    SCOPED_TRACE(format);
    std::string warning;
    const std::string text = Export(format, format + ".yaml", std::nullopt, &warning);
    EXPECT_FALSE(text.empty()) << "written all the same";
    EXPECT_EQ(warning.rfind("warning: " + dir_ + "/" + format + ".yaml lacks keys", 0), 0u)
        << warning;
    EXPECT_EQ(NamedKeys(warning), random_walks) << warning;
    EXPECT_NE(warning.find(reader), std::string::npos) << warning;
    EXPECT_NE(warning.find("long rest"), std::string::npos) << warning;
    EXPECT_NE(warning.find("Allan"), std::string::npos) << warning;
    EXPECT_NE(warning.find("datasheet"), std::string::npos) << warning;
    EXPECT_NE(warning.find("m/s^3/sqrt(Hz)"), std::string::npos) << warning;
    // Once the file has them, the same check finds nothing to warn of.
    const std::string completed =
        text + (format == "kalibr" ? "" : "  ") + "accelerometer_random_walk: 3e-3\n" +
        (format == "kalibr" ? "" : "  ") + "gyroscope_random_walk: 2e-5\n";
    EXPECT_TRUE(
        imu::RequiredKeysMissing(completed, imu::FindFormatRequirements(format)->keys).empty());
  }
  for (const std::string format : {"imu_tk", "imucal"}) {
    std::string warning;
    Export(format, format, std::nullopt, &warning);
    EXPECT_EQ(warning, "") << format;
  }
}

TEST(ExportRequiredKeys, OnlyALineSettingTheKeyCounts) {
  const std::vector<imu::RequiredKey> keys{
      {"update_rate", "Hz", ""}, {"K_a", "", ""}, {"rostopic", "", ""}};
  const auto missing =
      imu::RequiredKeysMissing("# update_rate: 100\n  \"K_a\": [1]\nrostopics: /a\n", keys);
  ASSERT_EQ(missing.size(), 2u);
  EXPECT_EQ(missing[0].name, "update_rate");  // in a comment only
  EXPECT_EQ(missing[1].name, "rostopic");     // another key
}

// The program itself: exit 0 with the warning on stderr; `calibrate --help`
// names what places each output, and --output moves the result only.
class ExportCli : public ExportCommandTest {
 protected:
  int Run(const std::string& args, std::string* err = nullptr, std::string* out = nullptr) {
    const char* bin = std::getenv("PEMCAL_BINARY");
    const std::string cmd = std::string(bin ? bin : "build/pemcal") + " " + args + " >" + dir_ +
                            "/out.txt 2>" + dir_ + "/err.txt </dev/null";
    const int raw = std::system(cmd.c_str());
    if (err) *err = testing::ReadFile(dir_ + "/err.txt");
    if (out) *out = testing::ReadFile(dir_ + "/out.txt");
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  }
};

TEST_F(ExportCli, WarningGoesToStderrAndTheExitStatusIsZero) {
  std::string err;
  EXPECT_EQ(
      Run("export " + result_ + " --format kalibr --rostopic /imu1 --output " + dir_ + "/k.yaml",
          &err),
      0);
  EXPECT_NE(err.find("warning: " + dir_ + "/k.yaml lacks keys"), std::string::npos) << err;
  EXPECT_NE(testing::ReadFile(dir_ + "/k.yaml").find("rostopic: /imu1\n"), std::string::npos);
  EXPECT_EQ(
      Run("export " + result_ + " --format imu_tk --rostopic /imu1 --output " + dir_ + "/t", &err),
      2);
  EXPECT_NE(err.find("--rostopic: the format 'imu_tk' names no ROS topic"), std::string::npos)
      << err;
}

TEST_F(ExportCli, CalibrateHelpSaysWhereEachOutputGoes) {
  std::string out;
  ASSERT_EQ(Run("calibrate --help", nullptr, &out), 0);
  for (const char* line : {"result YAML           --output, else output.path",
                           "calibrated log CSV    output.calibrated_csv (not moved by --output)",
                           "filtered attitude     output.orientation_csv",
                           "smoothed attitude     output.smoothed_orientation_csv",
                           "HTML report           --report, else output.report"}) {
    EXPECT_NE(out.find(line), std::string::npos) << line << "\n" << out;
  }
  // What the help says: the config's outputs stay in the config's folder.
  std::filesystem::create_directories(dir_ + "/exp");
  std::ofstream(dir_ + "/exp/exp.yaml")
      << "data:\n  path: sim.csv\nmodel:\n  name: accgyro\n  gravity: 9.81\n"
         "simulation:\n  seed: 4\noptimizer:\n  name: gauss_newton\n"
         "output:\n  path: result.yaml\n  calibrated_csv: cal.csv\n";
  ASSERT_EQ(Run("simulate " + dir_ + "/exp/exp.yaml --output " + dir_ + "/exp/sim.csv"), 0);
  std::string err;
  const int status = Run("calibrate " + dir_ + "/exp/exp.yaml --output " + dir_ + "/r.yaml", &err);
  EXPECT_TRUE(status == 0 || status == 3) << err;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/r.yaml"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/exp/result.yaml"));
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/exp/cal.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/cal.csv"));
}

}  // namespace
}  // namespace pemcal
