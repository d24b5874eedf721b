// Whole calibrations, end to end: `Calibrate()` as `pemcal calibrate` runs
// it (config parsing, CSV loading, rest detection, Gauss-Newton, the Fisher
// information at the estimate, diagnostics, result file), iteration log off.
//
//   BM_Calibrate_Sim21s_100Hz   simulated poster-protocol log, 21 s at 100 Hz
//                               (2,100 samples): 3 s rest, then one 360 deg
//                               turn of 4 s about x, y and z with 2 s rests
//   BM_Calibrate_RealLog        the bundled real log, configs/accgyro.yaml
//                               (paths rewritten into a temporary folder)
//   BM_Calibrate_OneHour_1kHz   one hour at 1 kHz (3.6 million samples, the
//                               poster profile repeated 225 times), measured
//                               once. OPT-IN: registered only when
//                               PEMCAL_BENCH_LONG=1 is set or when
//                               --benchmark_filter=... mentions "OneHour",
//                               so a default run stays short and skips nothing.
//   BM_Calibrate_OneHour_1kHz_FourBlocks  the same hour with D, b_a, b_g and G
//                               free (21 parameters), also opt-in.
//
// Argument: threads (1 or 2, `--threads`); wall time. Logs and configs are
// written once into a temporary folder (not timed) and
// removed at exit. Counters: samples, iterations, Fisher (curvature)
// evaluations and cost-only evaluations of the optimizer; items_per_second
// is samples per second of the whole calibration.
#include <benchmark/benchmark.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

namespace fs = std::filesystem;

std::vector<std::string>& TempDirs() {
  static std::vector<std::string> dirs;
  return dirs;
}

std::string NewTempDir(const std::string& tag) {
  const std::string dir = testing::MakeTempDir(tag);
  if (dir.empty()) throw Error("cannot create a temporary folder for " + tag);
  TempDirs().push_back(dir);
  return dir;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw Error(path + ": cannot write");
}

// A simulation + calibration config; the log path and result path are
// relative to the config's folder.
std::string SimulatedConfig(
    double rate_hz,
    int repeat,
    const std::string& profile,
    const std::string& free = "[accelerometer.gain_misalignment, accelerometer.bias]") {
  return "data:\n"
         "  path: sim.csv\n"
         "  units: {accelerometer: m/s^2, gyroscope: rad/s}\n"
         "model:\n"
         "  name: accgyro\n"
         "  gravity: 9.81\n"
         "  free: " +
         free +
         "\n"
         "simulation:\n"
         "  seed: 1\n"
         "  sample_rate_hz: " +
         std::to_string(rate_hz) +
         "\n"
         "  repeat: " +
         std::to_string(repeat) + "\n" + profile +
         "  noise: {accelerometer_sigma: 0.3, gyroscope_sigma: 0.1}\n"
         "  truth:\n"
         "    accelerometer:\n"
         "      gain_misalignment: [[1.05, 0.02, -0.03], [0.01, 0.96, 0.04], [-0.02, 0.03, 1.02]]\n"
         "      bias: [0.1, -0.2, 0.15]\n"
         "    gyroscope:\n"
         "      bias: [0.01, -0.02, 0.015]\n"
         "optimizer:\n"
         "  name: gauss_newton\n"
         "  derivatives: autodiff\n"
         "  max_iterations: 50\n"
         "output:\n"
         "  path: result.yaml\n";
}

// Writes the config and its simulated log into a new folder; returns the
// config path.
std::string PrepareSimulated(const std::string& tag,
                             double rate_hz,
                             int repeat,
                             const std::string& profile,
                             const std::string& free = "") {
  const std::string dir = NewTempDir(tag);
  const std::string config = dir + "/config.yaml";
  WriteText(config,
            free.empty() ? SimulatedConfig(rate_hz, repeat, profile)
                         : SimulatedConfig(rate_hz, repeat, profile, free));
  SimulateRequest sim;
  sim.config_path = config;
  sim.output_path = dir + "/sim.csv";
  SimulateCommand(sim, nullptr);
  return config;
}

