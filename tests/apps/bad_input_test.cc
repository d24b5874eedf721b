// Bad input, as a user meets it on the command line: every case gets a
// message naming the file and line (and column) or the config key, a
// non-zero exit status, and leaves the files on disk as they were: an
// existing result is byte-identical afterwards, the log and the config are
// untouched, and no temporary file or folder is left behind.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "framework/config.h"
#include "framework/sequence.h"
#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

namespace fs = std::filesystem;

struct CommandRun {
  int status = -1;
  std::string out, err;
};

constexpr char kOldResult[] = "pemcal_result: 1\n# an earlier result that must survive\n";

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* bin = std::getenv("PEMCAL_BINARY");
    binary_ = bin ? bin : "build/pemcal";
    dir_ = testing::MakeTempDir("bad_input");
    fs::create_directories(dir_ + "/in");
    fs::create_directories(dir_ + "/out");
    fs::create_directories(dir_ + "/cmd");  // the test's own scratch files
    config_ = Write("in/exp.yaml", Config());
    result_ = dir_ + "/out/result.yaml";
    std::ofstream(result_, std::ios::binary) << kOldResult;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The experiment config; `extra_model` goes into the model section.
  static std::string Config(const std::string& extra_model = "",
                            const std::string& simulation = "") {
    return "data:\n  path: log.csv\n"
           "model:\n  name: accgyro\n  gravity: 9.81\n" +
           extra_model + "simulation:\n  seed: 4\n" +
           (simulation.empty() ? "  initial_orientation_deg: [10, -20, 0]\n" : simulation) +
           "  truth:\n    accelerometer:\n"
           "      gain_misalignment: [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], [0.01, 0.0, 1.01]]\n"
           "      bias: [0.1, -0.2, 0.15]\n"
           "optimizer:\n  name: gauss_newton\n"
           "output:\n  path: ../out/result.yaml\n";
  }

  CommandRun Pemcal(const std::string& args) {
    const std::string out = dir_ + "/cmd/stdout.txt", err = dir_ + "/cmd/stderr.txt";
    const std::string cmd = binary_ + " " + args + " >" + out + " 2>" + err + " </dev/null";
    CommandRun r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = Read(out);
    r.err = Read(err);
    return r;
  }
  // `pemcal calibrate` of the config on `log` into the (existing) result.
  CommandRun Calibrate(const std::string& log) {
    return Pemcal("calibrate " + config_ + " --data " + log + " --output " + result_);
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  // A good simulated log (by default the poster's protocol, 1600 samples) as
  // lines, as `pemcal simulate` writes it (simulated in-process: faster).
  std::vector<std::string> GoodLog(const std::string& simulation = "") {
    const ConfigNode cfg = ConfigNode::LoadString(Config("", simulation), "sim.yaml");
    const auto simulator =
        accgyro::MakeSimulator(accgyro::ParseSimulationOptions(cfg.Section("simulation"), 9.81));
    cfg.ThrowIfErrors();
    std::vector<NamedValue> truth;
    const std::string path = dir_ + "/cmd/sim.csv";
    SaveSequence(simulator->Run(4, &truth), path);
    std::vector<std::string> lines;
    std::istringstream in(Read(path));
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    fs::remove(path);
    return lines;
  }
  static std::string Join(const std::vector<std::string>& lines, const std::string& end = "\n") {
    std::string text;
    for (const auto& l : lines) text += l + end;
    return text;
  }
  static std::vector<std::string> Fields(const std::string& line) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    return f;
  }
  // The log with field `col` of data line `row` (1 = first sample) replaced.
  std::string WithField(int row, int col, const std::string& value) {
    std::vector<std::string> lines = GoodLog();
    std::vector<std::string> f = Fields(lines[row]);
    f[col] = value;
    std::string joined;
    for (std::size_t i = 0; i < f.size(); ++i) joined += (i ? "," : "") + f[i];
    lines[row] = joined;
    return Write("in/log.csv", Join(lines));
  }
  // Every sample's accelerometer and gyroscope columns multiplied.
  std::string Scaled(double acc_factor, double gyro_factor) {
    std::vector<std::string> lines = GoodLog();
    char buffer[64];
    for (std::size_t r = 1; r < lines.size(); ++r) {
      const std::vector<std::string> f = Fields(lines[r]);
      std::string joined = f[0];
      for (int c = 1; c <= 6; ++c) {
        std::snprintf(
            buffer, sizeof(buffer), "%.17g", std::stod(f[c]) * (c <= 3 ? acc_factor : gyro_factor));
        joined += std::string(",") + buffer;
      }
      lines[r] = joined;
    }
    return Write("in/log.csv", Join(lines));
  }

  // Every file under the case folder (inputs, outputs) with its bytes.
  std::map<std::string, std::string> Snapshot() const {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      const std::string rel = fs::relative(e.path(), dir_).string();
      if (rel.rfind("cmd", 0) == 0) continue;  // the test's own scratch files
      files[rel] = e.is_regular_file() ? Read(e.path().string()) : std::string("<folder>");
    }
    return files;
  }

  // Runs `run` and checks the contract for bad input: the exit status, the
  // message, and that no file was created, changed or removed.
  CommandRun ExpectRejected(const std::function<CommandRun()>& run,
                            int status,
                            const std::vector<std::string>& fragments) {
    const std::map<std::string, std::string> before = Snapshot();
    const CommandRun r = run();
    EXPECT_EQ(r.status, status) << r.err;
    for (const auto& fragment : fragments) {
      EXPECT_NE(r.err.find(fragment), std::string::npos) << "missing: " << fragment << "\n"
                                                         << r.err;
    }
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    const std::map<std::string, std::string> after = Snapshot();
    EXPECT_EQ(Read(result_), kOldResult);
    EXPECT_EQ(after.size(), before.size());
    for (const auto& [name, bytes] : after) {
      const auto it = before.find(name);
      if (it == before.end()) {
        ADD_FAILURE() << "stray file left behind: " << name;
      } else {
        EXPECT_EQ(bytes, it->second) << name << " changed";
      }
    }
    return r;
  }
  void ExpectLogRejected(const std::string& log,
                         int status,
                         const std::vector<std::string>& fragments) {
    ExpectRejected([&] { return Calibrate(log); }, status, fragments);
  }
  // A log that must just work (status 0, the result replaced).
  void ExpectAccepted(const std::string& log) {
    const CommandRun r = Calibrate(log);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(Read(result_), kOldResult);
    for (const auto& e : fs::directory_iterator(dir_ + "/out")) {
      EXPECT_EQ(e.path().filename().string(), "result.yaml");
    }
  }

  std::string binary_, dir_, config_, result_;
};

