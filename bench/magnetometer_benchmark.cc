// The magnetometer model in the simulation settings of Huang, Hendeby and
// Skog, "Joint magnetometer-IMU calibration" (2025), and its hand-held
// variant (tests/test_utils/magnetometer_study.h describes both).
//
//   build/bench/magnetometer_benchmark --study RUNS huang|handheld
//     prints, per block, the RMSE over runs and entries against the root
//     mean Fisher bound, and the heading error of the filtered attitude
//   build/bench/magnetometer_benchmark --dump SEED
//     prints the experiment YAML of one sensor of the study (simulate and
//     calibrate it with the pemcal program to look at one run)
//   build/bench/magnetometer_benchmark [Google Benchmark flags]
//     BM_MagnetometerBatch: 30 simulated sensors, one after another (two
//     threads each) or two at a time (one thread each)
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/pemcal/commands.h"
#include "tests/test_utils/magnetometer_study.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

int Study(int runs, bool handheld) {
  const testing::MagnetometerStudy study = testing::RunMagnetometerStudy(runs, handheld);
  std::printf("%s: %d runs (seeds 1..%d), %d converged, %.2f s per calibration\n",
              handheld ? "hand-held" : "Huang-Hendeby-Skog",
              runs,
              runs,
              study.converged,
              study.seconds_per_calibration);
  std::printf("%-32s %12s %12s %7s\n", "block", "RMSE", "RM bound", "ratio");
  for (const testing::MagnetometerStudyBlock& b : study.blocks) {
    std::printf("%-32s %12.4g %12.4g %7.3f\n", b.name.c_str(), b.rmse, b.bound, b.rmse / b.bound);
  }
  std::printf("heading error of the filtered attitude, RMS over samples and runs: %.3f deg\n",
              study.heading_rms_deg);
  return 0;
}

// 30 sensors of the study (the simulation outside the timing), calibrated
// one after another with two threads each (workers = 1), or two at a time
// with one thread each (workers = 2: the sensors are independent, so the
// second core is better spent on a second sensor than inside one).
void BM_MagnetometerBatch(benchmark::State& state) {
  const std::string dir = testing::MakeTempDir("magnetometer_batch");
  const int sensors = static_cast<int>(state.range(0));
  const int workers = static_cast<int>(state.range(1));
  std::vector<std::string> configs;
  for (int s = 1; s <= sensors; ++s) {
    const std::string d = dir + "/" + std::to_string(s);
    std::filesystem::create_directories(d);
    configs.push_back(d + "/exp.yaml");
    std::ofstream(configs.back()) << testing::MagnetometerStudyExperiment(
        static_cast<std::uint64_t>(s), false);
    SimulateCommand({configs.back(), d + "/log.csv", std::nullopt, std::nullopt}, nullptr);
  }
  for (auto _ : state) {
    std::atomic<int> next{0};
    auto work = [&] {
      for (int i = next++; i < sensors; i = next++) {
        const CalibrationOutcome out = Calibrate(
            {configs[i], std::nullopt, std::nullopt, workers == 1 ? 2 : 1, std::nullopt}, nullptr);
        benchmark::DoNotOptimize(out.theta.data());
      }
    };
    std::vector<std::thread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_MagnetometerBatch)
    ->Args({30, 1})
    ->Args({30, 2})
    ->ArgNames({"sensors", "workers"})
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace pemcal

int main(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "--dump") == 0) {
    std::printf("%s",
                pemcal::testing::MagnetometerStudyExperiment(std::atoi(argv[2]), false).c_str());
    return 0;
  }
  if (argc >= 2 && std::strcmp(argv[1], "--study") == 0) {
    const int runs = argc >= 3 ? std::atoi(argv[2]) : 200;
    const bool handheld = argc >= 4 && std::strcmp(argv[3], "handheld") == 0;
    return pemcal::Study(runs, handheld);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
