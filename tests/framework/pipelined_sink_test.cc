// PipelinedSink (framework/pipelined_sink.h) and the thread count of the
// automatic differentiation: the inner sink sees the same calls in the same
// order, and every output of an evaluation is the same bits for 1, 2 or 3
// threads.
#include "framework/pipelined_sink.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "framework/sequence.h"

#include "framework/autodiff_objective.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// Records what it receives: (k, value of e[0], filter or auxiliary).
struct RecordingSink {
  struct Call {
    int k;
    double e0;
    int kind;  // 0 filter (M = 2), 1 filter of another size (M = 1), 2 auxiliary
    bool operator==(const Call& o) const { return k == o.k && e0 == o.e0 && kind == o.kind; }
  };
  std::vector<Call> calls;
  void operator()(int k, const Innovation<double, 2>& inn) { calls.push_back({k, inn.e[0], 0}); }
  void operator()(int k, const Innovation<double, 1>& inn) { calls.push_back({k, inn.e[0], 1}); }
  template <int M>
  void Auxiliary(int k, const Innovation<double, M>& inn) {
    calls.push_back({k, inn.e[0], 2});
  }
};

// An innovation with every member set, e[0] = e0 (the sink copies all of it).
template <int M>
Innovation<double, M> Make(double e0) {
  Innovation<double, M> inn;
  inn.e.setConstant(1.0);
  inn.e[0] = e0;
  inn.S.setIdentity();
  inn.L.setIdentity();
  inn.whitened = inn.e;
  inn.mahalanobis2 = inn.e.squaredNorm();
  inn.log_det_S = 0.0;
  return inn;
}

// The order of the calls, with counts around the chunk size (64) and ring
// (4 chunks), innovations of another size in between, and auxiliary terms.
std::vector<RecordingSink::Call> Feed(bool threaded, int n) {
  RecordingSink inner;
  {
    PipelinedSink<RecordingSink, double, 2> pipe(&inner, threaded);
    for (int k = 0; k < n; ++k) {
      pipe(k, Make<2>(0.5 * k));
      if (k % 97 == 5) pipe(k, Make<1>(-k));  // another size: passed on in order
    }
    for (int k = 0; k < 3; ++k) {
      pipe.Auxiliary(n + k, Make<1>(100.0 + k));
    }
  }  // drained and stopped here
  return inner.calls;
}

TEST(PipelinedSink, PassesEveryCallOnInOrder) {
  for (int n : {0, 1, 63, 64, 65, 256, 257, 1000}) {
    const auto direct = Feed(false, n);
    const auto piped = Feed(true, n);
    ASSERT_EQ(direct.size(), static_cast<std::size_t>(n + (n + 91) / 97 + 3)) << n;
    EXPECT_TRUE(piped == direct) << n;
  }
}

TEST(PipelinedSink, StoppingEarlyDrainsWithoutDeadlock) {
  // An evaluation that fails mid-way destroys the pipeline with a partial
  // chunk queued: the destructor passes it on and joins.
  RecordingSink inner;
  {
    PipelinedSink<RecordingSink, double, 2> pipe(&inner, true);
    for (int k = 0; k < 300; ++k) {
      pipe(k, Make<2>(k));
    }
  }
  ASSERT_EQ(inner.calls.size(), 300u);
  EXPECT_EQ(inner.calls.back().k, 299);
}

// cost, gradient, Fisher information and score outer product on the
// poster's protocol with `free` blocks, with the given thread count.
struct Outputs {
  double cost = 0.0;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd fisher, scores;
};
Outputs EvaluateWith(const std::vector<std::string>& free, int threads) {
  const testing::SimulatedProblem p = testing::PosterProblem(free, 8);
  const accgyro::AccGyroSetup& setup = p.setup;
  const auto& cost = p.cost;
  AutoDiffObjective<accgyro::AccGyroCost> objective(cost, setup.layout);
  objective.SetThreads(threads);
  Eigen::VectorXd x = setup.layout.FreeValues();
  x.array() += 1e-3;
  Outputs o;
  EXPECT_TRUE(objective.Evaluate(x, &o.cost, &o.gradient, &o.fisher));
  EXPECT_TRUE(objective.ScoreOuterProduct(x, &o.scores));
  return o;
}

TEST(PipelinedSink, EveryOutputIsTheSameBitsForAnyThreadCount) {
  std::vector<std::string> free = {"accelerometer.gain_misalignment", "accelerometer.bias",
                                   "gyroscope.bias", "gyroscope.gain_misalignment"};
  for (int blocks : {21, 33}) {  // lane widths 24 and 36: both pipelined
    if (blocks == 33) {
      for (const char* b : {"accelerometer.noise_log_sd", "accelerometer.noise_cholesky_offdiag",
                            "gyroscope.noise_log_sd", "gyroscope.noise_cholesky_offdiag"}) {
        free.push_back(b);
      }
    }
    const Outputs one = EvaluateWith(free, 1);
    ASSERT_EQ(one.gradient.size(), blocks);
    ASSERT_GT(one.fisher.norm(), 0.0);
    for (int threads : {2, 3}) {
      const Outputs many = EvaluateWith(free, threads);
      EXPECT_EQ(many.cost, one.cost) << threads;
      EXPECT_TRUE(many.gradient == one.gradient) << threads;
      EXPECT_TRUE(many.fisher == one.fisher) << threads;
      EXPECT_TRUE(many.scores == one.scores) << threads;
    }
  }
}

}  // namespace
}  // namespace pemcal