// ---- the log file ----

TEST_F(BadInput, EmptyFile) {
  ExpectLogRejected(Write("in/log.csv", ""), 2, {"in/log.csv:1: the file is empty"});
}

TEST_F(BadInput, HeaderOnly) {
  ExpectLogRejected(Write("in/log.csv", "t,ax,ay,az,gx,gy,gz\n"),
                    2,
                    {"in/log.csv:2: the file has a header but no samples"});
}

TEST_F(BadInput, MissingColumn) {
  std::vector<std::string> lines = GoodLog();
  for (auto& l : lines) l = l.substr(0, l.rfind(','));  // drop gz
  ExpectLogRejected(Write("in/log.csv", Join(lines)),
                    2,
                    {"in/log.csv:1: missing column(s) gz", "t,ax,ay,az,gx,gy,gz"});
}

TEST_F(BadInput, DuplicatedColumn) {
  std::vector<std::string> lines = GoodLog();
  lines[0] += ",ax";
  for (std::size_t r = 1; r < lines.size(); ++r) lines[r] += ",0";
  ExpectLogRejected(Write("in/log.csv", Join(lines)),
                    2,
                    {"in/log.csv:1:8: duplicated column 'ax' (first at column 2)"});
}

TEST_F(BadInput, NonNumericValue) {
  ExpectLogRejected(
      WithField(11, 2, "abc"), 2, {"in/log.csv:12:3: column 'ay': expected a number, got 'abc'"});
}

