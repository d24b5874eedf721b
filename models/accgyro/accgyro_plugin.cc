#include "models/accgyro/accgyro_plugin.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/QR>

#include "framework/autodiff_objective.h"
#include "framework/error.h"
#include "framework/local_slope.h"
#include "framework/numeric_diff_objective.h"
#include "models/accgyro/accgyro_simulator.h"

namespace pemcal {
namespace accgyro {

Eigen::Matrix<double, 6, 1> CholeskyParameters(const Eigen::Matrix3d& covariance) {
  const Eigen::Matrix3d L = covariance.llt().matrixL();
  Eigen::Matrix<double, 6, 1> p;
  p << std::log(L(0, 0)), std::log(L(1, 1)), std::log(L(2, 2)), L(1, 0), L(2, 0), L(2, 1);
  return p;
}

Eigen::VectorXd PackTheta(const Eigen::Matrix3d& D, const Eigen::Vector3d& b_a,
                          const Eigen::Vector3d& b_g, const Eigen::Matrix3d& acc_noise_cov,
                          const Eigen::Matrix3d& gyro_noise_cov, const Eigen::Matrix3d& G) {
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(kNumParameters);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      theta[kGainOffset + 3 * r + c] = D(r, c);
      theta[kGyroGainOffset + 3 * r + c] = G(r, c);
    }
  }
  theta.segment<3>(kAccBiasOffset) = b_a;
  theta.segment<3>(kGyroBiasOffset) = b_g;
  const auto pa = CholeskyParameters(acc_noise_cov), pg = CholeskyParameters(gyro_noise_cov);
  theta.segment<3>(kAccNoiseLogSdOffset) = pa.head<3>();
  theta.segment<3>(kAccNoiseOffdiagOffset) = pa.tail<3>();
  theta.segment<3>(kGyroNoiseLogSdOffset) = pg.head<3>();
  theta.segment<3>(kGyroNoiseOffdiagOffset) = pg.tail<3>();
  return theta;
}

Eigen::Matrix3d GainOf(const Eigen::VectorXd& theta) {
  Eigen::Matrix3d D;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) D(r, c) = theta[kGainOffset + 3 * r + c];
  }
  return D;
}

namespace {

const char* kBlockGain = "accelerometer.gain_misalignment";
const char* kBlockAccBias = "accelerometer.bias";
const char* kBlockGyroBias = "gyroscope.bias";
const char* kBlockGyroGain = "gyroscope.gain_misalignment";
const char* kBlockAccNoiseSd = "accelerometer.noise_log_sd";
const char* kBlockAccNoiseOff = "accelerometer.noise_cholesky_offdiag";
const char* kBlockGyroNoiseSd = "gyroscope.noise_log_sd";
const char* kBlockGyroNoiseOff = "gyroscope.noise_cholesky_offdiag";
const char* kBlockTilt = "initial_tilt";
const char* kBlockLeverArm = "accelerometer.lever_arm";
const char* kBlockMotionNoise = "accelerometer.motion_noise_log_sd";
// Start of the motion noise s_m (m/s^2): small against what a hand adds
// (0.1-1 m/s^2 on the bundled logs), large against nothing.
constexpr double kMotionNoiseStart = 0.05;

// Every block, in theta order, with its description for `pemcal list`.
struct BlockInfo {
  const char* name;
  const char* description;
};
const BlockInfo kBlocks[] = {
    {kBlockGain, "(3x3, free by default) D in y_a = D R^T f + b_a"},
    {kBlockAccBias, "(3, m/s^2, free by default) b_a"},
    {kBlockGyroBias, "(3, rad/s; default: rest mean) b_g in y_g = G omega + b_g"},
    {kBlockGyroGain,
     "(3x3; default: identity) G; when free, D is held upper triangular (the frame gauge)"},
    {kBlockAccNoiseSd, "(3; default: rest) log of the Cholesky diagonal of Sigma_a"},
    {kBlockAccNoiseOff, "(3, m/s^2; default: rest) Cholesky off-diagonal of Sigma_a"},
    {kBlockGyroNoiseSd, "(3; default: rest) log of the Cholesky diagonal of Sigma_g"},
    {kBlockGyroNoiseOff, "(3, rad/s; default: rest) Cholesky off-diagonal of Sigma_g"},
    {kBlockTilt, "(2, rad; default: from the first rest) roll/pitch of the initial attitude"},
    {kBlockLeverArm,
     "(3, m, body frame; default: 0) r: the accelerometer's offset from the centre of rotation, "
     "y_a = D (R^T f + dw/dt x r + w x (w x r)) + b_a"},
    {kBlockMotionNoise,
     "(1, log(m/s^2); default: off) log s_m: extra accelerometer noise s_m^2 I outside the "
     "rests (the estimated motion_accel_sigma)"},
};

Eigen::VectorXd RowMajor(const Eigen::Matrix3d& m) {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
  return Eigen::Map<Eigen::VectorXd>(r.data(), 9);
}

std::string Fmt(double v, int precision = 4) {
  std::ostringstream ss;
  ss.precision(precision);
  ss << v;
  return ss.str();
}

// Chi-square 0.999 quantile for 3 degrees of freedom.
constexpr double kChi2Dof3Q999 = 16.266;

// Diagnostics of the filter's innovations; keeps the whitened innovations
// (O(N) memory: diagnostics only, once per calibration).
struct NisSink {
  template <int M>
  void Auxiliary(int, const Innovation<double, M>&) {}  // the rest terms are not innovations
  double sum = 0.0;
  long count = 0, above = 0;
  std::vector<Eigen::Vector3d> whitened;
  void operator()(int, const Innovation<double, 3>& inn) {
    sum += inn.mahalanobis2;
    ++count;
    above += inn.mahalanobis2 > kChi2Dof3Q999;
    whitened.push_back(inn.whitened);
  }
  double MaxAutocorrelation(int max_lag) const {
    const int n = static_cast<int>(whitened.size());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& w : whitened) mean += w;
    mean /= std::max(1, n);
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) {
      double var = 0.0;
      for (const auto& w : whitened) var += (w[c] - mean[c]) * (w[c] - mean[c]);
      if (var <= 0.0) continue;
      for (int lag = 1; lag <= max_lag && lag < n; ++lag) {
        double acc = 0.0;
        for (int t = 0; t + lag < n; ++t) {
          acc += (whitened[t][c] - mean[c]) * (whitened[t + lag][c] - mean[c]);
        }
        worst = std::max(worst, std::abs(acc / var));
      }
    }
    return worst;
  }
};

