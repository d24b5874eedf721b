// Logs as loggers write them (data.columns, data.units with names or
// numeric factors, stamps from boot), the unit checks that catch a wrong
// declaration (all of a log's problems in one message), and `apply`, which
// reads a log as its calibration did: a log in g, deg/s and ns through
// calibrate and apply gives output.calibrated_csv to the bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using testing::ReadFile;

constexpr double kG = 9.80665;

// A short simulated accgyro session (SI, t from 0) and its truth.
std::string SimulationSection() {
  return "model:\n  name: accgyro\n  gravity: 9.81\n"
         "simulation:\n  seed: 11\n  sample_rate_hz: 100\n"
         "  initial_orientation_deg: [10, -20, 0]\n"
         "  profile: [{rest: 3.0}, {turn: x, angle_deg: 360, duration: 4.0}, {rest: 1.0},"
         " {turn: y, angle_deg: 360, duration: 4.0}, {rest: 1.0}, {turn: z, angle_deg: 360,"
         " duration: 4.0}, {rest: 1.0}]\n"
         "  noise: {accelerometer_sigma: 0.03, gyroscope_sigma: 0.003}\n"
         "  truth:\n    accelerometer:\n"
         "      gain_misalignment: [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], [0.01, 0.0, 1.01]]\n"
         "      bias: [0.1, -0.2, 0.15]\n"
         "optimizer: {name: gauss_newton}\n";
}

class LogFormatTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("log_format");
    Write("sim.yaml",
          "data: {path: sim.csv}\n" + SimulationSection() + "output: {path: sim_result.yaml}\n");
    SimulateRequest sim;
    sim.config_path = dir_ + "/sim.yaml";
    sim.output_path = dir_ + "/sim.csv";
    SimulateCommand(sim, nullptr);
    si_ = LoadSequence(sim.output_path, LoadOptions{});
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  // The simulated log rewritten under `header`; row(k) gives its fields.
  std::string WriteLog(const std::string& name,
                       const std::string& header,
                       const std::function<std::string(int)>& row) {
    std::string text = header + "\n";
    for (int k = 0; k < si_.size(); ++k) text += row(k) + "\n";
    return Write(name, text);
  }
  // The phone log: ns since boot, g, deg/s, a logger's column names.
  std::string PhoneLog(double boot_offset_ns = 9.879e13) {
    return WriteLog("phone.csv",
                    "timestamp_ns,acc_x_g,acc_y_g,acc_z_g,gyr_x_dps,gyr_y_dps,gyr_z_dps",
                    [&](int k) {
                      char line[512];
                      const Eigen::Vector3d a = si_.acc[k] / kG;
                      const Eigen::Vector3d g = si_.gyro[k] * 180.0 / M_PI;
                      std::snprintf(line,
                                    sizeof line,
                                    "%.0f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g",
                                    boot_offset_ns + std::round(si_.t[k] * 1e9),
                                    a.x(),
                                    a.y(),
                                    a.z(),
                                    g.x(),
                                    g.y(),
                                    g.z());
                      return std::string(line);
                    });
  }
  static std::string PhoneColumns() {
    return "  columns: {t: timestamp_ns, ax: acc_x_g, ay: acc_y_g, az: acc_z_g, gx: gyr_x_dps,"
           " gy: gyr_y_dps, gz: gyr_z_dps}\n";
  }
  // Calibrates `config_text` (its data section given); the error text or "".
  std::string CalibrateError(const std::string& config_text, std::string* log_text = nullptr) {
    CalibrateRequest request;
    request.config_path = Write("exp.yaml", config_text);
    std::ostringstream log;
    try {
      Calibrate(request, &log);
    } catch (const Error& e) {
      return e.what();
    }
    if (log_text) *log_text = log.str();
    return "";
  }

  std::string dir_;
  Sequence si_;
};