TEST_F(BadInput, EmptyValue) {
  ExpectLogRejected(
      WithField(11, 5, ""), 2, {"in/log.csv:12:6: column 'gy': expected a number, got ''"});
}

TEST_F(BadInput, NaNValue) {
  ExpectLogRejected(
      WithField(11, 3, "NaN"), 2, {"in/log.csv:12:4: column 'az': value 'NaN' is not finite"});
}

TEST_F(BadInput, InfiniteValue) {
  ExpectLogRejected(
      WithField(11, 5, "-inf"), 2, {"in/log.csv:12:6: column 'gy': value '-inf' is not finite"});
}

TEST_F(BadInput, NonMonotonicTimestamp) {
  ExpectLogRejected(WithField(11, 0, "0.05"),
                    2,
                    {"in/log.csv:12:1: timestamp 0.05 is earlier than the previous one"});
}

TEST_F(BadInput, DuplicatedTimestamp) {
  std::vector<std::string> lines = GoodLog();
  std::vector<std::string> f = Fields(lines[11]);
  lines[11] = Fields(lines[10])[0] + lines[11].substr(f[0].size());
  ExpectLogRejected(Write("in/log.csv", Join(lines)),
                    2,
                    {"in/log.csv:12:1: timestamp ", " repeats the previous one"});
}

TEST_F(BadInput, LineWithTooManyFields) {
  std::vector<std::string> lines = GoodLog();
  lines[11] += ",5";
  ExpectLogRejected(Write("in/log.csv", Join(lines)),
                    2,
                    {"in/log.csv:12:8: expected 7 comma-separated fields as in the header, got 8"});
}

TEST_F(BadInput, LineWithTooFewFields) {
  std::vector<std::string> lines = GoodLog();
  lines[11] = "0.11,1,2";
  ExpectLogRejected(Write("in/log.csv", Join(lines)),
                    2,
                    {"in/log.csv:12: expected 7 comma-separated fields as in the header, got 3"});
}

// A semicolon-separated spreadsheet export is read (log_format_test), but
// one with decimal commas is refused with the reason, not misread.
TEST_F(BadInput, SemicolonSeparatedFileWithDecimalCommas) {
  std::vector<std::string> lines = GoodLog();
  for (auto& l : lines) {
    for (auto& c : l) c = c == ',' ? ';' : c == '.' ? ',' : c;
  }
  ExpectLogRejected(Write("in/log.csv", Join(lines)),
                    2,
                    {"in/log.csv:2:2: column 'ax': expected a number, got '",
                     "numbers need a decimal point, not a decimal comma"});
}

TEST_F(BadInput, HeaderMixingTabsAndSemicolons) {
  ExpectLogRejected(Write("in/log.csv", "t;ax\tay\n0;1\t2\n"),
                    2,
                    {"in/log.csv:1: the header mixes tabs and semicolons"});
}

TEST_F(BadInput, MissingLogFile) {
  ExpectLogRejected(dir_ + "/in/absent.csv",
                    2,
                    {"in/absent.csv: cannot open the log file for reading (No such file"});
}

TEST_F(BadInput, FolderGivenAsLog) {
  ExpectLogRejected(dir_ + "/in", 2, {"/in: is a folder; expected a CSV log file"});
}

TEST_F(BadInput, TooShortLog) {
  const std::vector<std::string> lines = GoodLog();
  ExpectLogRejected(Write("in/log.csv", Join({lines.begin(), lines.begin() + 61})),
                    2,
                    {"in/log.csv: the log is too short to calibrate: 60 samples over 0.59 s",
                     "model.stationary.min_duration_s"});
}

// ---- line ends, byte order mark, blank lines: accepted ----

TEST_F(BadInput, WindowsLineEndsWork) {
  ExpectAccepted(Write("in/log.csv", Join(GoodLog(), "\r\n")));
}

