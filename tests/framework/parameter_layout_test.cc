// ParameterLayout's free entries and their step groups, and BlockTable's
// layout of a table with model and noise blocks.
#include "framework/parameter_layout.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "framework/block_table.h"

namespace pemcal {
namespace {

inline constexpr const char* kGain = "sensor.gain";
inline constexpr const char* kNoise = "sensor.noise_log_sd";
inline constexpr const char* kBias = "sensor.bias";
inline constexpr BlockSpec kBlocks[] = {
    {kGain, 2, 2, "", "gain"},
    {kNoise, 2, 1, "log(unit)", "noise", BlockKind::kNoise},
    {kBias, 2, 1, "unit", "bias"},
};

TEST(ParameterLayoutTest, FreeEntryGroupsMarkTheNoiseBlocksEntries) {
  const BlockTable table(kBlocks);
  ParameterLayout layout =
      table.Layout(Eigen::VectorXd::Zero(TotalSize(kBlocks)), {kGain, kNoise, kBias});
  ASSERT_TRUE(layout.Find(kNoise) && layout.Find(kNoise)->noise);
  EXPECT_FALSE(layout.Find(kGain)->noise);
  EXPECT_FALSE(layout.Find(kBias)->noise);
  // Gain with its lower-left entry held: 3 + 2 + 2 free entries, in block order.
  ASSERT_TRUE(layout.SetEntryMask(kGain, {1, 1, 0, 1}));
  EXPECT_EQ(layout.FreeEntryGroups(), (std::vector<int>{0, 0, 0, 1, 1, 0, 0}));
  EXPECT_EQ(layout.FreeEntryGroups().size(), layout.FreeIndices().size());
  // A fixed noise block leaves no group 1.
  ASSERT_TRUE(layout.SetFree(kNoise, false));
  EXPECT_EQ(layout.FreeEntryGroups(), (std::vector<int>{0, 0, 0, 0, 0}));
}

TEST(ParameterLayoutTest, BlocksAreModelBlocksUnlessDeclaredNoise) {
  ParameterLayout layout;
  layout.Add("a", 1, 1, Eigen::VectorXd::Zero(1), "", "", true);
  layout.Add("b", 1, 1, Eigen::VectorXd::Zero(1), "", "", true, true);
  EXPECT_EQ(layout.FreeEntryGroups(), (std::vector<int>{0, 1}));
}

}  // namespace
}  // namespace pemcal