class AccGyroProblem : public CalibrationProblem {
 public:
  AccGyroProblem(AccGyroSetup setup, const AccGyroConfig& config)
      : setup_(std::move(setup)),
        cost_(std::make_shared<AccGyroCost>(setup_.filter)),
        config_(config),
        initial_extra_acc_variance_(setup_.filter->extra_acc_variance) {}

  int MaxOuterIterations() const override {
    const bool refrozen = config_.robust.loss != RobustLoss::kGaussian ||
                          (config_.calibrated_motion_detector && config_.motion_accel_sigma > 0.0);
    return refrozen ? config_.robust.max_outer_iterations : 0;
  }
  double WeightTolerance() const override { return config_.robust.weight_tolerance; }
  void ResetFrozenWeights() override {
    setup_.filter->extra_acc_variance = initial_extra_acc_variance_;
    setup_.filter->noise_scale.clear();
  }
  double Refreeze(const Eigen::VectorXd& theta) override {
    return RefreezeAccGyro(config_, theta, setup_.filter.get());
  }
  double RefreezeSmooth(const Eigen::VectorXd& theta) override {
    AccGyroConfig robust_only = config_;
    robust_only.calibrated_motion_detector = false;  // the motion mask stays as it is
    return RefreezeAccGyro(robust_only, theta, setup_.filter.get());
  }

  const ParameterLayout& layout() const override { return setup_.layout; }

  std::unique_ptr<Objective> MakeObjective(DerivativeMethod method) const override {
    if (method == DerivativeMethod::kNumeric) {
      return std::make_unique<NumericDiffObjective<AccGyroCost>>(cost_, setup_.layout);
    }
    return std::make_unique<AutoDiffObjective<AccGyroCost>>(cost_, setup_.layout);
  }

  Diagnostics Diagnose(const Eigen::VectorXd& theta) const override {
    NisSink sink;
    double v;
    Diagnostics d;
    d.measurement_dim = 3;
    if (!cost_->Evaluate(theta.data(), &v, sink)) return d;
    d.samples = sink.count;
    d.mean_nis = sink.count ? sink.sum / sink.count : 0.0;
    d.fraction_above_999 = sink.count ? static_cast<double>(sink.above) / sink.count : 0.0;
    d.max_autocorrelation = sink.MaxAutocorrelation(10);
    d.autocorrelation_bound = sink.count ? 3.0 / std::sqrt(static_cast<double>(sink.count)) : 0.0;
    return d;
  }

  std::string Advice(const std::vector<std::string>& entries) const override {
    auto any = [&](const char* prefix) {
      for (const auto& e : entries) {
        if (e.rfind(prefix, 0) == 0) return true;
      }
      return false;
    };
    std::vector<std::string> advice;
    if (any("accelerometer.gain") || any("accelerometer.bias")) {
      advice.push_back(
          "rotate about an axis not parallel to gravity: turn 360 deg about at least two body "
          "axes, each started with that axis horizontal, so that gravity is seen along +-x, +-y "
          "and +-z");
    }
    if (any("gyroscope.gain")) {
      advice.push_back("turn about each of the three body axes at a rate of at least 1 rad/s");
    }
    if (any("gyroscope.bias")) advice.push_back("rest longer, and turn about all three axes");
    if (any("accelerometer.noise") || any("gyroscope.noise")) {
      advice.push_back("record a longer rest");
    }
    if (any("initial_tilt")) advice.push_back("start the log at rest");
    if (any("accelerometer.motion_noise")) {
      advice.push_back("turn for longer between the rests (the motion noise is seen in the turns)");
    }
    if (any("accelerometer.lever_arm")) {
      advice.push_back(
          "turn about at least two different body axes, briskly (the lever arm along the only "
          "turn axis, or on slow turns, is not seen)");
    }
    std::string out;
    for (const auto& a : advice) out += (out.empty() ? "" : "; ") + a;
    return out.empty() ? "record a longer log with more varied motion" : out;
  }

  std::string MisfitAdvice() const override {
    const auto free = [&](const char* b) { return setup_.layout.Find(b)->free; };
    std::vector<std::string> tries;
    if (!free(kBlockGyroBias) || !free(kBlockGyroGain) || !free(kBlockLeverArm)) {
      tries.push_back("model.free: auto, which tests the gyroscope bias and gain and the lever "
                      "arm (or free the ones not yet free)");
    }
    if (config_.motion_accel_sigma == 0.0) {
      tries.push_back("model.motion_accel_sigma: 1.0 when the hand also moved the sensor along "
                      "a path (the turns then only carry the attitude)");
    }
    if (config_.robust.loss == RobustLoss::kGaussian) {
      tries.push_back("model.robust.loss: student_t when some samples are spikes or knocks");
    }
    tries.push_back("check data.units and the time column");
    std::string out;
    for (const auto& t : tries) out += (out.empty() ? "" : "; ") + t;
    return out;
  }

  std::vector<NamedValue> Report(const Eigen::VectorXd& theta) const override {
    const AccGyroFilter& f = *setup_.filter;
    const auto system = f.MakeSystem(theta.data());
    Quat<double> q0 = Quat<double>::Identity();
    Mat3<double> P0;
    f.InitialState(0, system, &q0, &P0);
    std::vector<NamedValue> out = {
        {kBlockGain, 3, 3, theta.segment<9>(kGainOffset)},
        {kBlockAccBias, 3, 1, theta.segment<3>(kAccBiasOffset)},
        {"accelerometer.noise_covariance", 3, 3, RowMajor(system.acc_noise_cov)},
        {kBlockGyroBias, 3, 1, theta.segment<3>(kGyroBiasOffset)},
        {"gyroscope.noise_covariance", 3, 3, RowMajor(system.gyro_noise_cov)}};
    if (setup_.layout.Find(kBlockGyroGain)->free) {
      out.push_back({kBlockGyroGain, 3, 3, theta.segment<9>(kGyroGainOffset)});
    }
    if (f.lever_arm_active) out.push_back({kBlockLeverArm, 3, 1, theta.segment<3>(kLeverArmOffset)});
    if (f.motion_noise_active) {
      out.push_back({"accelerometer.motion_noise_sd", 1, 1,
                     Eigen::VectorXd::Constant(1, std::exp(theta[kMotionNoiseOffset]))});
    }
    out.push_back({"initial_orientation", 4, 1, Eigen::Vector4d(q0.w(), q0.x(), q0.y(), q0.z())});
    return out;
  }

