// configs/accgyro.yaml on the simulated Ferraris-style profiles of
// scripts/motion_sweep.py (the same simulation configs and seeds; the
// lever-arm and clipped-gyroscope figures of docs/model.md): `pemcal
// simulate` writes a log and its truth, the log is clipped at +-range on
// every axis where a range is given (as a sensor with that range reads),
// and `calibrate configs/accgyro.yaml --data LOG` fits it. Per profile: the
// RMS over seeds of the largest error of D D^T (free of the frame gauge
// D -> D Q) and of b_a, the mean NIS, the misfit gate's verdicts and the
// blocks kept. Each figure is asserted at 1.2x the measured one (the
// script prints the same numbers: scripts/motion_sweep.py PROFILE ...).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// 11 turns of 90-360 deg putting gravity along +-x, +-y, +-z, `per_90deg`
// s per 90 deg, each followed by a 1.5 s rest (motion_sweep.py, ferraris).
std::string FerrarisProfile(double per_90deg) {
  const std::pair<const char*, int> turns[] = {{"x", 90},
                                               {"x", 90},
                                               {"x", 90},
                                               {"x", 90},
                                               {"y", 90},
                                               {"y", 180},
                                               {"y", 90},
                                               {"z", 360},
                                               {"y", 90},
                                               {"x", 360},
                                               {"z", 360}};
  std::ostringstream p;
  p << "[{rest: 3.0}";
  for (const auto& [axis, angle] : turns) {
    p << ", {turn: " << axis << ", angle_deg: " << angle
      << ", duration: " << per_90deg * angle / 90.0 << "}, {rest: 1.5}";
  }
  return p.str() + "]";
}

struct Profile {
  double rate_hz, per_90deg;
  const char* lever;
};
const Profile kFerraris102Fast{102.4, 0.25, "[0.03, 0.04, 0.02]"};
const Profile kFerraris100VeryFast{100, 0.2, "[0.05, -0.03, 0.04]"};
const Profile kFerraris50Fast{50, 0.3, "[0.03, 0.04, 0.02]"};

std::string SimulationConfig(const Profile& p, int seed) {
  std::ostringstream y;
  y << "data: {path: unused.csv}\n"
    << "model: {name: accgyro, gravity: 9.81,"
       " free: [accelerometer.gain_misalignment, accelerometer.bias]}\n"
    << "simulation:\n  seed: " << seed << "\n  sample_rate_hz: " << p.rate_hz
    << "\n  initial_orientation_deg: [3, -2, 10]\n  profile: " << FerrarisProfile(p.per_90deg)
    << "\n  turn_shape: smooth\n  lever_arm_m: " << p.lever
    << "\n  noise: {accelerometer_sigma: 0.03, gyroscope_sigma: 0.005}\n"
    << "  truth:\n    accelerometer: {gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],"
       " bias: [0, 0, 0]}\n"
    << "    gyroscope: {bias: [0.01, -0.02, 0.005], gain_misalignment: [[1.01, 0.004, -0.003],"
       " [-0.002, 0.99, 0.005], [0.003, -0.004, 1.015]]}\n"
    << "  random_truth: {gain_sigma: 0.03, acc_bias_sigma: 0.2, gyro_bias_sigma: 0.01}\n"
    << "output: {path: unused.yaml}\n";
  return y.str();
}

// The log's gyroscope columns (gx, gy, gz) clipped at +-range; the clipped
// value count.
int ClipGyroscope(const std::string& path, double range) {
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  std::ostringstream out;
  out << header << "\n";
  int count = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    for (int j = 4; j <= 6 && j < static_cast<int>(f.size()); ++j) {
      const double v = std::stod(f[j]);
      if (std::abs(v) <= range) continue;
      std::ostringstream c;
      c.precision(17);
      c << std::copysign(range, v);
      f[j] = c.str();
      ++count;
    }
    for (std::size_t j = 0; j < f.size(); ++j) out << (j ? "," : "") << f[j];
    out << "\n";
  }
  in.close();
  std::ofstream(path) << out.str();
  return count;
}

struct Sweep {
  double dd_rms = 0, ba_rms = 0, nis_min = 1e300, nis_max = 0;
  int logs = 0, converged = 0, good = 0, motion_noise_kept = 0, clipped = 0;
};

