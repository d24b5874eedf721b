#include "models/accgyro/accgyro_simulator.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "framework/rotation.h"

namespace pemcal {
namespace accgyro {

std::vector<ProfileSegment> SimulationOptions::PosterProfile() {
  const double full_turn = 2.0 * M_PI;
  return {{1.0, -1, 0.0},
          {4.0, 0, full_turn},
          {1.0, -1, 0.0},
          {4.0, 1, full_turn},
          {1.0, -1, 0.0},
          {4.0, 2, full_turn},
          {1.0, -1, 0.0}};
}

namespace {

// The hand's own motion: white acceleration, outliers only in motion, a
// translation during each turn (its position stays within +-0.5 m).
void ParseHandMotion(const ConfigNode& sim, SimulationOptions* o) {
  o->hand_acceleration_sigma = sim.GetDouble("hand_acceleration_sigma", 0.0, 0.0, 100.0);
  o->outliers_moving_only =
      sim.Section("outliers").GetChoice("where", "all", {"all", "moving"}) == "moving";
  if (!sim.Has("translation")) return;
  o->translation = true;
  const ConfigNode tr = sim.Section("translation");
  const Eigen::VectorXd amplitude = tr.GetVector("amplitude_m", o->translation_amplitude_m, 2);
  if (amplitude.minCoeff() < 0.0 || amplitude.maxCoeff() > 0.5 || amplitude[0] > amplitude[1]) {
    tr.AddError("amplitude_m", "expected [min, max] in m with 0 <= min <= max <= 0.5");
  } else {
    o->translation_amplitude_m = amplitude;
  }
  const Eigen::VectorXd cycles = tr.GetVector(
      "cycles", Eigen::Vector2d(o->translation_cycles_min, o->translation_cycles_max), 2);
  if (cycles != cycles.array().round().matrix() || cycles.minCoeff() < 1.0 ||
      cycles.maxCoeff() > 100.0 || cycles[0] > cycles[1]) {
    tr.AddError("cycles", "expected [min, max], whole numbers with 1 <= min <= max <= 100");
  } else {
    o->translation_cycles_min = static_cast<int>(cycles[0]);
    o->translation_cycles_max = static_cast<int>(cycles[1]);
  }
}

}  // namespace

SimulationOptions ParseSimulationOptions(const ConfigNode& sim, double gravity) {
  SimulationOptions o;
  o.gravity = gravity;
  o.sample_rate_hz = sim.GetDouble("sample_rate_hz", o.sample_rate_hz, 1.0, 1e5);
  o.initial_rpy_deg = sim.GetVector("initial_orientation_deg", o.initial_rpy_deg, 3);
  o.repeat = sim.GetInt("repeat", o.repeat, 1, 10000);
  const std::vector<ConfigNode> segments = sim.List("profile");
  if (segments.empty()) {
    o.profile = SimulationOptions::PosterProfile();
  }
  for (const ConfigNode& seg : segments) {
    ProfileSegment s;
    if (seg.Has("rest")) {
      s.duration_s = seg.GetDouble("rest", 1.0, 1e-3, 1e6);
    } else {
      const std::vector<std::string> names = {"x", "y", "z", "xy", "xz", "yz"};
      const std::string axis = seg.GetChoice("turn", "x", names);
      s.axis = static_cast<int>(std::find(names.begin(), names.end(), axis) - names.begin());
      s.angle_rad = seg.GetDouble("angle_deg", 360.0, -1e5, 1e5) * M_PI / 180.0;
      s.duration_s = seg.GetDouble("duration", 4.0, 1e-3, 1e6);
      if (!seg.Has("turn")) {
        seg.AddError("", "expected either 'rest: SECONDS' or 'turn: x|y|z|xy|xz|yz'");
      }
    }
    o.profile.push_back(s);
  }
  o.rate_perturbation = sim.GetDouble("rate_perturbation_sigma", 0.0, 0.0, 100.0);
  const ConfigNode noise = sim.Section("noise");
  o.acc_sigma = noise.GetDouble("accelerometer_sigma", o.acc_sigma, 0.0, 100.0);
  o.gyro_sigma = noise.GetDouble("gyroscope_sigma", o.gyro_sigma, 0.0, 100.0);
  const ConfigNode truth = sim.Section("truth");
  const ConfigNode acc = truth.Section("accelerometer");
  o.gain = acc.GetMatrix3("gain_misalignment", o.gain);
  o.acc_bias = acc.GetVector("bias", o.acc_bias, 3);
  o.gyro_bias = truth.Section("gyroscope").GetVector("bias", o.gyro_bias, 3);
  o.gyro_gain = truth.Section("gyroscope").GetMatrix3("gain_misalignment", o.gyro_gain);
  const ConfigNode spread = sim.Section("random_truth");
  o.gain_sigma = spread.GetDouble("gain_sigma", 0.0, 0.0, 1.0);
  o.acc_bias_sigma = spread.GetDouble("acc_bias_sigma", 0.0, 0.0, 100.0);
  o.gyro_bias_sigma = spread.GetDouble("gyro_bias_sigma", 0.0, 0.0, 100.0);
  o.acc_noise_log_sigma = spread.GetDouble("acc_noise_log_sigma", 0.0, 0.0, 3.0);
  o.gyro_noise_log_sigma = spread.GetDouble("gyro_noise_log_sigma", 0.0, 0.0, 3.0);
  o.smooth_turns = sim.GetChoice("turn_shape", "constant", {"constant", "smooth"}) == "smooth";
  o.lever_arm = sim.GetVector("lever_arm_m", o.lever_arm, 3);
  const ConfigNode outliers = sim.Section("outliers");
  o.outlier_fraction = outliers.GetDouble("fraction", 0.0, 0.0, 0.5);
  o.outlier_sigma = outliers.GetDouble("sigma", o.outlier_sigma, 0.0, 1000.0);
  o.timing_jitter = sim.GetDouble("timing_jitter", 0.0, 0.0, 0.9);
  ParseHandMotion(sim, &o);
  return o;
}

Eigen::Vector3d TurnAxis(int axis) {
  static const double h = std::sqrt(0.5);
  switch (axis) {
    case 0:
      return Eigen::Vector3d::UnitX();
    case 1:
      return Eigen::Vector3d::UnitY();
    case 2:
      return Eigen::Vector3d::UnitZ();
    case 3:
      return Eigen::Vector3d(h, h, 0.0);
    case 4:
      return Eigen::Vector3d(h, 0.0, h);
    default:
      return Eigen::Vector3d(0.0, h, h);
  }
}

namespace {

// The body's motion at every step: rate, angular acceleration, the
// translation's position and acceleration, and whether the step is in a turn
// (moving) or in a rest.
struct Motion {
  std::vector<Eigen::Vector3d> omega, alpha, position, acceleration;
  std::vector<char> moving;
};

// One turn's translation: a random direction (uniform on the sphere), A and
// n uniform in their ranges.
TranslationPath DrawTranslation(const SimulationOptions& o, double T, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d d;
  do {
    for (int i = 0; i < 3; ++i) d[i] = normal(rng);
  } while (d.norm() < 1e-9);
  std::uniform_real_distribution<double> amplitude(o.translation_amplitude_m[0],
                                                   o.translation_amplitude_m[1]);
  std::uniform_int_distribution<int> cycles(o.translation_cycles_min, o.translation_cycles_max);
  TranslationPath path;
  path.displacement = amplitude(rng) * d.normalized();
  path.cycles = cycles(rng);
  path.duration_s = T;
  return path;
}

Motion BodyMotion(const SimulationOptions& o, std::uint64_t seed) {
  // Body rate of every step: constant within each profile segment.
  const double dt = 1.0 / o.sample_rate_hz;
  // Smooth turns: omega(t) = (A/T)(1 - cos(2 pi t/T)); its samples at
  // t = s dt sum to A/dt exactly, so a turn still ends at angle A.
  Motion m;
  // The rate perturbation and the translation: each its own stream (the
  // other samples of a seed do not change with it); stationary s.d.
  // rate_perturbation.
  std::mt19937_64 perturbation_rng(seed ^ 0x94d049bb133111ebULL);
  std::normal_distribution<double> perturbation_normal(0.0, 1.0);
  std::mt19937_64 translation_rng(seed ^ 0xd6e8feb86659fd93ULL);
  const double decay = std::exp(-dt / 1.0);
  const double drive = o.rate_perturbation * std::sqrt(1.0 - decay * decay);
  Eigen::Vector3d perturbation = Eigen::Vector3d::Zero();
  for (int r = 0; r < o.repeat; ++r) {
    for (const auto& seg : o.profile) {
      const int steps = std::max(1, static_cast<int>(std::lround(seg.duration_s / dt)));
      const double mean_rate = seg.axis >= 0 ? seg.angle_rad / (steps * dt) : 0.0;
      const double w0 = 2.0 * M_PI / (steps * dt);
      const Eigen::Vector3d u = seg.axis >= 0 ? TurnAxis(seg.axis) : Eigen::Vector3d::Zero();
      const bool translate = o.translation && seg.axis >= 0;
      TranslationPath path;
      if (translate) path = DrawTranslation(o, steps * dt, translation_rng);
      for (int s = 0; s < steps; ++s) {
        Eigen::Vector3d w = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
        if (seg.axis >= 0) {
          w = u * (o.smooth_turns ? mean_rate * (1.0 - std::cos(w0 * s * dt)) : mean_rate);
          a = u * (o.smooth_turns ? mean_rate * w0 * std::sin(w0 * s * dt) : 0.0);
          if (o.rate_perturbation > 0.0) {
            const Eigen::Vector3d before = perturbation;
            for (int i = 0; i < 3; ++i) {
              perturbation[i] =
                  decay * perturbation[i] + drive * perturbation_normal(perturbation_rng);
            }
            w += perturbation;
            a += (perturbation - before) / dt;
          }
        }
        Eigen::Vector3d p = Eigen::Vector3d::Zero(), acc = Eigen::Vector3d::Zero();
        if (translate) path.At(s * dt, &p, nullptr, &acc);
        m.omega.push_back(w);
        m.alpha.push_back(a);
        m.position.push_back(p);
        m.acceleration.push_back(acc);
        m.moving.push_back(seg.axis >= 0);
      }
    }
  }
  return m;
}

}  // namespace

void TranslationPath::At(double t,
                         Eigen::Vector3d* p,
                         Eigen::Vector3d* v,
                         Eigen::Vector3d* a) const {
  const double w = M_PI * cycles / duration_s;
  const double s = std::sin(w * t), c = std::cos(w * t);
  if (p) *p = displacement * (s * s * s * s);
  if (v) *v = displacement * (4.0 * w * s * s * s * c);
  if (a) *a = displacement * (4.0 * w * w * s * s * (3.0 * c * c - s * s));
}

Sequence Simulate(const SimulationOptions& o, std::uint64_t seed, SimulatedTruth* truth_out) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  SimulatedTruth truth;
  truth.gain = o.gain;
  truth.acc_bias = o.acc_bias;
  truth.gyro_bias = o.gyro_bias;
  truth.gyro_gain = o.gyro_gain;
  for (int i = 0; i < 9; ++i) truth.gain.data()[i] += o.gain_sigma * normal(rng);
  for (int i = 0; i < 3; ++i) truth.acc_bias[i] += o.acc_bias_sigma * normal(rng);
  for (int i = 0; i < 3; ++i) truth.gyro_bias[i] += o.gyro_bias_sigma * normal(rng);
  // The noise spread draws from its own stream, so that with it off every
  // sample of a seed is what it was before the spread existed.
  truth.acc_noise_sd = Eigen::Vector3d::Constant(o.acc_sigma);
  truth.gyro_noise_sd = Eigen::Vector3d::Constant(o.gyro_sigma);
  if (o.acc_noise_log_sigma > 0.0 || o.gyro_noise_log_sigma > 0.0) {
    std::mt19937_64 noise_rng(seed ^ 0x9e3779b97f4a7c15ULL);
    std::normal_distribution<double> noise_normal(0.0, 1.0);
    for (int i = 0; i < 3; ++i)
      truth.acc_noise_sd[i] *= std::exp(o.acc_noise_log_sigma * noise_normal(noise_rng));
    for (int i = 0; i < 3; ++i)
      truth.gyro_noise_sd[i] *= std::exp(o.gyro_noise_log_sigma * noise_normal(noise_rng));
  }
  const Eigen::Vector3d rpy = o.initial_rpy_deg * M_PI / 180.0;
  truth.initial_orientation = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
  const double dt = 1.0 / o.sample_rate_hz;
  const Motion motion = BodyMotion(o, seed);
  const std::vector<Eigen::Vector3d>& omega = motion.omega;
  const std::vector<Eigen::Vector3d>& alpha = motion.alpha;
  // Outliers and the white hand acceleration draw from their own streams, so
  // that adding them leaves every other sample of a seed unchanged.
  std::mt19937_64 outlier_rng(seed ^ 0x5bd1e9955bd1e995ULL);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> spike(0.0, 1.0);
  std::mt19937_64 hand_rng(seed ^ 0xbf58476d1ce4e5b9ULL);
  std::normal_distribution<double> hand_normal(0.0, 1.0);
  std::mt19937_64 timing_rng(seed ^ 0x2545f4914f6cdd1dULL);
  double t = 0.0;
  Sequence seq;
  seq.source = "simulation(seed=" + std::to_string(seed) + ")";
  // Specific force a_n - g_n with g_n = (0, 0, -g): at rest (0, 0, g).
  const Eigen::Vector3d f_n(0.0, 0.0, o.gravity);
  Eigen::Quaterniond q = truth.initial_orientation;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    Eigen::Vector3d na, ng;
    for (int i = 0; i < 3; ++i) na[i] = truth.acc_noise_sd[i] * normal(rng);
    for (int i = 0; i < 3; ++i) ng[i] = truth.gyro_noise_sd[i] * normal(rng);
    // Irregular sampling: the step after sample k lasts dt_k; the rate
    // profile is per step, so a turn's angle varies a little with the jitter.
    const double dt_k = o.timing_jitter > 0.0
                            ? dt * (1.0 + o.timing_jitter * (2.0 * uniform(timing_rng) - 1.0))
                            : dt;
    seq.t.push_back(o.timing_jitter > 0.0 ? t : k * dt);
    t += dt_k;
    Eigen::Vector3d a_n = motion.acceleration[k];
    if (o.hand_acceleration_sigma > 0.0 && motion.moving[k]) {
      for (int i = 0; i < 3; ++i) a_n[i] += o.hand_acceleration_sigma * hand_normal(hand_rng);
    }
    const Eigen::Vector3d& r = o.lever_arm;
    const Eigen::Vector3d f_b = q.toRotationMatrix().transpose() * (f_n + a_n) + alpha[k].cross(r) +
                                omega[k].cross(omega[k].cross(r));
    if (o.outlier_fraction > 0.0 && (!o.outliers_moving_only || motion.moving[k]) &&
        uniform(outlier_rng) < o.outlier_fraction) {
      for (int i = 0; i < 3; ++i) na[i] += o.outlier_sigma * spike(outlier_rng);
    }
    seq.acc.push_back(truth.gain * f_b + truth.acc_bias + na);
    seq.gyro.push_back(truth.gyro_gain * omega[k] + truth.gyro_bias + ng);
    truth.orientation.push_back(q);
    truth.nav_acceleration.push_back(a_n);
    q = (q * ExpQuat<double>(omega[k] * dt_k)).normalized();
  }
  truth.nav_position = motion.position;
  seq.parts = {{0, seq.size()}};
  if (truth_out) *truth_out = truth;
  return seq;
}

