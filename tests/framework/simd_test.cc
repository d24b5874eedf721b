// The AVX2 twins of the filter's hot functions (framework/simd.h) compute
// what the baseline code computes, to the bit: the cost, gradient, Fisher
// information and score outer product of every free-block set, with AVX2
// (passes of up to 36 lanes) and without (passes of up to 16), on one thread
// and on two. So a result does not depend on the machine's vector unit.
#include "framework/simd.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/lockstep_gram.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct Outputs {
  double cost = 0.0;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd fisher, scores;
};

Outputs Evaluate(const testing::SimulatedProblem& p, int threads) {
  AutoDiffObjective<accgyro::AccGyroCost> objective(p.cost, p.setup.layout);
  objective.SetThreads(threads);
  Eigen::VectorXd x = p.setup.layout.FreeValues();
  x.array() += 1e-3;  // off the truth: every derivative nonzero
  Outputs o;
  EXPECT_TRUE(objective.Evaluate(x, &o.cost, &o.gradient, &o.fisher));
  EXPECT_TRUE(objective.ScoreOuterProduct(x, &o.scores));
  return o;
}

// Restores the vector instructions in use at the end of a test.
struct RestoreAvx2 {
  bool was = simd::Avx2Enabled();
  ~RestoreAvx2() { simd::SetAvx2Enabled(was); }
};

TEST(Simd, SwitchingOffLimitsPassesToSixteenLanes) {
  RestoreAvx2 restore;
  EXPECT_FALSE(simd::SetAvx2Enabled(false));
  EXPECT_EQ(simd::MaxLanesPerPass(), 16);
  EXPECT_EQ(simd::SetAvx2Enabled(true), simd::Avx2Available());
  EXPECT_EQ(simd::MaxLanesPerPass(), simd::Avx2Available() ? 36 : 16);
}

TEST(Simd, Avx2TwinsComputeTheSameBitsAsTheBaseline) {
  if (!simd::Avx2Available()) {
    GTEST_SKIP() << "this CPU has no AVX2: only the baseline runs";
  }
  RestoreAvx2 restore;
  std::vector<std::string> free = {"accelerometer.gain_misalignment", "accelerometer.bias"};
  for (int blocks : {12, 21, 33}) {
    if (blocks == 21) {
      free.push_back("gyroscope.bias");
      free.push_back("gyroscope.gain_misalignment");
    }
    if (blocks == 33) {
      for (const char* b : {"accelerometer.noise_log_sd",
                            "accelerometer.noise_cholesky_offdiag",
                            "gyroscope.noise_log_sd",
                            "gyroscope.noise_cholesky_offdiag"}) {
        free.push_back(b);
      }
    }
    const testing::SimulatedProblem p = testing::PosterProblem(free, 5);
    for (int threads : {1, 2}) {
      simd::SetAvx2Enabled(false);
      const LanePlan narrow = PlanLanes(blocks, threads);
      const Outputs baseline = Evaluate(p, threads);
      ASSERT_TRUE(simd::SetAvx2Enabled(true));
      const LanePlan wide = PlanLanes(blocks, threads);
      const Outputs avx2 = Evaluate(p, threads);
      ASSERT_EQ(baseline.gradient.size(), blocks);
      ASSERT_GT(baseline.fisher.norm(), 0.0);
      // e.g. 33 parameters on one thread: three passes of 11 lanes against one of 33.
      if (threads == 1 && blocks > 16) {
        EXPECT_LT(wide.chunks(), narrow.chunks()) << blocks;
      }
      EXPECT_EQ(avx2.cost, baseline.cost) << blocks << " " << threads;
      EXPECT_TRUE(avx2.gradient == baseline.gradient) << blocks << " " << threads;
      EXPECT_TRUE(avx2.fisher == baseline.fisher) << blocks << " " << threads;
      EXPECT_TRUE(avx2.scores == baseline.scores) << blocks << " " << threads;
    }
  }
}

}  // namespace
}  // namespace pemcal