  std::vector<NamedValue> Extras() const override {
    const Sequence& log = *setup_.filter->log;
    const AccGyroFilter& f = *setup_.filter;
    std::vector<NamedValue> out = {
        {"stationary.start_s", 1, 1, Eigen::VectorXd::Constant(1, log.t[setup_.rest.begin])},
        {"stationary.end_s", 1, 1, Eigen::VectorXd::Constant(1, log.t[setup_.rest.end - 1])}};
    if (!f.extra_acc_variance.empty()) {
      long moving = 0;
      for (double v : f.extra_acc_variance) moving += v > 0.0;
      out.push_back({"motion.inflated_samples", 1, 1, Eigen::VectorXd::Constant(1, moving)});
    }
    if (config_.robust.loss != RobustLoss::kGaussian) {
      // Samples whose final weight is below 1/2: what the robust loss set aside.
      long low = 0;
      for (double v : f.noise_scale) low += v > 2.0;
      out.push_back({"robust.downweighted_samples", 1, 1, Eigen::VectorXd::Constant(1, low)});
    }
    return out;
  }

  std::string Preamble() const override {
    const AccGyroFilter& f = *setup_.filter;
    const Sequence& log = *f.log;
    const Eigen::Vector3d bg = setup_.layout.BlockValues(kBlockGyroBias);
    std::ostringstream ss;
    ss << "rest detected: " << Fmt(log.t[setup_.rest.begin]) << " s to "
       << Fmt(log.t[setup_.rest.end - 1]) << " s (" << setup_.rest.size() << " samples, "
       << setup_.detection.segments.size() << " rest segments in the first part)\n"
       << "  gyroscope bias [rad/s]: " << Fmt(bg.x()) << " " << Fmt(bg.y()) << " " << Fmt(bg.z())
       << "\n  noise s.d. accelerometer [m/s^2]: " << Fmt(std::sqrt(f.acc_noise_cov(0, 0))) << " "
       << Fmt(std::sqrt(f.acc_noise_cov(1, 1))) << " " << Fmt(std::sqrt(f.acc_noise_cov(2, 2)))
       << ", gyroscope [rad/s]: " << Fmt(std::sqrt(f.gyro_noise_cov(0, 0))) << " "
       << Fmt(std::sqrt(f.gyro_noise_cov(1, 1))) << " " << Fmt(std::sqrt(f.gyro_noise_cov(2, 2)))
       << "\n  filtered: " << f.parts.size() << " part(s), free blocks:";
    for (const auto& b : setup_.layout.blocks()) {
      if (b.free) ss << " " << b.name;
    }
    return ss.str();
  }

 private:
  AccGyroSetup setup_;
  std::shared_ptr<AccGyroCost> cost_;
  AccGyroConfig config_;
  std::vector<double> initial_extra_acc_variance_;  ///< from the rest detector
};

Eigen::Matrix3d ReadMatrix(const ConfigNode& node, const std::string& key) {
  if (!node.Has(key)) node.AddError(key, "missing; expected a 3x3 matrix");
  return node.GetMatrix3(key, Eigen::Matrix3d::Identity());
}

Eigen::Vector3d ReadVector(const ConfigNode& node, const std::string& key) {
  if (!node.Has(key)) node.AddError(key, "missing; expected a list of 3 numbers");
  return node.GetVector(key, Eigen::Vector3d::Zero(), 3);
}

class AccGyroPlugin : public ModelPlugin {
 public:
  std::unique_ptr<ModelConfig> ParseCalibration(const ConfigNode& model) const override {
    return std::make_unique<AccGyroConfig>(ParseAccGyroConfig(model));
  }

  std::unique_ptr<CalibrationProblem> CreateProblem(
      const ModelConfig& config, std::shared_ptr<const Sequence> log) const override {
    const auto& c = dynamic_cast<const AccGyroConfig&>(config);
    return std::make_unique<AccGyroProblem>(SetUpAccGyro(c, std::move(log)), c);
  }

  std::unique_ptr<Simulator> ParseSimulation(const ConfigNode& model,
                                             const ConfigNode& simulation) const override {
    const double gravity = model.GetDouble("gravity", 9.81, 1.0, 30.0);
    // The remaining model keys are calibration settings; accept them here so
    // that one file can both simulate and calibrate.
    ParseAccGyroConfig(model);
    return MakeSimulator(ParseSimulationOptions(simulation, gravity));
  }

  Sequence Apply(const ConfigNode& parameters, const Sequence& log) const override {
    const ConfigNode acc = parameters.Section("accelerometer");
    const ConfigNode gyro = parameters.Section("gyroscope");
    const Eigen::Matrix3d D = ReadMatrix(acc, "gain_misalignment");
    const Eigen::Vector3d b_a = ReadVector(acc, "bias");
    const Eigen::Vector3d b_g = ReadVector(gyro, "bias");
    const Eigen::Matrix3d G = gyro.Has("gain_misalignment")
                                  ? gyro.GetMatrix3("gain_misalignment", Eigen::Matrix3d::Identity())
                                  : Eigen::Matrix3d::Identity();
    parameters.ThrowIfErrors();  // missing keys; other quantities in the file are ignored
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(D);
    if (!lu.isInvertible()) {
      throw Error(parameters.Where("accelerometer.gain_misalignment") +
                  ": the gain/misalignment matrix is singular");
    }
    const Eigen::Matrix3d D_inv = lu.inverse();
    const Eigen::FullPivLU<Eigen::Matrix3d> lu_g(G);
    if (!lu_g.isInvertible()) {
      throw Error(parameters.Where("gyroscope.gain_misalignment") + ": the matrix is singular");
    }
    const Eigen::Matrix3d G_inv = lu_g.inverse();
    Sequence out = log;
    for (int k = 0; k < out.size(); ++k) {
      out.acc[k] = D_inv * (log.acc[k] - b_a);
      out.gyro[k] = G_inv * (log.gyro[k] - b_g);
    }
    return out;
  }

  std::vector<std::string> BlockNames() const override {
    std::vector<std::string> out;
    for (const auto& b : kBlocks) out.push_back(std::string(b.name) + " " + b.description);
    return out;
  }

  SelectionPlan Selection(const ModelConfig& config) const override {
    const auto& c = dynamic_cast<const AccGyroConfig&>(config);
    SelectionPlan plan;
    plan.enabled = c.select;
    plan.base = c.free;
    plan.level = c.select_level;
    for (const std::string& b : c.select_candidates) plan.candidates.push_back({b, {b}});
    return plan;
  }