// configs/accgyro.yaml (face_value: with saturation detection off) on the
// profile's logs of seeds 1..seeds, the gyroscope clipped at +-gyro_range
// (0: not clipped).
Sweep RunSweep(const Profile& p, int seeds, double gyro_range, bool face_value) {
  const std::string dir = testing::MakeTempDir("motion_sweep");
  std::string config_text;
  {
    std::ifstream in("configs/accgyro.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    config_text = ss.str();
  }
  const std::string free_line = "  free: auto\n";
  EXPECT_NE(config_text.find(free_line), std::string::npos);
  if (face_value) {
    config_text.insert(config_text.find(free_line) + free_line.size(),
                       "  saturation: {min_run: 0}\n");
  }
  Sweep s;
  for (int seed = 1; seed <= seeds; ++seed) {
    const std::string base = dir + "/" + std::to_string(seed);
    std::ofstream(base + ".sim.yaml") << SimulationConfig(p, seed);
    SimulateCommand(
        {base + ".sim.yaml", base + ".csv", base + ".truth.yaml", static_cast<std::uint64_t>(seed)},
        nullptr);
    if (gyro_range > 0) s.clipped += ClipGyroscope(base + ".csv", gyro_range);
    CalibrateRequest request;
    request.config_path = "configs/accgyro.yaml";
    request.config_text = config_text;
    request.data_path = base + ".csv";
    request.require_output_path = false;
    request.write_files = false;
    const CalibrationOutcome out = Calibrate(request, nullptr);
    const ConfigNode result = ConfigNode::LoadString(out.result_yaml, "result");
    const ConfigNode truth = ConfigNode::LoadFile(base + ".truth.yaml");
    const ConfigNode est = result.Section("parameters").Section("accelerometer");
    const ConfigNode tru = truth.Section("parameters").Section("accelerometer");
    const Eigen::Matrix3d D = est.GetMatrix3("gain_misalignment", Eigen::Matrix3d::Zero());
    const Eigen::Matrix3d Dt = tru.GetMatrix3("gain_misalignment", Eigen::Matrix3d::Zero());
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
    const double dd = (D * D.transpose() - Dt * Dt.transpose()).cwiseAbs().maxCoeff();
    const double db =
        (est.GetVector("bias", zero, 3) - tru.GetVector("bias", zero, 3)).cwiseAbs().maxCoeff();
    s.dd_rms += dd * dd;
    s.ba_rms += db * db;
    const double nis = result.Section("diagnostics").GetDouble("mean_nis", 0, 0, 1e300);
    s.nis_min = std::min(s.nis_min, nis);
    s.nis_max = std::max(s.nis_max, nis);
    s.good += result.Section("diagnostics").Section("model_fit").GetString("verdict", "") == "good";
    const std::vector<std::string> kept =
        result.Section("model_selection").GetStringList("selected");
    s.motion_noise_kept +=
        std::count(kept.begin(), kept.end(), "accelerometer.motion_noise_log_sd");
    s.converged += CalibrationExitStatus(out) == 0;
    ++s.logs;
  }
  s.dd_rms = std::sqrt(s.dd_rms / s.logs);
  s.ba_rms = std::sqrt(s.ba_rms / s.logs);
  std::ostringstream figures;
  figures << "D D^T " << s.dd_rms << ", b_a " << s.ba_rms << ", mean NIS " << s.nis_min << "-"
          << s.nis_max << ", good " << s.good << " of " << s.logs << ", clipped " << s.clipped;
  ::testing::Test::RecordProperty("sweep_" + std::to_string(p.per_90deg) + "_" +
                                      std::to_string(gyro_range) + (face_value ? "_face" : ""),
                                  figures.str());
  std::filesystem::remove_all(dir);
  return s;
}

// Fast hand turns (90 deg per 0.25 s at 102.4 Hz, peak 12.6 rad/s, 5.4 cm
// lever arm): the cubic slopes of framework/local_slope.h follow them.
TEST(MotionSweepMonteCarlo, FastFerrarisTurnsAt102HzFitToTheNoise) {
  const Sweep s = RunSweep(kFerraris102Fast, 10, 0, false);
  // Measured (seeds 1-10): D D^T 0.00035, b_a 0.0018 m/s^2, mean NIS
  // 2.97-3.04, "good" and exit 0 on 10 of 10, the motion noise kept in none.
  EXPECT_EQ(s.converged, 10);
  EXPECT_EQ(s.good, 10);
  EXPECT_EQ(s.motion_noise_kept, 0);
  EXPECT_LT(s.dd_rms, 1.2 * 0.00035);
  EXPECT_LT(s.ba_rms, 1.2 * 0.0018);
  EXPECT_LT(s.nis_max, 1.2 * 3.04);
}

// Faster still: 90 deg in 0.2 s at 100 Hz (peak 15.7 rad/s); and 90 deg in
// 0.3 s at 50 Hz.
TEST(MotionSweepMonteCarlo, VeryFastAndLowRateFerrarisTurnsFitToTheNoise) {
  const Sweep fast = RunSweep(kFerraris100VeryFast, 3, 0, false);
  // Measured (seeds 1-3): mean NIS 3.00-3.08 (the line slopes of earlier
  // versions: 23.8-24.0), "good" on 3 of 3, D D^T 0.00047.
  EXPECT_EQ(fast.converged, 3);
  EXPECT_EQ(fast.good, 3);
  EXPECT_LT(fast.nis_max, 1.2 * 3.08);
  EXPECT_LT(fast.dd_rms, 1.2 * 0.00047);
  const Sweep slow = RunSweep(kFerraris50Fast, 3, 0, false);
  // Measured (seeds 1-3): D D^T 0.00063 (line slopes: 0.0025-0.0033).
  EXPECT_EQ(slow.converged, 3);
  EXPECT_LT(slow.dd_rms, 1.2 * 0.00063);
}

// The gyroscope clipped (framework/saturation.h): repaired, against taken at
// face value (detection off). Measured (seeds 1-3), repaired / face value:
//   ferraris102_fast at 8.73 rad/s: D D^T 0.00260 / 0.01835, b_a 0.0023 / 0.0903,
//     mean NIS 2.56-2.57 / 360.5-377.5
//   ferraris100_vfast at 8.73: 0.00318 / 0.01848, 0.0028 / 0.0545, NIS 2.61-2.65 / 1531-1676
//   ferraris100_vfast at 12:   0.00129 / 0.01675, 0.0020 / 0.0400, NIS 2.64-2.67 / 567-614
// Repaired: each figure below 1.2x its measured value; face value: above
// 1/1.2 of it, with the gate's "poor" on every log.
struct ClipCase {
  const Profile* profile;
  double range, dd, ba, dd_face, ba_face, nis_face_min;
};

TEST(MotionSweepMonteCarlo, ClippedGyroscopeIsRepaired) {
  const ClipCase cases[] = {{&kFerraris102Fast, 8.73, 0.00260, 0.0023, 0.01835, 0.0903, 360.5},
                            {&kFerraris100VeryFast, 8.73, 0.00318, 0.0028, 0.01848, 0.0545, 1531},
                            {&kFerraris100VeryFast, 12, 0.00129, 0.0020, 0.01675, 0.0400, 567}};
  for (const ClipCase& c : cases) {
    SCOPED_TRACE("at " + std::to_string(c.range) + " rad/s, D D^T " + std::to_string(c.dd));
    const Sweep repaired = RunSweep(*c.profile, 3, c.range, false);
    EXPECT_GT(repaired.clipped, 400);  // measured 429-594 clipped values over 3 logs
    EXPECT_EQ(repaired.converged, 3);
    EXPECT_EQ(repaired.good, 3);
    EXPECT_LT(repaired.dd_rms, 1.2 * c.dd);
    EXPECT_LT(repaired.ba_rms, 1.2 * c.ba);
    const Sweep face = RunSweep(*c.profile, 3, c.range, true);
    EXPECT_EQ(face.good, 0);
    EXPECT_GT(face.dd_rms, c.dd_face / 1.2);
    EXPECT_GT(face.ba_rms, c.ba_face / 1.2);
    EXPECT_GT(face.nis_min, c.nis_face_min / 1.2);
  }
}

}  // namespace
}  // namespace pemcal
