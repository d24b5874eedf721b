// Cost of one prediction-error evaluation as a function of the log length N.
//
// Log: the poster profile (testing::PosterSimulation, 100 Hz) repeated as
// often as needed and cut at exactly N samples, so that every case filters
// the same kind of motion. Parameters: D and b_a free (12); + b_g (15);
// + b_g and G (21, D upper triangular); + b_g, G and the four noise blocks
// (33). Evaluated at the true D, b_a and the rest estimates of the rest.
//
//   BM_Cost             one EKF pass in double, cost only
//   BM_Gradient         cost + gradient, forward autodiff (ceres::Jet)
//   BM_GradientFisher   cost + gradient + Fisher information (FisherSink)
//   BM_GradientFisherTwoThreads  the same with the passes on two threads
//                       (framework/lockstep_gram.h); wall time
//   BM_NumericGradient  cost + central-difference gradient (1 + 2n passes)
//
// Arguments: samples (N) and params (free parameters). Counters:
//   items_per_second  samples filtered per second (per evaluation, not per pass)
//   time_per_sample   time of one evaluation / N (seconds, SI prefix)
//   heap_allocs       heap allocations of one evaluation
//   heap_peak_B       peak heap above its level before that evaluation (bytes);
//                     flat in N shows the evaluation is O(1) in memory
//   passes            filter passes per evaluation
//
// Filter one N with --benchmark_filter='/samples:1000000/' to measure, e.g.,
// the process's maximum RSS (/usr/bin/time -v) at that N alone. With
// --benchmark_repetitions=K a "min" row is reported besides mean and median.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <memory>
#include <utility>

// framework/prediction_error_cost.h uses SampleRange without including its
// header, so that header has to come first.
#include "bench/alloc_counter.h"
#include "framework/autodiff_objective.h"
#include "framework/numeric_diff_objective.h"
#include "framework/sequence.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct Problem {
  std::shared_ptr<const Sequence> log;
  accgyro::AccGyroSetup setup;
  std::shared_ptr<accgyro::AccGyroCost> cost;
  Eigen::VectorXd x;  ///< free parameters at the truth
};

int SamplesPerProfile(const accgyro::SimulationOptions& sim) {
  // The simulator rounds every segment to whole steps the same way.
  const double dt = 1.0 / sim.sample_rate_hz;
  int n = 0;
  for (const auto& seg : sim.profile) {
    n += std::max(1, static_cast<int>(std::lround(seg.duration_s / dt)));
  }
  return n;
}

// Problems are built once per (samples, params) and shared by the cases;
// building the 10^6-sample log takes about a second.
const Problem& GetProblem(int samples, int num_free) {
  static std::map<std::pair<int, int>, std::unique_ptr<Problem>> cache;
  auto& slot = cache[{samples, num_free}];
  if (slot) return *slot;

  accgyro::SimulationOptions sim = testing::PosterSimulation();
  const int per_profile = SamplesPerProfile(sim);
  sim.repeat = (samples + per_profile - 1) / per_profile;
  accgyro::SimulatedTruth truth;
  auto log = std::make_shared<Sequence>(accgyro::Simulate(sim, 1, &truth));
  log->t.resize(samples);
  log->acc.resize(samples);
  log->gyro.resize(samples);
  log->parts = {{0, samples}};

  accgyro::AccGyroConfig config;
  config.gravity = sim.gravity;
  // 12: D, b_a. 15: + b_g. 21: + b_g, G (D upper triangular, the frame
  // gauge: configs/real/xsens.yaml's scope). 33: + the four noise blocks
  // (configs/accgyro_joint.yaml's scope).
  if (num_free >= 15) config.free.push_back("gyroscope.bias");
  if (num_free >= 21) config.free.push_back("gyroscope.gain_misalignment");
  if (num_free >= 33) {
    for (const char* block : {"accelerometer.noise_log_sd",
                              "accelerometer.noise_cholesky_offdiag",
                              "gyroscope.noise_log_sd",
                              "gyroscope.noise_cholesky_offdiag"}) {
      config.free.push_back(block);
    }
  }

  auto p = std::make_unique<Problem>();
  p->log = log;
  p->setup = accgyro::SetUpAccGyro(config, p->log);
  p->cost = std::make_shared<accgyro::AccGyroCost>(p->setup.filter);
  // Fixed entries (b_g with 12 free) keep the rest estimate of the set-up.
  p->x =
      p->setup.layout.FreeValues(accgyro::PackTheta(truth.gain, truth.acc_bias, truth.gyro_bias));
  slot = std::move(p);
  return *slot;
}