  std::unique_ptr<ModelConfig> WithFreeBlocks(const ModelConfig& config,
                                              const std::vector<std::string>& free,
                                              const Eigen::VectorXd* theta,
                                              Eigen::VectorXd* start) const override {
    auto c = std::make_unique<AccGyroConfig>(dynamic_cast<const AccGyroConfig&>(config));
    c->free = free;
    c->select = false;
    if (!theta) return c;
    auto has = [&](const char* b) { return std::find(free.begin(), free.end(), b) != free.end(); };
    Eigen::VectorXd t = has(kBlockGain) && has(kBlockGyroGain) ? ToUpperTriangularGauge(*theta)
                                                                : *theta;
    // The start values of D, b_a, G and r are the configuration's; b_g, the
    // noise and the tilt correction come from the start vector.
    c->initial_gain = GainOf(t);
    if (has(kBlockGyroGain) && has(kBlockGain)) {
      c->initial_gain(1, 0) = c->initial_gain(2, 0) = c->initial_gain(2, 1) = 0.0;
    }
    c->initial_acc_bias = t.segment<3>(kAccBiasOffset);
    c->initial_gyro_gain =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(t.data() + kGyroGainOffset);
    c->initial_lever_arm = t.segment<3>(kLeverArmOffset);
    if (has(kBlockMotionNoise)) c->initial_motion_noise_sd = std::exp(t[kMotionNoiseOffset]);
    if (start) *start = t;
    return c;
  }
};

}  // namespace

// The order in which `free: auto` tries blocks: the gyroscope bias first (it
// drives the attitude drift that leaks into D), then the initial tilt (two
// numbers the first rest sets only to its noise), then the lever arm (the
// turns of a hand-held log), then the gyroscope gain (which needs fast turns
// about every axis and costs the accelerometer's frame gauge), then the
// motion noise (what the hand's path adds while it turns). The noise
// covariances stay the rests' estimates: freed, Sigma_a would absorb the
// misfit of the turns (on the MPU-9150 log a s.d. 10x that at rest) and
// take the weight off the rests, which are described well.
std::vector<std::string> DefaultSelectionCandidates() {
  return {kBlockGyroBias, kBlockTilt, kBlockLeverArm, kBlockGyroGain, kBlockMotionNoise};
}

Eigen::VectorXd ToUpperTriangularGauge(const Eigen::VectorXd& theta) {
  const Eigen::Matrix3d D = GainOf(theta);
  if (D(1, 0) == 0.0 && D(2, 0) == 0.0 && D(2, 1) == 0.0) return theta;
  // RQ from QR: with P the exchange matrix, (P D)^T = Q' R' gives
  // D = (P R'^T P)(P Q'^T), the first factor upper triangular.
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  P(0, 2) = P(1, 1) = P(2, 0) = 1.0;
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr((P * D).transpose());
  const Eigen::Matrix3d Qp = qr.householderQ();
  const Eigen::Matrix3d Rp = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d U = P * Rp.transpose() * P, Q = P * Qp.transpose();
  const Eigen::Vector3d sign = U.diagonal().cwiseSign();
  U = U * sign.asDiagonal();
  Q = sign.asDiagonal() * Q;
  if (Q.determinant() < 0.0) return theta;
  Eigen::VectorXd out = theta;
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Ur = U;
  for (int i = 0; i < 9; ++i) out[kGainOffset + i] = Ur.data()[i];
  const Eigen::Matrix3d G =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(theta.data() + kGyroGainOffset);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Gr = G * Q.transpose();
  for (int i = 0; i < 9; ++i) out[kGyroGainOffset + i] = Gr.data()[i];
  out.segment<3>(kLeverArmOffset) = Q * theta.segment<3>(kLeverArmOffset);
  return out;
}