TEST_F(LogFormatTest, ApplyReadsTheLogAsTheCalibrationDidAndMatchesCalibratedCsv) {
  const std::string phone = PhoneLog();
  std::string log;
  ASSERT_EQ(CalibrateError("data:\n  path: phone.csv\n" + PhoneColumns() +
                               "  units: {accelerometer: g, gyroscope: deg/s, time: ns}\n" +
                               SimulationSection() +
                               "output: {path: result.yaml, calibrated_csv: calibrate.csv}\n",
                           &log),
            "");
  // Times in messages count from the log's start, not from the boot.
  EXPECT_NE(log.find("rest detected: 0 s to 2."), std::string::npos) << log;
  EXPECT_EQ(log.find("9.879e+04"), std::string::npos) << log;
  const std::string result = ReadFile(dir_ + "/result.yaml");
  EXPECT_NE(result.find("data_format:"), std::string::npos);
  ApplyRequest apply;
  apply.result_path = dir_ + "/result.yaml";
  apply.data_path = phone;
  apply.output_path = dir_ + "/apply.csv";
  ApplyCommand(apply);
  const std::string applied = ReadFile(apply.output_path);
  EXPECT_EQ(applied, ReadFile(dir_ + "/calibrate.csv"));
  // SI: t in s (since boot), the first rest's calibrated norm is gravity.
  const Sequence out = LoadSequence(apply.output_path, LoadOptions{});
  EXPECT_NEAR(out.t.front(), 9.879e4, 1e-6);
  EXPECT_NEAR(out.acc.front().norm(), 9.81, 0.15);
  EXPECT_NEAR(out.gyro.front().norm(), 0.0, 0.02);
}

