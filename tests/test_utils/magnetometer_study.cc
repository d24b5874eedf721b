// The Huang-Hendeby-Skog study (magnetometer_study.h).
#include "tests/test_utils/magnetometer_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <utility>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "models/magnetometer/magnetometer_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace testing {

const std::vector<std::string>& MagnetometerStudyBlocks() {
  static const std::vector<std::string> blocks = {"accelerometer.bias",
                                                  "gyroscope.bias",
                                                  "magnetometer.gain_misalignment",
                                                  "magnetometer.bias",
                                                  "magnetometer.dip_angle"};
  return blocks;
}

namespace {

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

std::string Experiment(std::uint64_t seed, bool handheld) {
  std::mt19937_64 rng(seed * 7919 + 13);
  auto U = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const double deg = M_PI / 180.0;
  Eigen::Matrix3d scale = Eigen::Vector3d(U(0.9, 1.1), U(0.9, 1.1), U(0.9, 1.1)).asDiagonal();
  Eigen::Matrix3d skew = Eigen::Matrix3d::Identity();  // non-orthogonality: shear angles
  skew(0, 1) = std::sin(U(-10, 10) * deg);
  skew(0, 2) = std::sin(U(-10, 10) * deg);
  skew(1, 2) = std::sin(U(-10, 10) * deg);
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(U(-5, 5) * deg, Eigen::Vector3d::UnitZ()) *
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
  const CalibrationOutcome out =
      Calibrate({config, std::nullopt, std::nullopt, std::nullopt, std::nullopt}, nullptr);
  Run run;
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.converged = out.summary.termination == TerminationType::kConverged;
  const ParameterLayout& layout = out.problem->layout();
  const std::vector<int> free = layout.FreeIndices();
  const ConfigNode truth = ConfigNode::LoadFile(dir + "/truth.yaml").Section("parameters");
  for (const std::string& name : MagnetometerStudyBlocks()) {
    const ParameterBlock* b = layout.Find(name);
    const std::string& dotted = name;
    const ConfigNode section = truth.Section(dotted.substr(0, dotted.find('.')));
    const std::string key = dotted.substr(dotted.find('.') + 1);
    Eigen::VectorXd t(b->size());
    if (b->size() == 9) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m =
          section.GetMatrix3(key, Eigen::Matrix3d::Zero());
      t = Eigen::Map<const Eigen::VectorXd>(m.data(), 9);
    } else if (b->size() == 3) {
      t = section.GetVector(key, Eigen::VectorXd::Zero(3), 3);
    } else {
      t[0] = section.GetDouble(key, 0.0, -1e9, 1e9);
    }
    for (int i = 0; i < b->size(); ++i) {
      const int index = b->offset + i;
      const int row = static_cast<int>(std::find(free.begin(), free.end(), index) - free.begin());
      run.errors[name].push_back(
          {out.theta[index] - t[i], out.fisher_invertible ? out.covariance(row, row) : NAN});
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

}  // namespace

std::string MagnetometerStudyExperiment(std::uint64_t seed, bool handheld) {
  return Experiment(seed, handheld);
}

MagnetometerStudy RunMagnetometerStudy(int runs, bool handheld) {
  const std::string dir = MakeTempDir("magnetometer_study");
  std::map<std::string, std::pair<double, double>> sums;  // (sum error^2, sum variance)
  std::map<std::string, long> counts;
  MagnetometerStudy study;
  study.runs = runs;
  double heading = 0.0, seconds = 0.0;
  for (int r = 1; r <= runs; ++r) {
    const Run run = CalibrateOne(static_cast<std::uint64_t>(r), handheld, dir);
    study.converged += run.converged;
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
  for (const std::string& name : MagnetometerStudyBlocks()) {
    study.blocks.push_back({name,
                            std::sqrt(sums[name].first / counts[name]),
                            std::sqrt(sums[name].second / counts[name]),
                            counts[name]});
  }
  study.heading_rms_deg = std::sqrt(heading / runs);
  study.seconds_per_calibration = seconds / runs;
  return study;
}

}  // namespace testing
}  // namespace pemcal