AccGyroConfig ParseAccGyroConfig(const ConfigNode& model) {
  AccGyroConfig c;
  model.Accept("name");
  c.gravity = model.GetDouble("gravity", c.gravity, 1.0, 30.0);
  if (model.Has("free")) c.free = model.GetStringList("free");
  std::string known;
  for (const auto& b : kBlocks) known += (known.empty() ? "" : ", ") + std::string(b.name);
  auto is_block = [](const std::string& name) {
    for (const auto& b : kBlocks) {
      if (name == b.name) return true;
    }
    return false;
  };
  if (c.free.size() == 1 && c.free[0] == "auto") {
    c.select = true;
    c.free = {kBlockGain, kBlockAccBias};
  }
  const ConfigNode select = model.Section("select");
  if (select.IsDefined() && !c.select) {
    model.AddError("select", "only read with 'free: auto'; remove it or set free: auto");
  }
  c.select_level = select.GetDouble("level", c.select_level, 0.5, 1.0 - 1e-12);
  c.select_candidates = select.Has("candidates") ? select.GetStringList("candidates")
                                                 : DefaultSelectionCandidates();
  for (const auto& name : c.select_candidates) {
    if (!is_block(name) || name == kBlockGain || name == kBlockAccBias) {
      select.AddError("candidates", "'" + name + "' is not a candidate block; expected any of: " +
                                        known + " (except the gain and bias, always free)");
    }
  }
  for (const auto& name : c.free) {
    if (!is_block(name)) {
      model.AddError("free", "unknown parameter block '" + name + "'; expected any of: " + known +
                                 " (or free: auto)");
    }
  }
  const ConfigNode acc = model.Section("initial").Section("accelerometer");
  c.initial_gain = acc.GetMatrix3("gain_misalignment", c.initial_gain);
  c.initial_acc_bias = acc.GetVector("bias", c.initial_acc_bias, 3);
  c.initial_gyro_gain = model.Section("initial").Section("gyroscope").GetMatrix3(
      "gain_misalignment", c.initial_gyro_gain);
  c.initial_lever_arm = acc.GetVector("lever_arm", c.initial_lever_arm, 3);
  c.angular_acceleration_window_s = model.GetDouble(
      "angular_acceleration_window_s", c.angular_acceleration_window_s, 1e-3, 10.0);
  // Checked on the configured start, after it is read.
  const bool gyro_gain_free =
      std::find(c.free.begin(), c.free.end(), kBlockGyroGain) != c.free.end();
  if (gyro_gain_free && (std::abs(c.initial_gain(1, 0)) + std::abs(c.initial_gain(2, 0)) +
                         std::abs(c.initial_gain(2, 1))) > 0.0) {
    acc.AddError("gain_misalignment",
                 "with gyroscope.gain_misalignment free, the accelerometer's gain_misalignment "
                 "must start upper triangular (the frame gauge)");
  }
  c.motion_accel_sigma = model.GetDouble("motion_accel_sigma", 0.0, 0.0, 100.0);
  c.calibrated_motion_detector =
      model.GetChoice("motion_detector", "stationary", {"stationary", "calibrated"}) ==
      "calibrated";
  c.motion_threshold_sigma =
      model.GetDouble("motion_threshold_sigma", c.motion_threshold_sigma, 1.0, 1000.0);
  const ConfigNode robust = model.Section("robust");
  const std::string loss =
      robust.GetChoice("loss", "gaussian", {"gaussian", "student_t", "huber"});
  c.robust.loss = loss == "student_t" ? RobustLoss::kStudentT
                  : loss == "huber"   ? RobustLoss::kHuber
                                      : RobustLoss::kGaussian;
  c.robust.dof = robust.GetDouble("dof", c.robust.dof, 0.5, 1e6);
  c.robust.huber_threshold =
      robust.GetDouble("huber_threshold", c.robust.huber_threshold, 0.1, 1e3);
  c.robust.max_outer_iterations =
      robust.GetInt("max_outer_iterations", c.robust.max_outer_iterations, 1, 1000);
  c.robust.weight_tolerance =
      robust.GetDouble("weight_tolerance", c.robust.weight_tolerance, 0.0, 1.0);
  c.pool_rests = model.GetBool("pool_rests", c.pool_rests);
  c.hold_attitude_at_rest = model.GetBool("hold_attitude_at_rest", c.hold_attitude_at_rest);
  const ConfigNode st = model.Section("stationary");
  c.stationary.window_s = st.GetDouble("window_s", c.stationary.window_s, 0.02, 60.0);
  c.stationary.threshold_factor =
      st.GetDouble("threshold_factor", c.stationary.threshold_factor, 1.0, 100.0);
  c.stationary.min_duration_s =
      st.GetDouble("min_duration_s", c.stationary.min_duration_s, 0.05, 3600.0);
  if (c.select && (c.robust.loss != RobustLoss::kGaussian ||
                   (c.calibrated_motion_detector && c.motion_accel_sigma > 0.0))) {
    model.AddError("free",
                   "'auto' compares likelihoods at fixed data weights; it cannot be combined "
                   "with a robust loss or the calibrated motion detector (their weights change "
                   "with every fit): name the free blocks instead");
  }
  const ConfigNode ekf = model.Section("ekf");
  c.ekf.covariance_update =
      ekf.GetChoice("covariance_update", "symmetrized", {"symmetrized", "joseph"}) == "joseph"
          ? CovarianceUpdate::kJoseph
          : CovarianceUpdate::kSymmetrized;
  return c;
}

namespace {

// Checks of a log against what the configuration says it is (SetUpAccGyro).

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

std::string Span(const Sequence& seq, const SampleRange& r) {
  return Fmt(seq.t[r.begin]) + "-" + Fmt(seq.t[r.end - 1]) + " s";
}

// The rest detector compares every window with the quietest one of the log,
// so a log without any rest still yields one: its steadiest stretch, e.g. a
// turn at a constant rate (no rate variance). A real rest keeps the
// accelerometer's direction: between the means of the first and the last
// third of the rest it moves by the noise alone (a small fraction of a
// degree for the tens of samples of a rest), while a turn at even 0.2 rad/s
// moves it by several degrees over a 0.5 s rest unless its axis is vertical.
// 5 deg keeps a wide margin from both.
void CheckRestIsStill(const Sequence& seq, const SampleRange& rest,
                      const StationaryOptions& options) {
  const int third = rest.size() / 3;
  if (third < 1) return;
  Eigen::Vector3d head = Eigen::Vector3d::Zero(), tail = Eigen::Vector3d::Zero();
  for (int k = 0; k < third; ++k) {
    head += seq.acc[rest.begin + k];
    tail += seq.acc[rest.end - 1 - k];
  }
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
  for (int k = rest.begin; k < rest.end; ++k) rate += seq.gyro[k] / rest.size();
  const double moved = AngleDeg(head, tail);
  if (moved <= 5.0) return;
  throw Error(seq.source + ": no stationary part found: the steadiest stretch of the log (" +
              Span(seq, rest) + ", which the rest detector took for a rest) is a motion: the "
              "accelerometer's direction turns by " + Fmt(moved, 3) + " deg within it, and the "
              "gyroscope reads " + Fmt(rate.norm(), 3) + " rad/s there; record a few seconds "
              "(at least model.stationary.min_duration_s = " + Fmt(options.min_duration_s) +
              " s) with the sensor lying still before turning it");
}

// After data.units.gyroscope is applied, the gyroscope numbers must be rad/s.
// A deg/s log read as rad/s is 57.3 times too large and a rad/s log declared
// as deg/s 57.3 times too small; both calibrate to nonsense without another
// complaint, so the log itself is checked three ways. None of them can trip
// on a genuine rad/s log, however fast it turns:
//  (1) the rate at rest (the bias) above 1 rad/s (57 deg/s): datasheets bound
//      the zero-rate offset of MEMS gyroscopes by 20-40 deg/s (0.35-0.7
//      rad/s), while a deg/s log read as rad/s shows its offset in "rad/s",
//      so one with an offset over 1 deg/s trips it;
//  (2) the 99.9th percentile of |y_g - b_g| above 40 rad/s (2290 deg/s): MEMS
//      gyroscopes measure at most +-2000 deg/s (34.9 rad/s; even a saturated
//      one stays below 40) and a hand turn is 1-10 rad/s, while a hand-turned
//      deg/s log gets there once 0.1 % of its samples turn faster than 40
//      deg/s (a 360 deg turn in 9 s). A percentile, not the maximum, so that
//      a few corrupted samples do not decide;
//  (3) too little rotation for what the accelerometer saw: the angle turned
//      between two times is at most the integral of |omega| (the triangle
//      inequality for rotations) and at least the angle between the gravity
//      directions seen then. Over 0.25 s means, motion adds well under 45 deg
//      to that angle, so with the right unit a gravity angle above 60 deg
//      needs an integral above 15 deg; an integral below a quarter of the
//      angle is a gyroscope 4 or more times too small.
void CheckGyroscopeUnits(const Sequence& seq, const SampleRange& part, const SampleRange& rest,
                         const Eigen::Vector3d& bias) {
  auto rad_and_deg = [](double radps) {
    return Fmt(radps, 3) + " rad/s (" + Fmt(radps * 180.0 / M_PI, 3) + " deg/s)";
  };
  if (bias.norm() > 1.0) {
    throw Error(seq.source + ": the gyroscope reads " + rad_and_deg(bias.norm()) + " at rest (" +
                Span(seq, rest) + "), more than the zero-rate offset of any gyroscope (at most "
                "some 40 deg/s); it looks like the log is in deg/s: set data.units.gyroscope: "
                "deg/s (or, if the sensor was turning about the vertical there, start the log "
                "with a few seconds at rest)");
  }
  std::vector<double> rates;
  rates.reserve(part.size());
  for (int k = part.begin; k < part.end; ++k) rates.push_back((seq.gyro[k] - bias).norm());
  const auto q = rates.begin() + static_cast<long>(rates.size() * 999 / 1000);
  std::nth_element(rates.begin(), q, rates.end());
  if (*q > 40.0) {
    throw Error(seq.source + ": 0.1 % of the gyroscope samples turn faster than " +
                rad_and_deg(*q) + ", beyond the range of any MEMS gyroscope (+-2000 deg/s = "
                "34.9 rad/s); it looks like the log is in deg/s: set data.units.gyroscope: deg/s");
  }
  const double period = seq.MedianPeriod();
  const int block = std::max(1, static_cast<int>(std::lround(0.25 / period)));
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  for (int k = rest.begin; k < rest.end; ++k) reference += seq.acc[k];
  double turned = 0.0;  // integral of |y_g - b_g| since the rest began (rad)
  for (int k = rest.begin; k + 1 < rest.end; ++k) {
    turned += (seq.gyro[k] - bias).norm() * (seq.t[k + 1] - seq.t[k]);
  }
  for (int b = rest.end; b + block <= part.end; b += block) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = b - 1; k < b + block - 1; ++k) {
      turned += (seq.gyro[k] - bias).norm() * (seq.t[k + 1] - seq.t[k]);
      mean += seq.acc[k + 1];
    }
    const double angle = AngleDeg(reference, mean);
    const double turned_deg = turned * 180.0 / M_PI;
    if (angle > 60.0 && turned_deg < angle / 4.0) {
      throw Error(seq.source + ": by t = " + Fmt(seq.t[b + block - 1]) +
                  " s the accelerometer shows the sensor turned by at least " + Fmt(angle, 3) +
                  " deg since the rest at " + Span(seq, rest) + ", but the gyroscope's rates "
                  "add up to only " + Fmt(turned_deg, 3) + " deg: they are far too small for "
                  "rad/s; it looks like the log is in rad/s while data.units.gyroscope says "
                  "deg/s: set data.units.gyroscope: rad/s");
    }
  }
}

}  // namespace

