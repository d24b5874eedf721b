// No bundled log clips (docs/model.md, "Clipped sensors (saturation)"):
// every real log in data/ that a shipped config calibrates, read as that
// config reads it (its data section, its rest detector and saturation
// options), and the saturation detector (framework/saturation.h) run on it
// as the set-up runs it (all rests of every part). The mirror: one of those
// logs with a gyroscope axis clipped is found, sample for sample.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "framework/sequence.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/magnetometer/magnetometer_plugin.h"

namespace pemcal {
namespace {

struct Loaded {
  std::shared_ptr<Sequence> log;
  accgyro::AccGyroConfig config;
};

// The log a config reads (or `log_path` instead) and its accgyro options
// (the magnetometer model's inertial part for a magnetometer config).
Loaded Load(const std::string& config_path, const std::optional<std::string>& log_path) {
  const ConfigNode cfg = ConfigNode::LoadFile(config_path);
  const LoadOptions load = ParseDataOptions(cfg.Section("data"));
  Loaded out;
  out.log = std::make_shared<Sequence>(
      LoadSequence(ParseDataPath(cfg.Section("data"), config_path, log_path), load));
  const ModelChoice model = ParseModelSection(cfg.Section("model"));
  if (const auto* c = dynamic_cast<const accgyro::AccGyroConfig*>(model.config.get())) {
    out.config = *c;
  } else if (const auto* m = dynamic_cast<const magnetometer::MagConfig*>(model.config.get())) {
    out.config = m->inertial;
  } else {
    ADD_FAILURE() << config_path << ": model " << model.name;
  }
  return out;
}

// The longest run of one held value in the rests, per axis (0-2 the
// accelerometer, 3-5 the gyroscope): the detector checks an axis only where
// it is below min_run (framework/saturation.h).
std::vector<int> LongestHeldAtRest(const Sequence& seq, const std::vector<SampleRange>& rests) {
  std::vector<int> out;
  for (const std::vector<Vec3<double>>* v : {&seq.acc, &seq.gyro}) {
    for (int axis = 0; axis < 3; ++axis) {
      int longest = 0;
      for (const SampleRange& r : rests) {
        for (int k = r.begin, run = 0; k < r.end; ++k) {
          run = k > r.begin && (*v)[k][axis] == (*v)[k - 1][axis] ? run + 1 : 1;
          longest = std::max(longest, run);
        }
      }
      out.push_back(longest);
    }
  }
  return out;
}

// With the shipped options (min_run 3) the detector checks no axis of these
// logs: each axis's rests hold one value for 3 samples or more somewhere
// (measured 3-15: quantised readings over rests of seconds), so nothing is
// found, and a clip would not be either. With min_run 16, above every
// one of those runs, every axis is checked, and no log clips.
constexpr int kMinRunAboveRests = 16;

TEST(BundledLogsSaturation, NoBundledLogClips) {
  struct Case {
    const char* config;
    std::optional<std::string> log;  // none: the config's data.path
  };
  const Case cases[] = {
      {"configs/accgyro.yaml", std::nullopt},  // MPU-9150 imu0
      {"configs/accgyro_joint.yaml", std::nullopt},
      {"configs/accgyro_robust.yaml", std::nullopt},
      {"configs/real/mpu9150_imu1.yaml", std::nullopt},
      {"configs/real/mpu9150_imu2.yaml", std::nullopt},
      {"configs/real/mpu9150_imu3.yaml", std::nullopt},
      {"configs/real/mpu9150_imu4.yaml", std::nullopt},
      {"configs/real/xsens.yaml", std::nullopt},
      {"configs/real/imucal_ferraris.yaml", std::nullopt},
      {"configs/real/broad_default.yaml", std::nullopt},  // BROAD 01
      {"configs/magnetometer.yaml", std::nullopt},        // BROAD 01
      {"configs/magnetometer.yaml", "data/broad/07_undisturbed_fast_rotation_B.csv"},
      {"configs/magnetometer.yaml", "data/broad/33_disturbed_attached_magnet_2cm.csv"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.config) + (c.log ? " on " + *c.log : ""));
    Loaded loaded = Load(c.config, c.log);
    ASSERT_GT(loaded.log->size(), 1000);
    EXPECT_EQ(loaded.config.saturation.min_run, 3);  // detection on, at its default
    const accgyro::AccGyroSetup shipped = accgyro::SetUpAccGyro(loaded.config, loaded.log);
    ASSERT_GE(shipped.rests.size(), 1u);
    EXPECT_EQ(shipped.acc_saturation.count(), 0);
    EXPECT_EQ(shipped.gyro_saturation.count(), 0);
    for (const int held : LongestHeldAtRest(*loaded.log, shipped.rests)) {
      EXPECT_GE(held, 3);                  // not checked at min_run 3
      EXPECT_LT(held, kMinRunAboveRests);  // checked at 16
    }
    loaded.config.saturation.min_run = kMinRunAboveRests;
    const accgyro::AccGyroSetup checked = accgyro::SetUpAccGyro(loaded.config, loaded.log);
    EXPECT_EQ(checked.acc_saturation.count(), 0);
    EXPECT_EQ(checked.gyro_saturation.count(), 0);
  }
}

// The mirror: the Xsens log (turns up to 6.34 rad/s) with its gyroscope's x
// axis clipped at half its largest value, detected with min_run 16: every
// sample at the clip is found, and nothing else.
TEST(BundledLogsSaturation, AClippedBundledLogIsFound) {
  Loaded loaded = Load("configs/real/xsens.yaml", std::nullopt);
  Sequence& seq = *loaded.log;
  double peak = 0;
  for (const auto& g : seq.gyro) peak = std::max(peak, g[0]);
  const double level = 0.5 * peak;
  int expected = 0;
  for (auto& g : seq.gyro) {
    expected += g[0] >= level;
    g[0] = std::min(g[0], level);
  }
  ASSERT_GT(expected, kMinRunAboveRests);
  loaded.config.saturation.min_run = kMinRunAboveRests;
  const accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(loaded.config, loaded.log);
  EXPECT_EQ(setup.gyro_saturation.count(), expected);
  EXPECT_EQ(setup.acc_saturation.count(), 0);
  ASSERT_EQ(setup.gyro_saturation.levels.size(), 1u);
  EXPECT_EQ(setup.gyro_saturation.levels[0].axis, 0);
  EXPECT_EQ(setup.gyro_saturation.levels[0].level, level);
}

}  // namespace
}  // namespace pemcal
