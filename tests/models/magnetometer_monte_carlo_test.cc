// The Monte Carlo in the settings of Huang, Hendeby and Skog
// (tests/test_utils/magnetometer_study.h; docs/results.md, "Monte Carlo in
// the settings of Huang, Hendeby and Skog"): 50 simulated sensors (seeds
// 1-50, the first 50 of the documented 200-run study), each calibrated from
// its own log, and per free block the RMSE of the estimates against the
// root mean Fisher bound.
//
// The band of each ratio: were the estimates unbiased with the bound's
// variance, mean(e^2) / mean(var) over n squared errors has relative s.d.
// about sqrt(2 / n), so the ratio (its root) has s.d. 1 / sqrt(2 n); each
// ratio must lie within 3 of those s.d. of 1 (n = 150 for a 3-vector over
// 50 runs: +-0.17; 450 for D_m: +-0.10; 50 for the dip: +-0.30).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_utils/magnetometer_study.h"

namespace pemcal {
namespace {

TEST(MagnetometerMonteCarlo, HuangHendebySkogRatiosAreWithinTheirSamplingBand) {
  const testing::MagnetometerStudy study = testing::RunMagnetometerStudy(50, false);
  EXPECT_EQ(study.converged, 50);
  ASSERT_EQ(study.blocks.size(), 5u);
  // Measured (seeds 1-50): b_a 0.919, b_g 1.013, D_m 0.931, o_m 0.985,
  // dip 0.909 (200 runs: 1.03 / 0.93 / 1.00 / 1.02 / 1.05).
  for (const testing::MagnetometerStudyBlock& b : study.blocks) {
    const double ratio = b.rmse / b.bound;
    const double band = 3.0 / std::sqrt(2.0 * b.entries);
    RecordProperty(b.name, std::to_string(ratio));
    EXPECT_NEAR(ratio, 1.0, band) << b.name << ": RMSE " << b.rmse << ", bound " << b.bound
                                  << " over " << b.entries << " squared errors";
  }
  // Heading error of the filtered attitude against the simulation's:
  // measured 0.142 deg RMS over the 50 runs (0.142 over 200); at most 1.2x.
  EXPECT_LT(study.heading_rms_deg, 1.2 * 0.142);
  RecordProperty("heading_rms_deg", std::to_string(study.heading_rms_deg));
}

}  // namespace
}  // namespace pemcal