AccGyroSetup SetUpAccGyro(const AccGyroConfig& config, std::shared_ptr<const Sequence> log) {
  const Sequence& seq = *log;
  const double duration = seq.size() > 0 ? seq.t.back() - seq.t.front() : 0.0;
  if (seq.size() < 20 || duration < 2.0 * config.stationary.min_duration_s) {
    throw Error(seq.source + ": the log is too short to calibrate: " +
                std::to_string(seq.size()) + " samples over " + Fmt(duration) +
                " s; record a rest of at least " + Fmt(config.stationary.min_duration_s) +
                " s (model.stationary.min_duration_s), then turn the sensor 360 deg about each "
                "of its axes (some 20 s in all)");
  }
  AccGyroSetup setup;
  auto filter = std::make_shared<AccGyroFilter>();
  filter->log = log;
  filter->gravity = config.gravity;
  filter->ekf = config.ekf;

  // The first rest of the first part sets the nuisance parameters.
  const SampleRange first_part = seq.parts.front();
  setup.detection = DetectStationary(seq, first_part, config.stationary);
  if (setup.detection.segments.empty()) {
    throw Error(seq.source + ": no stationary part found in the first " +
                Fmt(seq.t[first_part.end - 1] - seq.t[first_part.begin]) +
                " s of the log (detector: window " + Fmt(config.stationary.window_s) +
                " s, at least " + Fmt(config.stationary.min_duration_s) +
                " s at rest); record a few seconds with the sensor lying still before turning it");
  }
  setup.rest = setup.detection.segments.front();
  CheckRestIsStill(seq, setup.rest, config.stationary);
  Eigen::Vector3d acc_mean, gyro_mean;  // of the first rest
  MeanAndCovariance(seq.acc, setup.rest, &acc_mean, &filter->acc_noise_cov);
  // The gyroscope bias and both noise covariances are pooled over every rest
  // of the first part: the bias error drives the attitude drift that leaks
  // into the rotation part of D (docs/theory.md section 3.3), and more rests
  // shrink it. The initial tilt still comes from the first rest.
  MeanAndCovariance(seq.gyro, setup.rest, &gyro_mean, &filter->gyro_noise_cov);
  if (config.pool_rests) {
    Eigen::Vector3d unused;
    PooledMeanAndCovariance(seq.gyro, setup.detection.segments, &gyro_mean,
                            &filter->gyro_noise_cov);
    PooledMeanAndCovariance(seq.acc, setup.detection.segments, &unused, &filter->acc_noise_cov);
  }
  // Guard against quantised sensors with zero spread at rest.
  for (int i = 0; i < 3; ++i) {
    filter->acc_noise_cov(i, i) = std::max(filter->acc_noise_cov(i, i), 1e-8);
    filter->gyro_noise_cov(i, i) = std::max(filter->gyro_noise_cov(i, i), 1e-10);
  }

  // Units: the norm at rest must be near g (the gain is within a few %).
  const double norm = acc_mean.norm();
  if (norm < 0.7 * config.gravity || norm > 1.3 * config.gravity) {
    std::string hint;
    if (std::abs(norm - 1.0) < 0.3) {
      hint = "; it looks like the log is in g: set data.units.accelerometer: g";
    } else if (std::abs(norm / 9.80665 - config.gravity) < 0.3 * config.gravity) {
      hint = "; it looks like the log is in m/s^2 while data.units.accelerometer says g: set "
             "data.units.accelerometer: m/s^2";
    } else {
      hint = "; check data.units.accelerometer and model.gravity";
    }
    throw Error(seq.source + ": the accelerometer norm at rest (" + Fmt(seq.t[setup.rest.begin]) +
                "-" + Fmt(seq.t[setup.rest.end - 1]) + " s) is " + Fmt(norm) +
                " but gravity is " + Fmt(config.gravity) + " m/s^2" + hint);
  }
  CheckGyroscopeUnits(seq, first_part, setup.rest, gyro_mean);

  const double acc_var = filter->acc_noise_cov.trace() / 3.0;
  const double gyro_var = filter->gyro_noise_cov.trace() / 3.0;
  // The lever-arm term needs the turning samples and the gyroscope's slopes.
  auto frees = [&](const char* block) {
    return std::find(config.free.begin(), config.free.end(), block) != config.free.end();
  };
  const bool lever_arm_active = frees(kBlockLeverArm) || config.initial_lever_arm.squaredNorm() > 0.0;
  filter->motion_noise_active = frees(kBlockMotionNoise) || config.initial_motion_noise_sd > 0.0;
  if (lever_arm_active || filter->motion_noise_active) filter->turning.assign(seq.size(), 0);
  if (lever_arm_active) {
    filter->lever_arm_active = true;
    filter->gyro_rate_slope.assign(seq.size(), Eigen::Vector3d::Zero());
    filter->gyro_rate_slope_variance.assign(seq.size(), 0.0);
  }
  const double motion_var = config.motion_accel_sigma * config.motion_accel_sigma;
  if (motion_var > 0.0) filter->extra_acc_variance.assign(seq.size(), 0.0);
  // Every part is filtered from its first sample. When the part starts at
  // rest, its initial tilt comes from the mean of that rest with a tight
  // prior; otherwise from the mean of its first 0.1 s with a loose prior
  // (0.3 rad s.d.), which the filter corrects within a few samples.
  const double period = seq.MedianPeriod();
  const int start_slack =
      static_cast<int>(std::lround(0.5 * config.stationary.window_s / period)) + 2;
  for (std::size_t p = 0; p < seq.parts.size(); ++p) {
    const SampleRange part = seq.parts[p];
    if (part.size() < 2) continue;
    const StationaryResult det =
        p == 0 ? setup.detection : DetectStationary(seq, part, config.stationary);
    FilterPart fp;
    fp.range = part;
    Eigen::Matrix3d unused;
    if (!det.segments.empty() && det.segments.front().begin <= part.begin + start_slack) {
      const SampleRange rest = det.segments.front();
      MeanAndCovariance(seq.acc, rest, &fp.initial_acc_mean, &unused);
      fp.tilt_variance =
          std::max(acc_var / (config.gravity * config.gravity * rest.size()), 1e-10);
    } else {
      const int n0 = std::max(1, std::min(part.size(), static_cast<int>(0.1 / period)));
      MeanAndCovariance(seq.acc, {part.begin, part.begin + n0}, &fp.initial_acc_mean, &unused);
      fp.tilt_variance = 0.09;
    }
    if (motion_var > 0.0) {
      for (int k = part.begin; k < part.end; ++k) {
        if (!det.at_rest[k - part.begin]) filter->extra_acc_variance[k] = motion_var;
      }
    }
    if (!filter->turning.empty()) {
      for (int k = part.begin; k < part.end; ++k) filter->turning[k] = !det.at_rest[k - part.begin];
    }
    if (lever_arm_active) {
      const LocalSlopes slopes =
          EstimateLocalSlopes(seq.t, seq.gyro, part, config.angular_acceleration_window_s / 8.0,
                              config.angular_acceleration_window_s, gyro_var);
      for (int k = part.begin; k < part.end; ++k) {
        filter->gyro_rate_slope[k] = slopes.slope[k - part.begin];
        filter->gyro_rate_slope_variance[k] = slopes.variance[k - part.begin];
      }
    }
    filter->parts.push_back(fp);
  }

  // The rest likelihood uses the same rests as the nuisance estimates.
  filter->gyro_rests = config.pool_rests ? setup.detection.segments
                                         : std::vector<SampleRange>{setup.rest};
  if (config.hold_attitude_at_rest) {
    filter->rest_step.assign(seq.size(), 0);
    for (const SampleRange& r : filter->gyro_rests) {
      for (int k = r.begin; k + 1 < r.end; ++k) filter->rest_step[k] = 1;
    }
  }

  ParameterLayout& layout = setup.layout;
  auto is_free = [&](const std::string& name) {
    return std::find(config.free.begin(), config.free.end(), name) != config.free.end();
  };
  Eigen::VectorXd theta0 =
      PackTheta(config.initial_gain, config.initial_acc_bias, gyro_mean, filter->acc_noise_cov,
                filter->gyro_noise_cov, config.initial_gyro_gain);
  theta0.segment<3>(kLeverArmOffset) = config.initial_lever_arm;
  theta0[kMotionNoiseOffset] = std::log(
      config.initial_motion_noise_sd > 0.0 ? config.initial_motion_noise_sd : kMotionNoiseStart);
  layout.Add(kBlockGain, 3, 3, theta0.segment<9>(kGainOffset), "",
             "gain/misalignment D: y_a = D R^T f + b_a", is_free(kBlockGain));
  layout.Add(kBlockAccBias, 3, 1, theta0.segment<3>(kAccBiasOffset), "m/s^2",
             "accelerometer bias b_a", is_free(kBlockAccBias));
  layout.Add(kBlockGyroBias, 3, 1, theta0.segment<3>(kGyroBiasOffset), "rad/s",
             "gyroscope bias b_g", is_free(kBlockGyroBias));
  layout.Add(kBlockGyroGain, 3, 3, theta0.segment<9>(kGyroGainOffset), "",
             "gyroscope gain/misalignment G: y_g = G omega + b_g", is_free(kBlockGyroGain));
  layout.Add(kBlockAccNoiseSd, 3, 1, theta0.segment<3>(kAccNoiseLogSdOffset), "log(m/s^2)",
             "log Cholesky diagonal of Sigma_a", is_free(kBlockAccNoiseSd));
  layout.Add(kBlockAccNoiseOff, 3, 1, theta0.segment<3>(kAccNoiseOffdiagOffset), "m/s^2",
             "Cholesky off-diagonal of Sigma_a", is_free(kBlockAccNoiseOff));
  layout.Add(kBlockGyroNoiseSd, 3, 1, theta0.segment<3>(kGyroNoiseLogSdOffset), "log(rad/s)",
             "log Cholesky diagonal of Sigma_g", is_free(kBlockGyroNoiseSd));
  layout.Add(kBlockGyroNoiseOff, 3, 1, theta0.segment<3>(kGyroNoiseOffdiagOffset), "rad/s",
             "Cholesky off-diagonal of Sigma_g", is_free(kBlockGyroNoiseOff));
  layout.Add(kBlockTilt, 2, 1, Eigen::Vector2d::Zero(), "rad",
             "roll/pitch correction of the initial attitude", is_free(kBlockTilt));
  layout.Add(kBlockLeverArm, 3, 1, theta0.segment<3>(kLeverArmOffset), "m",
             "accelerometer offset from the centre of rotation (body frame)",
             is_free(kBlockLeverArm));
  layout.Add(kBlockMotionNoise, 1, 1, theta0.segment<1>(kMotionNoiseOffset), "log(m/s^2)",
             "log s.d. of the extra accelerometer noise outside the rests",
             is_free(kBlockMotionNoise));
  if (is_free(kBlockGyroGain) && is_free(kBlockGain)) {
    // Gauge: with both gains free, one common rotation of the body frame is
    // unobservable (D Q^T, G Q^T fit equally). The body frame is then defined
    // by the accelerometer: x along its x axis, y in its x-y plane, so D is
    // upper triangular (its lower triangle stays at 0).
    layout.SetEntryMask(kBlockGain, {1, 1, 1, 0, 1, 1, 0, 0, 1});
  }
  filter->tilt_estimated = is_free(kBlockTilt);
  setup.filter = filter;
  return setup;
}

