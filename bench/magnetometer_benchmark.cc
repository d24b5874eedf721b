// The magnetometer model in the simulation settings of Huang, Hendeby and
// Skog, "Joint magnetometer-IMU calibration" (2025), their MATLAB code's
// configuration: 80 Hz; noise densities acc 0.02 m/s^2/sqrt(Hz), gyro
// 8.7e-4 rad/s/sqrt(Hz), magnetometer 0.003 uT/sqrt(Hz) (s.d. = density x
// sqrt(80)); D_m = 27 uT diag(U[0.9, 1.1]) x a skew (shear) matrix of
// angles U[-10, 10] deg x a rotation of angles U[-5, 5] deg; hard iron
// U[-2, 2] uT; accelerometer bias U[-0.5, 0.5] m/s^2; dip 72 deg +
// U[-5, 5]; gyroscope bias 0.01 rad/s + U[-0.1, 0.1] deg/s; one full turn
// each about x, y, z, x+y, x+z, y+z at 0.1 rad/s with a random rate of
// 0.05 rad/s. pemcal's start needs a rest, so each log begins with 5 s at
// rest (their logs have none). The hand-held variant: a 3 s rest, then the
// same six turns in 4 s each with 1 s rests.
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
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "models/magnetometer/magnetometer_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

const char* const kBlocks[] = {"accelerometer.bias", "gyroscope.bias",
                               "magnetometer.gain_misalignment", "magnetometer.bias",
                               "magnetometer.dip_angle"};

std::string Matrix(const Eigen::Matrix3d& m) {
  std::ostringstream ss;
  ss.precision(17);
  ss << "[";
  for (int i = 0; i < 3; ++i) {
    ss << (i ? ", " : "") << "[" << m(i, 0) << ", " << m(i, 1) << ", " << m(i, 2) << "]";
  }
  return ss.str() + "]";
}
std::string Vector(const Eigen::Vector3d& v) {
  std::ostringstream ss;
  ss.precision(17);
  ss << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return ss.str();
}