TEST_F(LogFormatTest, ApplyRefusesALogWhoseUnitsItCannotKnow) {
  const std::string phone = PhoneLog();
  const std::string config = "data:\n  path: phone.csv\n" + PhoneColumns() +
                             "  units: {accelerometer: g, gyroscope: deg/s, time: ns}\n" +
                             SimulationSection() + "output: {path: result.yaml}\n";
  ASSERT_EQ(CalibrateError(config), "");
  // A result without data_format (as written before it existed) whose
  // configuration is gone: refused, naming the key and the way out.
  std::string text = ReadFile(dir_ + "/result.yaml");
  const auto begin = text.find("data_format:");
  const auto end = text.find("\n", text.find("gap_factor:", begin));
  ASSERT_NE(begin, std::string::npos);
  text.erase(begin, end - begin + 1);
  Write("old_result.yaml", text);
  std::filesystem::rename(dir_ + "/exp.yaml", dir_ + "/moved.yaml");
  ApplyRequest apply;
  apply.result_path = dir_ + "/old_result.yaml";
  apply.data_path = phone;
  apply.output_path = dir_ + "/apply.csv";
  try {
    ApplyCommand(apply);
    ADD_FAILURE() << "applied without knowing the units";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("data_format"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--config"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(apply.output_path));
  // With the configuration named, the log is read in its units.
  apply.config_path = dir_ + "/moved.yaml";
  ApplyCommand(apply);
  const Sequence out = LoadSequence(apply.output_path, LoadOptions{});
  EXPECT_NEAR(out.acc.front().norm(), 9.81, 0.15);
}

TEST_F(LogFormatTest, MissingColumnsNameDataColumns) {
  PhoneLog();
  const std::string error = CalibrateError("data:\n  path: phone.csv\n" + SimulationSection() +
                                           "output: {path: result.yaml}\n");
  EXPECT_NE(error.find("phone.csv:1: missing column(s) t, ax, ay, az, gx, gy, gz"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("the header has timestamp_ns,acc_x_g"), std::string::npos) << error;
  EXPECT_NE(error.find("data.columns"), std::string::npos) << error;
  // A mapping to a name the header lacks is named with its key.
  const std::string mapped = CalibrateError(
      "data:\n  path: phone.csv\n" +
      std::string("  columns: {t: time, ax: acc_x_g, ay: acc_y_g, az: acc_z_g, gx: gyr_x_dps,"
                  " gy: gyr_y_dps, gz: gyr_z_dps}\n") +
      SimulationSection() + "output: {path: result.yaml}\n");
  EXPECT_NE(mapped.find("missing column(s) t (data.columns.t: 'time')"), std::string::npos)
      << mapped;
}

TEST_F(LogFormatTest, ColumnMapErrorsNameTheirKeys) {
  PhoneLog();
  const std::string error = CalibrateError(
      "data:\n  path: phone.csv\n"
      "  columns: {t: timestamp_ns, ax: acc_x_g, ay: acc_x_g, accel_z: acc_z_g}\n" +
      SimulationSection() + "output: {path: result.yaml}\n");
  EXPECT_NE(error.find("key 'data.columns.ay': the header column 'acc_x_g' is already mapped "
                       "to ax"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("data.columns.accel_z"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/result.yaml"));
}

TEST_F(LogFormatTest, EveryUnitProblemOfALogInOneMessage) {
  PhoneLog();
  // Nothing declared: ns read as s, g read as m/s^2, deg/s read as rad/s.
  const std::string error = CalibrateError("data:\n  path: phone.csv\n" + PhoneColumns() +
                                           SimulationSection() + "output: {path: result.yaml}\n");
  EXPECT_NE(error.find("phone.csv: 3 unit problems: (1) the median sample period is 1e+07 s"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("set data.units.time: ns (a period of 0.01 s (100 Hz))"), std::string::npos)
      << error;
  EXPECT_NE(error.find("(2) the accelerometer's median norm is 1."), std::string::npos) << error;
  EXPECT_NE(error.find("set data.units.accelerometer: g"), std::string::npos) << error;
  EXPECT_NE(error.find("(3) 0.1 % of the gyroscope samples"), std::string::npos) << error;
  EXPECT_NE(error.find("set data.units.gyroscope: deg/s"), std::string::npos) << error;
  // The time right: the two sensors' problems, still in one message.
  const std::string two =
      CalibrateError("data:\n  path: phone.csv\n" + PhoneColumns() + "  units: {time: ns}\n" +
                     SimulationSection() + "output: {path: result.yaml}\n");
  EXPECT_NE(two.find("phone.csv: 2 unit problems: (1) the accelerometer norm at rest (0-"),
            std::string::npos)
      << two;
  EXPECT_NE(two.find("(2) "), std::string::npos) << two;
  EXPECT_NE(two.find("set data.units.gyroscope: deg/s"), std::string::npos) << two;
  // A time unit too small the other way: s declared as ms.
  Write("seconds.csv", ReadFile(dir_ + "/sim.csv"));
  const std::string ms = CalibrateError("data:\n  path: seconds.csv\n  units: {time: ms}\n" +
                                        SimulationSection() + "output: {path: result.yaml}\n");
  EXPECT_NE(ms.find("the median sample period is 1e-05 s (1e+05 Hz) with the time column read "
                    "in ms"),
            std::string::npos)
      << ms;
  EXPECT_NE(ms.find("set data.units.time: s (a period of 0.01 s"), std::string::npos) << ms;
}

// Tab- and semicolon-separated exports (the header has no comma): read as
// the comma-separated log, to the bit.
TEST_F(LogFormatTest, TabAndSemicolonSeparatedLogsAreReadAsCommaSeparated) {
  const std::string text = ReadFile(dir_ + "/sim.csv");
  for (const char separator : {'\t', ';'}) {
    std::string other = text;
    for (char& c : other) c = c == ',' ? separator : c;
    const Sequence log = LoadSequence(Write("separated.csv", other), LoadOptions{});
    ASSERT_EQ(log.size(), si_.size());
    for (int k = 0; k < log.size(); ++k) {
      ASSERT_EQ(log.t[k], si_.t[k]);
      ASSERT_EQ(log.acc[k], si_.acc[k]);
      ASSERT_EQ(log.gyro[k], si_.gyro[k]);
    }
  }
  // A row with a comma in a tab-separated log is one field too few, named.
  std::string broken = text;
  for (char& c : broken) c = c == ',' ? '\t' : c;
  const std::size_t third_line = broken.find('\n', broken.find('\n') + 1) + 1;
  broken[broken.find('\t', third_line)] = ',';
  try {
    LoadSequence(Write("broken.csv", broken), LoadOptions{});
    ADD_FAILURE() << "read a row with a comma among tabs";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.csv:3: expected 7 tab-separated fields as in the "
                                         "header, got 6"),
              std::string::npos)
        << e.what();
  }
}

// Raw counts with a numeric factor (an MPU-6050 at +-2 g and +-250 deg/s,
// millis() stamps): the calibration is that of the SI log to the rounding
// of the counts.
TEST_F(LogFormatTest, RawCountsWithNumericFactorsCalibrate) {
  const double acc_lsb = kG / 16384.0, gyro_lsb = M_PI / 180.0 / 131.0;
  WriteLog("arduino.csv", "ms,AcX,AcY,AcZ,Tmp,GyX,GyY,GyZ", [&](int k) {
    char line[256];
    const Eigen::Vector3d a = (si_.acc[k] / acc_lsb).array().round();
    const Eigen::Vector3d g = (si_.gyro[k] / gyro_lsb).array().round();
    std::snprintf(line,
                  sizeof line,
                  "%.0f,%.0f,%.0f,%.0f,%d,%.0f,%.0f,%.0f",
                  std::round(si_.t[k] * 1e3),
                  a.x(),
                  a.y(),
                  a.z(),
                  7000 + k % 5,
                  g.x(),
                  g.y(),
                  g.z());
    return std::string(line);
  });
  ASSERT_EQ(CalibrateError("data:\n  path: sim.csv\n" + SimulationSection() +
                           "output: {path: si.yaml}\n"),
            "");
  const std::string config =
      "data:\n  path: arduino.csv\n"
      "  columns: {t: ms, ax: AcX, ay: AcY, az: AcZ, gx: GyX, gy: GyY, gz: GyZ}\n"
      "  units: {time: ms, accelerometer: 0.000598550415039062, gyroscope: 0.000133231240610}\n" +
      SimulationSection() + "output: {path: counts.yaml}\n";
  ASSERT_EQ(CalibrateError(config), "");
  const ConfigNode si = ConfigNode::LoadFile(dir_ + "/si.yaml");
  const ConfigNode counts = ConfigNode::LoadFile(dir_ + "/counts.yaml");
  const Eigen::Matrix3d d_si = si.Section("parameters")
                                   .Section("accelerometer")
                                   .GetMatrix3("gain_misalignment", Eigen::Matrix3d::Zero());
  const Eigen::Matrix3d d_counts = counts.Section("parameters")
                                       .Section("accelerometer")
                                       .GetMatrix3("gain_misalignment", Eigen::Matrix3d::Zero());
  const Eigen::Matrix3d se = si.Section("standard_errors")
                                 .Section("accelerometer")
                                 .GetMatrix3("gain_misalignment", Eigen::Matrix3d::Zero());
  // The counts' rounding (0.0006 m/s^2, 1e-4 rad/s) is 2 % of the noise:
  // the estimates agree to a small fraction of their standard errors.
  EXPECT_LT(((d_si - d_counts).array() / se.array().max(1e-12)).abs().maxCoeff(), 0.1);
  // The result repeats the factors as configured, for `apply`.
  EXPECT_NE(ReadFile(dir_ + "/counts.yaml").find("0.000598550415039062"), std::string::npos);
  // A factor that is no number is refused with the choices.
  const std::string bad =
      CalibrateError("data:\n  path: arduino.csv\n  units: {accelerometer: counts}\n" +
                     SimulationSection() + "output: {path: counts.yaml}\n");
  EXPECT_NE(bad.find("key 'data.units.accelerometer': unknown unit 'counts'; expected m/s^2, g, "
                     "or a positive number"),
            std::string::npos)
      << bad;
}

}  // namespace
}  // namespace pemcal
