// The ready-made logger mappings of docs/loggers.md, as printed there: every
// YAML block of the page that names a file under data/loggers/ is read with
// the `data` section it shows, and the file's samples must be those of
// data/loggers/reference_si.csv (times counted from the first row), to the
// resolution the file is written with. A wrong column name, unit or factor
// on the page fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "framework/error.h"

namespace pemcal {
namespace {

std::vector<std::string> YamlBlocks(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> blocks;
  std::string line, block;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!inside && line == "```yaml") {
      inside = true;
      block.clear();
    } else if (inside && line == "```") {
      inside = false;
      blocks.push_back(block);
    } else if (inside) {
      block += line + "\n";
    }
  }
  return blocks;
}

// Half the step of the numbers in each file (m/s^2, rad/s); 1e-6 for the
// files written with six decimals in SI (or finer).
struct Resolution {
  double acc = 1e-6, gyro = 1e-6;
};
Resolution ResolutionOf(const std::string& path) {
  if (path.find("arduino_mpu6050") != std::string::npos) {
    return {0.5 * 9.80665 / 16384.0, 0.5 * M_PI / 180.0 / 131.0};
  }
  return {};
}

TEST(LoggerMappings, EveryMappingOfTheDocsReadsItsFileAsTheReference) {
  const Sequence reference = LoadSequence("data/loggers/reference_si.csv", LoadOptions{});
  ASSERT_EQ(reference.size(), 16);
  int checked = 0;
  for (const std::string& block : YamlBlocks("docs/loggers.md")) {
    const ConfigNode cfg = ConfigNode::LoadString(block, "docs/loggers.md");
    const ConfigNode data = cfg.Section("data");
    const std::string path = data.GetString("path", "");
    if (path.rfind("data/loggers/", 0) != 0) continue;  // the generic example
    SCOPED_TRACE(path);
    const LoadOptions load = ParseDataOptions(data);
    cfg.Finish();  // no key of the page is unknown
    const Sequence log = LoadSequence(path, load);
    ASSERT_EQ(log.size(), reference.size());
    const Resolution res = ResolutionOf(path);
    for (int k = 0; k < log.size(); ++k) {
      EXPECT_NEAR(log.Elapsed(k), reference.t[k], 1e-6) << "row " << k;
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(log.acc[k][i], reference.acc[k][i], res.acc) << "row " << k << " axis " << i;
        EXPECT_NEAR(log.gyro[k][i], reference.gyro[k][i], res.gyro) << "row " << k << " axis " << i;
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, 4);  // Android, iPhone, ROS, Arduino
}

// The mirror of a mapping: the same files read without it are refused with
// the header's names and the key to set, never read with other columns.
TEST(LoggerMappings, WithoutTheMappingTheFilesAreRefused) {
  for (const char* path : {"data/loggers/android.csv",
                           "data/loggers/ros_imu.csv",
                           "data/loggers/arduino_mpu6050.csv",
                           "data/loggers/iphone.csv"}) {
    try {
      LoadSequence(path, LoadOptions{});
      ADD_FAILURE() << path << " was read without data.columns";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("data.columns"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace pemcal