std::vector<char> MotionMask(const AccGyroConfig& config, const AccGyroFilter& filter,
                             const Eigen::VectorXd& theta) {
  const Sequence& log = *filter.log;
  const AccGyroSystem<double> s = filter.MakeSystem(theta.data());
  const Eigen::Matrix3d G = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
      theta.data() + kGyroGainOffset);
  const Eigen::Matrix3d G_inv = G.inverse();
  const double sigma_a = std::sqrt(s.acc_noise_cov.trace() / 3.0);
  const double sigma_g = std::sqrt(s.gyro_noise_cov.trace() / 3.0);
  const double k = config.motion_threshold_sigma;
  const int n = log.size();
  std::vector<char> turning(n, 0), mask(n, 0);
  for (int i = 0; i < n; ++i) {
    const double rate = (G_inv * (log.gyro[i] - s.gyro_bias)).norm();
    const double norm = (s.gain_inverse * (log.acc[i] - s.acc_bias)).norm();
    turning[i] = rate > k * sigma_g;
    mask[i] = std::abs(norm - filter.gravity) > k * sigma_a;
  }
  // Widen every turn by `half` samples on each side, in O(n). Norm flags are
  // not widened: an isolated spike must not cost the rest around it.
  const double period = log.MedianPeriod();
  const int half =
      period > 0.0 ? static_cast<int>(std::lround(0.5 * config.stationary.window_s / period)) : 0;
  int since = half + 1;  // samples since the last turning one
  for (int i = 0; i < n; ++i) {
    since = turning[i] ? 0 : since + 1;
    if (since <= half) mask[i] = 1;
  }
  since = half + 1;
  for (int i = n - 1; i >= 0; --i) {
    since = turning[i] ? 0 : since + 1;
    if (since <= half) mask[i] = 1;
  }
  return mask;
}

