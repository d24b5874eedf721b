// LockstepGram and PlanLanes (framework/lockstep_gram.h): the lanes of
// several passes meet in one sum G^T G; the split covers every parameter; a
// failing or disagreeing worker stops the evaluation without a deadlock; and
// every output of the autodiff objective is the same bits for any split and
// thread count, and equal to rounding to one pass carrying every lane.
#include "framework/lockstep_gram.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/fisher_sink.h"
#include "framework/score_sink.h"
#include "framework/sequence.h"
#include "framework/simd.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/accgyro/accgyro_plugin.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

TEST(PlanLanes, CoversEveryParameterOnceInChunksOfAtMostTheWidestWidth) {
  const std::vector<int> widths = {6, 12, 16, 24, 36};
  for (int max_lanes : {16, 36}) {
    for (int threads : {1, 2, 3}) {
      for (int n = 1; n <= kMaxAutoDiffParameters; ++n) {
        const LanePlan plan = PlanLanes(n, threads, max_lanes);
        ASSERT_GE(plan.chunks(), 1);
        EXPECT_LE(plan.width, max_lanes) << n;
        const auto width_at = std::find(widths.begin(), widths.end(), plan.width);
        ASSERT_TRUE(width_at != widths.end()) << n << " " << plan.width;
        int at = 0, smallest = n, largest = 0;
        for (int c = 0; c < plan.chunks(); ++c) {
          EXPECT_EQ(plan.first[c], at) << n;
          EXPECT_LE(plan.count[c], plan.width) << n;
          at += plan.count[c];
          smallest = std::min(smallest, plan.count[c]);
          largest = std::max(largest, plan.count[c]);
        }
        EXPECT_EQ(at, n);
        EXPECT_LE(largest - smallest, 1) << n;  // evenly spread
        const int t = std::min(threads, n / (max_lanes == 36 ? 7 : 6));
        const int fewest = (n + max_lanes - 1) / max_lanes;
        EXPECT_EQ(plan.chunks(), t >= 2 ? (fewest + t - 1) / t * t : fewest) << n;
        // The narrowest width that holds a chunk.
        EXPECT_TRUE(width_at == widths.begin() || largest > *(width_at - 1)) << n;
      }
    }
  }
  // The default follows the vector instructions in use (framework/simd.h).
  EXPECT_EQ(PlanLanes(33, 1).width, simd::Avx2Enabled() ? 36 : 12);
  EXPECT_EQ(PlanLanes(33, 1).chunks(), simd::Avx2Enabled() ? 1 : 3);
}

// Row r of event i (K_i rows), column j: a value that differs everywhere.
double Entry(int event, int r, int j) { return std::sin(1.0 + 0.37 * event + 1.3 * r + 0.71 * j); }
int RowsOf(int event) { return event % 3 == 0 ? 9 : event % 3 == 1 ? 1 : 3; }

// 1,000 events of 1, 3 and 9 rows (4,333 rows: more windows than buffers, so
// that every buffer is reused) by three workers owning columns 0-3, 4-8, 9-10.
Eigen::MatrixXd GramOfWorkers(int threads, int disagreeing_worker = -1) {
  const std::vector<int> first = {0, 4, 9}, count = {4, 5, 2};
  LockstepGram gram(11, 3, threads);
  const bool ok = gram.Run(first, count, [&](int c, LockstepGram::Writer* out) {
    for (int i = 0; i < 1000; ++i) {
      const int K = RowsOf(i) + (c == disagreeing_worker && i == 600 ? 1 : 0);
      double* block = out->Next(K);
      for (int j = 0; j < count[c]; ++j) {
        for (int r = 0; r < K; ++r) block[r * out->stride() + j] = Entry(i, r, first[c] + j);
      }
    }
    return true;
  });
  if (!ok) return Eigen::MatrixXd();
  return gram.Sum();
}