TEST_F(BadInput, ByteOrderMarkAndTrailingBlankLinesWork) {
  ExpectAccepted(Write("in/log.csv", "\xEF\xBB\xBF" + Join(GoodLog()) + "\n\r\n\n"));
}

// ---- units ----

TEST_F(BadInput, AccelerometerInGWhileConfigSaysSi) {
  ExpectLogRejected(Scaled(1.0 / 9.80665, 1.0),
                    2,
                    {"in/log.csv: the accelerometer norm at rest (0-0.99 s) is 1.0",
                     "it looks like the log is in g: set data.units.accelerometer: g"});
}

TEST_F(BadInput, GyroscopeInDegPerSecondWhileConfigSaysSi) {
  ExpectLogRejected(Scaled(1.0, 180.0 / M_PI),
                    2,
                    {"in/log.csv: 0.1 % of the gyroscope samples turn faster than",
                     "it looks like the log is in deg/s: set data.units.gyroscope: deg/s"});
}

TEST_F(BadInput, GyroscopeInDegPerSecondWithALargeOffsetAtRest) {
  // Slow turns (below 40 deg/s) leave only the offset at rest: 1.1 deg/s.
  std::vector<std::string> slow = GoodLog(
      "  initial_orientation_deg: [10, -20, 0]\n"
      "  noise: {accelerometer_sigma: 0.05, gyroscope_sigma: 0.005}\n"
      "  profile:\n    - {rest: 1.0}\n    - {turn: x, angle_deg: 90, duration: 4.0}\n"
      "    - {rest: 1.0}\n");
  char buffer[64];
  for (std::size_t r = 1; r < slow.size(); ++r) {
    const std::vector<std::string> f = Fields(slow[r]);
    std::string joined = f[0];
    for (int c = 1; c <= 6; ++c) {
      const double v = std::stod(f[c]);
      std::snprintf(
          buffer, sizeof(buffer), "%.17g", c <= 3 ? v : (v + (c == 4 ? 0.02 : 0.0)) * 180.0 / M_PI);
      joined += std::string(",") + buffer;
    }
    slow[r] = joined;
  }
  ExpectLogRejected(
      Write("in/log.csv", Join(slow)), 2, {"at rest (0-", "it looks like the log is in deg/s"});
}

TEST_F(BadInput, FastRadPerSecondLogIsNotTakenForDegPerSecond) {
  // Turns of 720 deg in 0.5 s: 25 rad/s, close to a +-2000 deg/s range.
  const std::vector<std::string> lines = GoodLog(
      "  initial_orientation_deg: [10, -20, 0]\n"
      "  profile:\n    - {rest: 1.0}\n    - {turn: x, angle_deg: 720, duration: 0.5}\n"
      "    - {rest: 1.0}\n    - {turn: y, angle_deg: -720, duration: 0.5}\n"
      "    - {rest: 1.0}\n    - {turn: z, angle_deg: 720, duration: 0.5}\n    - {rest: 1.0}\n");
  const CommandRun r = Calibrate(Write("in/log.csv", Join(lines)));
  EXPECT_TRUE(r.status == 0 || r.status == 3) << r.err;
  EXPECT_EQ(r.err.find("data.units"), std::string::npos) << r.err;
}

TEST_F(BadInput, ConfigSaysGButLogIsInSi) {
  Write("in/exp.yaml", "data:\n  units: {accelerometer: g}\n" + Config().substr(6));
  ExpectLogRejected(Write("in/log.csv", Join(GoodLog())),
                    2,
                    {"is 98.8",
                     "it looks like the log is in m/s^2 while data.units.accelerometer "
                     "says g: set data.units.accelerometer: m/s^2"});
}

TEST_F(BadInput, ConfigSaysDegPerSecondButLogIsInRadPerSecond) {
  Write("in/exp.yaml", "data:\n  units: {gyroscope: deg/s}\n" + Config().substr(6));
  ExpectLogRejected(
      Write("in/log.csv", Join(GoodLog())),
      2,
      {"the accelerometer shows the sensor turned by at least", "set data.units.gyroscope: rad/s"});
}