namespace {

// New robust weights from the innovations of one filter run with the
// current frozen weights; d2 is taken under the nominal S (weight 1).
struct RobustWeightSink {
  const AccGyroFilter* filter;
  const AccGyroSystem<double>* system;
  const RobustOptions* options;
  std::vector<double>* scale;  ///< out: 1 / w per sample
  template <int M>
  void Auxiliary(int, const Innovation<double, M>&) {}
  void operator()(int k, const Innovation<double, 3>& inn) {
    const Eigen::Matrix3d R = filter->NominalMeasurementNoise(*system, k);
    const double old_scale = filter->noise_scale.empty() ? 1.0 : filter->noise_scale[k];
    const Eigen::Matrix3d S_nominal = inn.S - R * (old_scale - 1.0);
    const Eigen::LLT<Eigen::Matrix3d> llt(S_nominal);
    const double d2 = llt.info() == Eigen::Success ? inn.e.dot(llt.solve(inn.e))
                                                   : inn.mahalanobis2 * old_scale;
    (*scale)[k] = 1.0 / RobustWeight(*options, d2, 3);
  }
};

}  // namespace

double RefreezeAccGyro(const AccGyroConfig& config, const Eigen::VectorXd& theta,
                       AccGyroFilter* filter) {
  double change = 0.0;
  const int n = filter->log->size();
  if (config.calibrated_motion_detector && config.motion_accel_sigma > 0.0) {
    const std::vector<char> mask = MotionMask(config, *filter, theta);
    const double motion_var = config.motion_accel_sigma * config.motion_accel_sigma;
    filter->extra_acc_variance.resize(n, 0.0);
    for (int k = 0; k < n; ++k) {
      const double extra = mask[k] ? motion_var : 0.0;
      if (extra != filter->extra_acc_variance[k]) change = 1.0;
      filter->extra_acc_variance[k] = extra;
    }
  }
  if (config.robust.loss != RobustLoss::kGaussian) {
    std::vector<double> scale(n, 1.0);
    const AccGyroSystem<double> system = filter->MakeSystem(theta.data());
    RobustWeightSink sink{filter, &system, &config.robust, &scale};
    // A non-owning view: the cost runs once, here.
    const AccGyroCost cost(std::shared_ptr<const AccGyroFilter>(std::shared_ptr<void>(), filter));
    double v;
    // Keep the old weights, and say so: a change of 0 would read as converged.
    if (!cost.Evaluate(theta.data(), &v, sink)) return std::numeric_limits<double>::infinity();
    if (filter->noise_scale.empty()) filter->noise_scale.assign(n, 1.0);
    for (int k = 0; k < n; ++k) {
      change = std::max(change, std::abs(1.0 / scale[k] - 1.0 / filter->noise_scale[k]));
      filter->noise_scale[k] = scale[k];
    }
  }
  return change;
}

void RegisterAccGyro(ModelRegistry* registry) {
  registry->Add("accgyro",
                "accelerometer gain/misalignment and bias with a gyroscope-driven attitude "
                "(EKF prediction-error ML)",
                [] { return std::make_unique<AccGyroPlugin>(); });
}

}  // namespace accgyro
}  // namespace pemcal