enum class Kind { kCost, kGradient, kGradientFisher, kGradientFisherTwoThreads, kNumericGradient };

void RunEvaluation(benchmark::State& state, Kind kind) {
  const int samples = static_cast<int>(state.range(0));
  const int num_free = static_cast<int>(state.range(1));
  const Problem& p = GetProblem(samples, num_free);
  std::unique_ptr<Objective> objective;
  if (kind == Kind::kNumericGradient) {
    objective =
        std::make_unique<NumericDiffObjective<accgyro::AccGyroCost>>(p.cost, p.setup.layout);
  } else {
    objective = std::make_unique<AutoDiffObjective<accgyro::AccGyroCost>>(p.cost, p.setup.layout);
  }
  if (kind == Kind::kGradientFisherTwoThreads) objective->SetThreads(2);
  if (objective->NumParameters() != num_free) {
    state.SkipWithError("unexpected number of free parameters");
    return;
  }
  const bool want_gradient = kind != Kind::kCost;
  const bool want_fisher = kind == Kind::kGradientFisher || kind == Kind::kGradientFisherTwoThreads;

  double cost = 0.0;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd fisher;
  auto evaluate = [&] {
    objective->ForgetCache();  // time a whole pass, not the remembered last one
    return objective->Evaluate(
        p.x, &cost, want_gradient ? &gradient : nullptr, want_fisher ? &fisher : nullptr);
  };

  // One evaluation under the heap meter (outputs start empty, so their own
  // allocation is included: a constant).
  bench::HeapMeter meter;
  meter.Start();
  const bool ok = evaluate();
  const bench::HeapUse heap = meter.Stop();
  if (!ok) {
    state.SkipWithError("evaluation failed");
    return;
  }

  for (auto _ : state) {
    if (!evaluate()) {
      state.SkipWithError("evaluation failed");
      break;
    }
    benchmark::DoNotOptimize(cost);
    benchmark::ClobberMemory();
  }

  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples));
  // An inverted rate: seconds per sample, printed with an SI prefix (e.g. 2.5us).
  state.counters["time_per_sample"] = benchmark::Counter(
      samples, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["heap_allocs"] = static_cast<double>(heap.allocations);
  state.counters["heap_peak_B"] = static_cast<double>(heap.peak_bytes);
  state.counters["passes"] = kind == Kind::kNumericGradient ? 1 + 2 * num_free : 1;
}

void BM_Cost(benchmark::State& state) { RunEvaluation(state, Kind::kCost); }
void BM_Gradient(benchmark::State& state) { RunEvaluation(state, Kind::kGradient); }
void BM_GradientFisher(benchmark::State& state) { RunEvaluation(state, Kind::kGradientFisher); }
void BM_GradientFisherTwoThreads(benchmark::State& state) {
  RunEvaluation(state, Kind::kGradientFisherTwoThreads);
}
void BM_NumericGradient(benchmark::State& state) { RunEvaluation(state, Kind::kNumericGradient); }

void Sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"samples", "params"});
  for (int n : {1000, 10000, 100000, 1000000}) b->Args({n, 12});
  for (int p : {15, 21, 33}) b->Args({10000, p});
  b->Unit(benchmark::kMillisecond);
  // With --benchmark_repetitions, the fastest repetition is the least
  // disturbed by other load on the machine.
  b->ComputeStatistics(
      "min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
}

BENCHMARK(BM_Cost)->Apply(Sizes)->UseRealTime();
BENCHMARK(BM_Gradient)->Apply(Sizes)->UseRealTime();
BENCHMARK(BM_GradientFisher)->Apply(Sizes)->UseRealTime();
BENCHMARK(BM_GradientFisherTwoThreads)->Apply(Sizes)->UseRealTime();
BENCHMARK(BM_NumericGradient)->Apply(Sizes)->UseRealTime();

}  // namespace
}  // namespace pemcal

BENCHMARK_MAIN();