// One sensor of the study: its truth drawn from the distributions above.
std::string Experiment(std::uint64_t seed, bool handheld) {
  std::mt19937_64 rng(seed * 7919 + 13);
  auto U = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  const double deg = M_PI / 180.0;
  Eigen::Matrix3d scale = Eigen::Vector3d(U(0.9, 1.1), U(0.9, 1.1), U(0.9, 1.1)).asDiagonal();
  Eigen::Matrix3d skew = Eigen::Matrix3d::Identity();  // non-orthogonality: shear angles
  skew(0, 1) = std::sin(U(-10, 10) * deg);
  skew(0, 2) = std::sin(U(-10, 10) * deg);
  skew(1, 2) = std::sin(U(-10, 10) * deg);
  const Eigen::Matrix3d rot =
      (Eigen::AngleAxisd(U(-5, 5) * deg, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(U(-5, 5) * deg, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(U(-5, 5) * deg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Matrix3d D_m = 27.0 * scale * skew * rot;
  const Eigen::Vector3d o_m(U(-2, 2), U(-2, 2), U(-2, 2));
  const Eigen::Vector3d b_a(U(-0.5, 0.5), U(-0.5, 0.5), U(-0.5, 0.5));
  const Eigen::Vector3d b_g = Eigen::Vector3d::Constant(0.01) +
                              Eigen::Vector3d(U(-0.1, 0.1), U(-0.1, 0.1), U(-0.1, 0.1)) * deg;
  const double dip = -(72.0 + U(-5, 5));  // below the horizon
  const double rate = std::sqrt(80.0);
  std::ostringstream profile;
  const char* axes[] = {"x", "y", "z", "xy", "xz", "yz"};
  profile << "  profile:\n    - {rest: " << (handheld ? 3.0 : 5.0) << "}\n";
  for (const char* a : axes) {
    const double duration = handheld ? 4.0 : 2 * M_PI / 0.1;
    profile << "    - {turn: " << a << ", angle_deg: 360, duration: " << duration << "}\n";
    if (handheld) profile << "    - {rest: 1.0}\n";
  }
  std::ostringstream y;
  y.precision(17);
  y << "data: {path: log.csv}\n"
    << "model:\n  name: magnetometer\n  free: [accelerometer.bias, gyroscope.bias,"
       " magnetometer.gain_misalignment, magnetometer.bias, magnetometer.dip_angle]\n"
    << "simulation:\n  seed: " << seed << "\n  sample_rate_hz: 80\n"
    << "  initial_orientation_deg: [0, 0, " << U(-180, 180) << "]\n"
    << profile.str() << "  rate_perturbation_sigma: 0.05\n"
    << "  noise: {accelerometer_sigma: " << 0.02 * rate << ", gyroscope_sigma: " << 8.7e-4 * rate
    << "}\n"
    << "  truth:\n    accelerometer: {bias: " << Vector(b_a) << "}\n"
    << "    gyroscope: {bias: " << Vector(b_g) << "}\n"
    << "  magnetometer:\n    gain_misalignment: " << Matrix(D_m) << "\n    bias: " << Vector(o_m)
    << "\n    dip_angle_deg: " << dip << "\n    sigma: " << 0.003 * rate << "\n"
    << "optimizer: {name: gauss_newton, max_iterations: 100}\n"
    << "output: {path: result.yaml}\n";
  return y.str();
}

struct Run {
  bool converged = false;
  std::map<std::string, std::vector<std::pair<double, double>>> errors;  // (error, variance)
  double heading_rms_deg = 0.0;
  double seconds = 0.0;
};

Run CalibrateOne(std::uint64_t seed, bool handheld, const std::string& dir) {
  const std::string config = dir + "/exp.yaml";
  std::ofstream(config) << Experiment(seed, handheld);
  SimulateCommand({config, dir + "/log.csv", dir + "/truth.yaml", seed}, nullptr);
  const auto start = std::chrono::steady_clock::now();
  const CalibrationOutcome out = Calibrate({config, std::nullopt, std::nullopt, std::nullopt, std::nullopt}, nullptr);
  Run run;
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.converged = out.summary.termination == TerminationType::kConverged;
  const ParameterLayout& layout = out.problem->layout();
  const std::vector<int> free = layout.FreeIndices();
  const ConfigNode truth = ConfigNode::LoadFile(dir + "/truth.yaml").Section("parameters");
  for (const char* name : kBlocks) {
    const ParameterBlock* b = layout.Find(name);
    const std::string dotted(name);
    const ConfigNode section = truth.Section(dotted.substr(0, dotted.find('.')));
    const std::string key = dotted.substr(dotted.find('.') + 1);
    Eigen::VectorXd t(b->size());
    if (b->size() == 9) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m = section.GetMatrix3(key, Eigen::Matrix3d::Zero());
      t = Eigen::Map<const Eigen::VectorXd>(m.data(), 9);
    } else if (b->size() == 3) {
      t = section.GetVector(key, Eigen::VectorXd::Zero(3), 3);
    } else {
      t[0] = section.GetDouble(key, 0.0, -1e9, 1e9);
    }
    for (int i = 0; i < b->size(); ++i) {
      const int index = b->offset + i;
      const int row = static_cast<int>(std::find(free.begin(), free.end(), index) - free.begin());
      run.errors[name].push_back({out.theta[index] - t[i],
                                  out.fisher_invertible ? out.covariance(row, row) : NAN});
    }
  }
  // Heading of the filtered attitude against the simulation's attitude
  // (BROAD's definition: q_err = q_est q_ref^-1, heading 2 atan|z/w|).
  const ConfigNode cfg = ConfigNode::LoadFile(config);
  const magnetometer::MagSimulationOptions options =
      magnetometer::ParseMagSimulationOptions(cfg.Section("simulation"), 9.81);
  accgyro::SimulatedTruth in;
  magnetometer::SimulateMagnetometer(options, seed, &in, nullptr);
  std::vector<AttitudeSample> attitude;
  if (out.problem->Attitude(out.theta, AttitudeEstimate::kFiltered, &attitude)) {
    double sq = 0.0;
    for (std::size_t k = 0; k < attitude.size(); ++k) {
      const Eigen::Quaterniond e = attitude[k].q * in.orientation[k].conjugate();
      const double h = 2.0 * std::atan(std::abs(e.z() / e.w()));
      sq += h * h;
    }
    run.heading_rms_deg = std::sqrt(sq / attitude.size()) * 180.0 / M_PI;
  }
  return run;
}

int Study(int runs, bool handheld) {
  const std::string dir = testing::MakeTempDir("magnetometer_study");
  std::map<std::string, std::pair<double, double>> sums;  // (sum error^2, sum variance)
  std::map<std::string, long> counts;
  double heading = 0.0, seconds = 0.0;
  int converged = 0;
  for (int r = 1; r <= runs; ++r) {
    const Run run = CalibrateOne(static_cast<std::uint64_t>(r), handheld, dir);
    converged += run.converged;
    heading += run.heading_rms_deg * run.heading_rms_deg;
    seconds += run.seconds;
    for (const auto& [name, ev] : run.errors) {
      for (const auto& [e, v] : ev) {
        sums[name].first += e * e;
        sums[name].second += v;
        ++counts[name];
      }
    }
  }
  std::filesystem::remove_all(dir);
  std::printf("%s: %d runs (seeds 1..%d), %d converged, %.2f s per calibration\n",
              handheld ? "hand-held" : "Huang-Hendeby-Skog", runs, runs, converged, seconds / runs);
  std::printf("%-32s %12s %12s %7s\n", "block", "RMSE", "RM bound", "ratio");
  for (const char* name : kBlocks) {
    const double rmse = std::sqrt(sums[name].first / counts[name]);
    const double bound = std::sqrt(sums[name].second / counts[name]);
    std::printf("%-32s %12.4g %12.4g %7.3f\n", name, rmse, bound, rmse / bound);
  }
  std::printf("heading error of the filtered attitude, RMS over samples and runs: %.3f deg\n",
              std::sqrt(heading / runs));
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
    std::ofstream(configs.back()) << Experiment(static_cast<std::uint64_t>(s), false);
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
    std::printf("%s", pemcal::Experiment(std::atoi(argv[2]), false).c_str());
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