// ---- what the recording lacks ----

TEST_F(BadInput, NoStationaryPart) {
  const std::vector<std::string> lines = GoodLog(
      "  initial_orientation_deg: [10, -20, 0]\n"
      "  profile:\n    - {turn: x, angle_deg: 360, duration: 3.0}\n"
      "    - {turn: y, angle_deg: 300, duration: 5.0}\n"
      "    - {turn: z, angle_deg: 720, duration: 4.0}\n");
  ExpectLogRejected(
      Write("in/log.csv", Join(lines)),
      2,
      {"in/log.csv: no stationary part found", "with the sensor lying still before turning it"});
}

TEST_F(BadInput, TooLittleRotationIsStatus3WithTheWeakParametersAndWhatToRecord) {
  // One turn about the vertical: the accelerometer sees a single pose.
  const std::vector<std::string> lines = GoodLog(
      "  initial_orientation_deg: [0, 0, 0]\n"
      "  profile:\n    - {rest: 2.0}\n    - {turn: z, angle_deg: 360, duration: 4.0}\n"
      "    - {rest: 1.0}\n");
  const CommandRun r = Calibrate(Write("in/log.csv", Join(lines)));
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("warning: the estimate is not identifiable from this recording"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("weak direction 1 (scaled eigenvalue"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("accelerometer.gain_misalignment[2][2]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("to fix it: rotate about an axis not parallel to gravity: turn 360 deg "
                       "about at least two body axes"),
            std::string::npos)
      << r.err;
  // The estimate is still written (documented), with the verdict in it.
  const std::string result = Read(result_);
  EXPECT_NE(result.find("identifiable: false"), std::string::npos);
  EXPECT_NE(result.find("weak_direction_1"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir_ + "/out")) {
    EXPECT_EQ(e.path().filename().string(), "result.yaml");
  }
}

// ---- the configuration ----

TEST_F(BadInput, ConfigProblemsAreReportedAllAtOnce) {
  Write("in/exp.yaml",
        Config("  gravty: 9.8\n"                 // unknown key
               "  motion_accel_sigma: fast\n"    // wrong type
               "  stationary: {window_s: -1}\n"  // out of range
               "  gravity: 9.7\n"));             // duplicated key
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  ExpectLogRejected(log,
                    2,
                    {"4 problems in the configuration",
                     "in/exp.yaml:6:3: unknown key 'model.gravty'; expected one of:",
                     "in/exp.yaml:7:23: key 'model.motion_accel_sigma': expected a number",
                     "key 'model.stationary.window_s': value -1 is out of range",
                     "in/exp.yaml:9:3: duplicated key 'model.gravity' (first at 5:3)"});
}

// A knock threshold below 4 robust s.d. would take noise out of every rest.
TEST_F(BadInput, KnockSigmaBelowFour) {
  Write("in/exp.yaml", Config("  stationary: {knock_sigma: 2}\n"));
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  ExpectLogRejected(log,
                    2,
                    {"key 'model.stationary.knock_sigma': must be 0 (off) or at least 4 (robust "
                     "standard deviations)"});
}

// A clip needs a run of 3 samples at an axis's extreme: 1 or 2 would call a
// smooth peak's top a clip.
TEST_F(BadInput, SaturationRunBelowThree) {
  Write("in/exp.yaml", Config("  saturation: {min_run: 2}\n"));
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  ExpectLogRejected(log,
                    2,
                    {"key 'model.saturation.min_run': must be 0 (off) or at least 3 (a smooth "
                     "peak's top can repeat in 2 samples)"});
}

// model.free: auto compares likelihoods at fixed data weights: with a
// robust loss it is refused, and so are a selection section without it and
// a candidate that is not a block.
TEST_F(BadInput, AutomaticSelectionProblems) {
  Write("in/exp.yaml",
        Config("  free: auto\n"
               "  robust: {loss: student_t}\n"
               "  select: {candidates: [gyroscope.bias, lever_arm]}\n"));
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  ExpectLogRejected(log,
                    2,
                    {"2 problems in the configuration",
                     "key 'model.free': 'auto' compares likelihoods at fixed data weights",
                     "key 'model.select.candidates': 'lever_arm' is not a candidate block"});
  Write("in/exp.yaml", Config("  select: {level: 0.99}\n"));
  ExpectLogRejected(log, 2, {"key 'model.select': only read with 'free: auto'"});
}

TEST_F(BadInput, MissingConfigFile) {
  ExpectRejected([&] { return Pemcal("calibrate " + dir_ + "/in/absent.yaml"); },
                 2,
                 {"in/absent.yaml: cannot open the configuration file for reading"});
}

TEST_F(BadInput, FolderGivenAsConfig) {
  ExpectRejected([&] { return Pemcal("calibrate " + dir_ + "/in"); },
                 2,
                 {"/in: is a folder; expected a YAML configuration file"});
}

TEST_F(BadInput, CommandLineMistakeIsStatus2) {
  ExpectRejected([&] { return Pemcal("calibrate"); }, 2, {"config is required"});
  ExpectRejected([&] { return Pemcal("calibrate " + config_ + " --bogus"); }, 2, {"--bogus"});
}

// ---- the output ----

TEST_F(BadInput, UnwritableOutputFailsBeforeAnyWork) {
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  // A folder that cannot be created: its parent is a file.
  const std::string under_file = result_ + "/result.yaml";
  const CommandRun r = ExpectRejected(
      [&] { return Pemcal("calibrate " + config_ + " --data " + log + " --output " + under_file); },
      2,
      {under_file + ": cannot create the output folder", "is a file, not a folder"});
  EXPECT_EQ(r.err.find("rest detected"), std::string::npos) << "work started: " << r.err;
  // A folder without write permission (root writes anywhere; use /proc then).
  fs::create_directories(dir_ + "/ro");
  fs::permissions(dir_ + "/ro", fs::perms::owner_read | fs::perms::owner_exec);
  const std::string target =
      ::geteuid() == 0 ? "/proc/pemcal_result.yaml" : dir_ + "/ro/result.yaml";
  ExpectRejected(
      [&] { return Pemcal("calibrate " + config_ + " --data " + log + " --output " + target); },
      2,
      {target + ": cannot write the output file"});
  fs::permissions(dir_ + "/ro", fs::perms::owner_all);
}

TEST_F(BadInput, OutputThatIsAFolderOrADevice) {
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  ExpectRejected(
      [&] {
        return Pemcal("calibrate " + config_ + " --data " + log + " --output " + dir_ + "/out");
      },
      2,
      {"/out: is a folder; expected a file name for the output"});
  ExpectRejected(
      [&] { return Pemcal("calibrate " + config_ + " --data " + log + " --output /dev/null"); },
      2,
      {"/dev/null: exists and is not a regular file"});
}

TEST_F(BadInput, OutputThatIsTheLogItselfIsRefused) {
  const std::string log = Write("in/log.csv", Join(GoodLog()));
  ExpectRejected(
      [&] { return Pemcal("calibrate " + config_ + " --data " + log + " --output " + log); },
      2,
      {"in/log.csv: is also an input of this run"});
}

TEST_F(BadInput, MissingOutputFolderIsCreatedOnlyForAResult) {
  const std::string target = dir_ + "/out/new/sub/result.yaml";
  ExpectRejected(
      [&] {
        return Pemcal("calibrate " + config_ + " --data " + dir_ + "/in/absent.csv --output " +
                      target);
      },
      2,
      {"cannot open the log file"});
  EXPECT_FALSE(fs::exists(dir_ + "/out/new"));
  const CommandRun r = Pemcal("calibrate " + config_ + " --data " +
                              Write("in/log.csv", Join(GoodLog())) + " --output " + target);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(target));
}

}  // namespace
}  // namespace pemcal