namespace {

// diag(sd^2); a truth made without the per-axis s.d. (zero) has `sigma`.
Eigen::Matrix3d NoiseCovariance(const Eigen::Vector3d& sd, double sigma) {
  if (sd.isZero()) return Eigen::Matrix3d::Identity() * sigma * sigma;
  return sd.cwiseProduct(sd).asDiagonal();
}

}  // namespace

std::vector<NamedValue> TruthValues(const SimulationOptions& o, const SimulatedTruth& truth) {
  auto mat = [](const Eigen::Matrix3d& m) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
    return Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(r.data(), 9));
  };
  const Eigen::Quaterniond& q = truth.initial_orientation;
  return {
      {"accelerometer.gain_misalignment", 3, 3, mat(truth.gain)},
      {"accelerometer.bias", 3, 1, truth.acc_bias},
      {"accelerometer.noise_covariance",
       3,
       3,
       mat(NoiseCovariance(truth.acc_noise_sd, o.acc_sigma))},
      {"gyroscope.bias", 3, 1, truth.gyro_bias},
      {"gyroscope.gain_misalignment", 3, 3, mat(truth.gyro_gain)},
      {"gyroscope.noise_covariance", 3, 3, mat(NoiseCovariance(truth.gyro_noise_sd, o.gyro_sigma))},
      {"initial_orientation", 4, 1, Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())},
      {"accelerometer.lever_arm", 3, 1, o.lever_arm}};
}

namespace {

class AccGyroSimulator : public Simulator {
 public:
  explicit AccGyroSimulator(SimulationOptions o) : o_(std::move(o)) {}
  Sequence Run(std::uint64_t seed, std::vector<NamedValue>* truth_values) const override {
    SimulatedTruth truth;
    Sequence seq = Simulate(o_, seed, &truth);
    if (truth_values) *truth_values = TruthValues(o_, truth);
    return seq;
  }

 private:
  SimulationOptions o_;
};

}  // namespace

std::unique_ptr<Simulator> MakeSimulator(const SimulationOptions& options) {
  return std::make_unique<AccGyroSimulator>(options);
}

}  // namespace accgyro
}  // namespace pemcal