// configs/accgyro.yaml with its log path made absolute and its outputs
// moved into a temporary folder, so that the benchmark leaves the tree alone.
std::string PrepareRealLog() {
  const std::string source = std::string(PEMCAL_SOURCE_DIR) + "/configs/accgyro.yaml";
  YAML::Node cfg = YAML::LoadFile(source);
  const fs::path log = fs::path(source).parent_path() / cfg["data"]["path"].as<std::string>();
  const std::string dir = NewTempDir("bench_real");
  cfg["data"]["path"] = fs::absolute(log).lexically_normal().string();
  cfg["output"]["path"] = dir + "/accgyro_result.yaml";
  if (cfg["output"]["calibrated_csv"]) {
    cfg["output"]["calibrated_csv"] = dir + "/accgyro_calibrated.csv";
  }
  const std::string config = dir + "/accgyro.yaml";
  YAML::Emitter out;
  out << cfg;
  WriteText(config, std::string(out.c_str()) + "\n");
  return config;
}

void RunCalibrate(benchmark::State& state, const std::function<std::string()>& prepare) {
  std::string config;
  try {
    config = prepare();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  CalibrateRequest request;
  request.config_path = config;
  request.threads = static_cast<int>(state.range(0));  // the benchmark's argument
  int samples = 0;
  Summary summary;
  for (auto _ : state) {
    try {
      CalibrationOutcome out = Calibrate(request, nullptr);
      samples = out.log->size();
      summary = out.summary;
      benchmark::DoNotOptimize(out.theta.data());
    } catch (const std::exception& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples));
  state.counters["samples"] = samples;
  state.counters["iterations"] = summary.iterations;
  state.counters["fisher_evals"] = static_cast<double>(summary.evaluations.curvature);
  state.counters["cost_evals"] = static_cast<double>(summary.evaluations.cost);
}

const char* kProfile21s =
    "  profile:\n"
    "    - {rest: 3.0}\n"
    "    - {turn: x, angle_deg: 360, duration: 4.0}\n"
    "    - {rest: 2.0}\n"
    "    - {turn: y, angle_deg: 360, duration: 4.0}\n"
    "    - {rest: 2.0}\n"
    "    - {turn: z, angle_deg: 360, duration: 4.0}\n"
    "    - {rest: 2.0}\n";

// An empty profile means the simulator's default, the poster profile (16 s).
const char* kPosterProfile = "";

// With --benchmark_repetitions, the fastest repetition is the least disturbed
// by other load on the machine.
double Fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// The folders are prepared on first use (inside the lambda, so that a failure
// becomes a skipped benchmark rather than an exception out of it).
void BM_Calibrate_Sim21s_100Hz(benchmark::State& state) {
  RunCalibrate(state, [] {
    static const std::string config = PrepareSimulated("bench_sim21", 100.0, 1, kProfile21s);
    return config;
  });
}
BENCHMARK(BM_Calibrate_Sim21s_100Hz)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("min", Fastest);

void BM_Calibrate_RealLog(benchmark::State& state) {
  RunCalibrate(state, [] {
    static const std::string config = PrepareRealLog();
    return config;
  });
}
BENCHMARK(BM_Calibrate_RealLog)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("min", Fastest);

void BM_Calibrate_OneHour_1kHz(benchmark::State& state) {
  RunCalibrate(state, [] {
    static const std::string config = PrepareSimulated("bench_1h", 1000.0, 225, kPosterProfile);
    return config;
  });
}

// The same hour with the imu_tk scope free: D, b_a, b_g and G (21 parameters,
// D upper triangular).
void BM_Calibrate_OneHour_1kHz_FourBlocks(benchmark::State& state) {
  RunCalibrate(state, [] {
    static const std::string config =
        PrepareSimulated("bench_1h_g",
                         1000.0,
                         225,
                         kPosterProfile,
                         "[accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias, "
                         "gyroscope.gain_misalignment]");
    return config;
  });
}

bool LongRunRequested(int argc, char** argv) {
  const char* env = std::getenv("PEMCAL_BENCH_LONG");
  if (env && std::string(env) == "1") return true;
  const std::string flag = "--benchmark_filter=";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind(flag, 0) == 0 && arg.find("OneHour") != std::string::npos) return true;
  }
  return false;
}

}  // namespace
}  // namespace pemcal

int main(int argc, char** argv) {
  if (pemcal::LongRunRequested(argc, argv)) {
    benchmark::RegisterBenchmark("BM_Calibrate_OneHour_1kHz", pemcal::BM_Calibrate_OneHour_1kHz)
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->UseRealTime()
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
    benchmark::RegisterBenchmark("BM_Calibrate_OneHour_1kHz_FourBlocks",
                                 pemcal::BM_Calibrate_OneHour_1kHz_FourBlocks)
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->UseRealTime()
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const std::string& dir : pemcal::TempDirs()) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  return 0;
}