TEST(LockstepGram, SumsTheRowsOfEveryWorkerAsOneMatrix) {
  Eigen::MatrixXd G(0, 11);
  for (int i = 0; i < 1000; ++i) {
    const int K = RowsOf(i);
    G.conservativeResize(G.rows() + K, Eigen::NoChange);
    for (int r = 0; r < K; ++r) {
      for (int j = 0; j < 11; ++j) G(G.rows() - K + r, j) = Entry(i, r, j);
    }
  }
  ASSERT_GT(G.rows(), LockstepGram::kBuffers * LockstepGram::kWindowRows);
  const Eigen::MatrixXd expected = G.transpose() * G;
  const Eigen::MatrixXd one = GramOfWorkers(1);
  ASSERT_EQ(one.rows(), 11);
  // Sums of 4,333 products of entries below 1 in other orders: rounding only.
  EXPECT_LT((one - expected).cwiseAbs().maxCoeff(), 1e-11 * expected.cwiseAbs().maxCoeff());
  EXPECT_TRUE(one == one.transpose());
  for (int threads : {2, 3, 8}) EXPECT_TRUE(GramOfWorkers(threads) == one) << threads;
}

TEST(LockstepGram, WorkersThatDisagreeOrFailStopTheRunWithoutWaitingForever) {
  for (int threads : {1, 2, 3}) {
    for (int worker : {0, 1, 2}) {
      EXPECT_EQ(GramOfWorkers(threads, worker).size(), 0) << threads << " " << worker;
    }
    LockstepGram failing(2, 2, threads);
    EXPECT_FALSE(failing.Run({0, 1}, {1, 1}, [&](int c, LockstepGram::Writer* out) {
      for (int i = 0; i < 3000; ++i) {
        if (c == 1 && i == 2500) return false;
        double* rows = out->Next(3);
        for (int r = 0; r < 3; ++r) rows[r * out->stride()] = 1.0;
      }
      return true;
    }));
    LockstepGram throwing(2, 2, threads);
    EXPECT_THROW(throwing.Run({0, 1},
                              {1, 1},
                              [&](int c, LockstepGram::Writer* out) -> bool {
                                for (int i = 0; i < 3000; ++i) {
                                  if (c == 0 && i == 1700) throw std::runtime_error("worker");
                                  double* rows = out->Next(2);
                                  for (int r = 0; r < 2; ++r) rows[r * out->stride()] = 1.0;
                                }
                                return true;
                              }),
                 std::runtime_error);
  }
}

// Every output of the autodiff objective on the poster's protocol with
// `free` blocks at a point off the truth, with the given thread count.
struct Outputs {
  double cost = 0.0;
  Eigen::VectorXd gradient, gradient_alone;
  Eigen::MatrixXd fisher, scores;
};
Outputs EvaluateWith(const testing::SimulatedProblem& p, int threads) {
  AutoDiffObjective<accgyro::AccGyroCost> objective(p.cost, p.setup.layout);
  objective.SetThreads(threads);
  Eigen::VectorXd x = p.setup.layout.FreeValues();
  x.array() += 1e-3;
  Outputs o;
  double cost_alone;
  EXPECT_TRUE(objective.Evaluate(x, &o.cost, &o.gradient, &o.fisher));
  EXPECT_TRUE(objective.Evaluate(x, &cost_alone, &o.gradient_alone, nullptr));
  EXPECT_EQ(cost_alone, o.cost);
  EXPECT_TRUE(objective.ScoreOuterProduct(x, &o.scores));
  return o;
}

