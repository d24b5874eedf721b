#include "models/magnetometer/magnetometer_simulator.h"

#include <cmath>
#include <random>

namespace pemcal {
namespace magnetometer {

MagSimulationOptions ParseMagSimulationOptions(const ConfigNode& simulation, double gravity) {
  MagSimulationOptions o;
  o.inertial = accgyro::ParseSimulationOptions(simulation, gravity);
  const ConfigNode mag = simulation.Section("magnetometer");
  o.gain = mag.GetMatrix3("gain_misalignment", o.gain);
  o.bias = mag.GetVector("bias", o.bias, 3);
  o.dip = mag.GetDouble("dip_angle_deg", o.dip * 180.0 / M_PI, -90.0, 90.0) * M_PI / 180.0;
  o.sigma = mag.GetDouble("sigma", o.sigma, 0.0, 1e6);
  o.hold_samples = mag.GetInt("hold_samples", o.hold_samples, 1, 1000);
  const ConfigNode spread = mag.Section("random_truth");
  o.gain_sigma = spread.GetDouble("gain_sigma", 0.0, 0.0, 1e6);
  o.bias_sigma = spread.GetDouble("bias_sigma", 0.0, 0.0, 1e6);
  return o;
}

Sequence SimulateMagnetometer(const MagSimulationOptions& o,
                              std::uint64_t seed,
                              accgyro::SimulatedTruth* inertial_truth,
                              MagTruth* truth_out) {
  accgyro::SimulatedTruth in;
  Sequence seq = accgyro::Simulate(o.inertial, seed, &in);
  // The magnetometer's own stream: the inertial samples of a seed are the
  // accgyro simulator's.
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> normal(0.0, 1.0);
  MagTruth truth{o.gain, o.bias};
  for (int i = 0; i < 9; ++i) truth.gain.data()[i] += o.gain_sigma * normal(rng);
  for (int i = 0; i < 3; ++i) truth.bias[i] += o.bias_sigma * normal(rng);
  const Eigen::Vector3d m_n(std::cos(o.dip), 0.0, std::sin(o.dip));
  seq.mag.resize(seq.size());
  for (int k = 0; k < seq.size(); ++k) {
    Eigen::Vector3d e;
    for (int i = 0; i < 3; ++i) e[i] = o.sigma * normal(rng);
    if (k % o.hold_samples != 0) {
      seq.mag[k] = seq.mag[k - 1];  // held: the sensor has no new sample
      continue;
    }
    seq.mag[k] =
        truth.gain * (in.orientation[k].toRotationMatrix().transpose() * m_n) + truth.bias + e;
  }
  if (inertial_truth) *inertial_truth = in;
  if (truth_out) *truth_out = truth;
  return seq;
}

namespace {

class MagSimulator : public Simulator {
 public:
  explicit MagSimulator(MagSimulationOptions o) : o_(std::move(o)) {}
  Sequence Run(std::uint64_t seed, std::vector<NamedValue>* truth_values) const override {
    accgyro::SimulatedTruth in;
    MagTruth truth;
    Sequence seq = SimulateMagnetometer(o_, seed, &in, &truth);
    if (truth_values) {
      *truth_values = accgyro::TruthValues(o_.inertial, in);
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> g = truth.gain;
      const Eigen::Matrix3d cov = Eigen::Matrix3d::Identity() * o_.sigma * o_.sigma;
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c = cov;
      truth_values->push_back(
          {"magnetometer.gain_misalignment", 3, 3, Eigen::Map<Eigen::VectorXd>(g.data(), 9)});
      truth_values->push_back({"magnetometer.bias", 3, 1, truth.bias});
      truth_values->push_back(
          {"magnetometer.dip_angle", 1, 1, Eigen::VectorXd::Constant(1, o_.dip)});
      truth_values->push_back({"magnetometer.dip_angle_deg",
                               1,
                               1,
                               Eigen::VectorXd::Constant(1, o_.dip * 180.0 / M_PI)});
      truth_values->push_back(
          {"magnetometer.noise_covariance", 3, 3, Eigen::Map<Eigen::VectorXd>(c.data(), 9)});
    }
    return seq;
  }

 private:
  MagSimulationOptions o_;
};

}  // namespace

std::unique_ptr<Simulator> MakeMagSimulator(const MagSimulationOptions& options) {
  return std::make_unique<MagSimulator>(options);
}

}  // namespace magnetometer
}  // namespace pemcal