// One pass with all 21 lanes at width 24 (no split), as a reference.
Outputs OnePassOfEveryLane(const testing::SimulatedProblem& p) {
  constexpr int N = 24;
  Eigen::VectorXd x = p.setup.layout.FreeValues();
  x.array() += 1e-3;
  const Eigen::VectorXd theta = p.setup.layout.Expand(x);
  const std::vector<int> free = p.setup.layout.FreeIndices();
  const int n = static_cast<int>(free.size());
  std::vector<Dual<N>> th(theta.size());
  for (int i = 0; i < theta.size(); ++i) th[i] = Dual<N>(theta[i]);
  for (int j = 0; j < n; ++j) th[free[j]].v[j] = 1.0;
  Outputs o;
  for (bool fisher : {true, false}) {
    LockstepGram gram(n, 1, 1);
    Dual<N> V;
    EXPECT_TRUE(gram.Run({0}, {n}, [&](int, LockstepGram::Writer* out) {
      if (fisher) {
        FisherSink<N> sink(out);
        return p.cost->Evaluate(th.data(), &V, sink);
      }
      ScoreSink<N> sink(out);
      return p.cost->Evaluate(th.data(), &V, sink);
    }));
    (fisher ? o.fisher : o.scores) = gram.Sum();
    if (fisher) {  // the score pass sees every sample (no held runs): another cost
      o.cost = V.a;
      o.gradient = V.v.head(n);
    }
  }
  return o;
}

TEST(LockstepGram, AutoDiffOutputsAreTheSameBitsForAnySplitAndThreadCount) {
  std::vector<std::string> free = {"accelerometer.gain_misalignment", "accelerometer.bias"};
  for (int blocks : {12, 15, 21, 33}) {
    if (blocks == 15) free.push_back("gyroscope.bias");
    if (blocks == 21) free.push_back("gyroscope.gain_misalignment");
    if (blocks == 33) {
      for (const char* b : {"accelerometer.noise_log_sd",
                            "accelerometer.noise_cholesky_offdiag",
                            "gyroscope.noise_log_sd",
                            "gyroscope.noise_cholesky_offdiag"}) {
        free.push_back(b);
      }
    }
    const testing::SimulatedProblem p = testing::PosterProblem(free, 8);
    const Outputs one = EvaluateWith(p, 1);
    ASSERT_EQ(one.gradient.size(), blocks);
    ASSERT_GT(one.fisher.norm(), 0.0);
    EXPECT_TRUE(one.gradient_alone == one.gradient) << blocks;
    // Without AVX2, 12 and 15 lanes: one pass with one thread, two with
    // more (widths 6 and 12 against 12 and 16); 21 and 33: two and three
    // passes. With AVX2 one pass of 12, 16, 24 or 36 lanes on one thread;
    // on more, 12 parameters stay one pass and the others take two (widths
    // 12 and 24) or three.
    for (int threads : {2, 3}) {
      const Outputs many = EvaluateWith(p, threads);
      EXPECT_EQ(many.cost, one.cost) << blocks << " " << threads;
      EXPECT_TRUE(many.gradient == one.gradient) << blocks << " " << threads;
      EXPECT_TRUE(many.fisher == one.fisher) << blocks << " " << threads;
      EXPECT_TRUE(many.scores == one.scores) << blocks << " " << threads;
    }
    if (blocks == 21) {
      // One 24-lane pass: with AVX2 the same bits (it is the default plan's
      // width there); without, it is compiled without the flattening of the
      // narrow widths (framework/ekf.h) and may round differently in the
      // last bits.
      const Outputs whole = OnePassOfEveryLane(p);
      EXPECT_EQ(whole.cost, one.cost);
      auto relative = [](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
      };
      EXPECT_LT(relative(whole.gradient, one.gradient), 1e-14);
      EXPECT_LT(relative(whole.fisher, one.fisher), 1e-14);
      EXPECT_LT(relative(whole.scores, one.scores), 1e-14);
      std::printf("one 24-lane pass against two of 12: relative differences %.1e %.1e %.1e\n",
                  relative(whole.gradient, one.gradient),
                  relative(whole.fisher, one.fisher),
                  relative(whole.scores, one.scores));
    }
  }
}

}  // namespace
}  // namespace pemcal
