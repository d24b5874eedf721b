#include "models/accgyro/accgyro_plugin.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "framework/error.h"
#include "framework/local_slope.h"
#include "framework/prediction_error_problem.h"
#include "framework/robust_weight_sink.h"
#include "models/accgyro/accgyro_motion.h"
#include "models/accgyro/accgyro_simulator.h"
#include "models/imu/attitude_trace.h"
#include "models/imu/imu_apply.h"
#include "models/imu/imu_export.h"
#include "models/imu/imu_report.h"
#include "models/imu/imu_rests.h"
#include "models/imu/sphere_fit.h"

PEMCAL_AUTODIFF_CLASS(pemcal::accgyro::AccGyroCost)

namespace pemcal {
namespace accgyro {

Eigen::VectorXd PackTheta(const Eigen::Matrix3d& D,
                          const Eigen::Vector3d& b_a,
                          const Eigen::Vector3d& b_g,
                          const Eigen::Matrix3d& acc_noise_cov,
                          const Eigen::Matrix3d& gyro_noise_cov,
                          const Eigen::Matrix3d& G) {
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(kNumParameters);
  SetBlock(&theta, kGainOffset, D);
  SetBlock(&theta, kGyroGainOffset, G);
  SetBlock(&theta, kAccBiasOffset, b_a);
  SetBlock(&theta, kGyroBiasOffset, b_g);
  const auto pa = CholeskyParameters<3>(acc_noise_cov), pg = CholeskyParameters<3>(gyro_noise_cov);
  SetBlock(&theta, kAccNoiseLogSdOffset, pa.head<3>());
  SetBlock(&theta, kAccNoiseOffdiagOffset, pa.tail<3>());
  SetBlock(&theta, kGyroNoiseLogSdOffset, pg.head<3>());
  SetBlock(&theta, kGyroNoiseOffdiagOffset, pg.tail<3>());
  return theta;
}

Eigen::Matrix3d GainOf(const Eigen::VectorXd& theta) {
  return BlockMatrix<3, 3>(theta.data(), kGainOffset);
}

namespace {

const BlockTable kTable(kAccGyroBlocks);
// Start of the motion noise s_m (m/s^2): small against what a hand adds
// (0.1-1 m/s^2 on the bundled logs), large against nothing.
constexpr double kMotionNoiseStart = 0.05;
// How long after a gyroscope clip the accelerometer stays left out when no
// rest comes first (s): a hand turn is over well within it, and a log in
// continuous motion loses at most this much per clip.
constexpr double kClipHoldSeconds = 1.0;

Eigen::VectorXd RowMajor(const Eigen::Matrix3d& m) {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
  return Eigen::Map<Eigen::VectorXd>(r.data(), 9);
}

std::string Fmt(double v) { return imu::FormatNumber(v); }

}  // namespace

std::string AccGyroAdvice(const std::vector<std::string>& entries) {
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

std::vector<NamedValue> ReportAccGyro(const AccGyroFilter& f,
                                      const ParameterLayout& layout,
                                      const Eigen::VectorXd& theta) {
  const auto system = f.MakeSystem(theta.data());
  Quat<double> q0 = Quat<double>::Identity();
  Mat3<double> P0;
  f.InitialState(0, system, &q0, &P0);
  std::vector<NamedValue> out = {
      {kBlockGain, 3, 3, theta.segment<9>(kGainOffset)},
      {kBlockAccBias, 3, 1, theta.segment<3>(kAccBiasOffset)},
      {"accelerometer.noise_covariance", 3, 3, RowMajor(system.acc_noise_cov), "(m/s^2)^2"},
      {kBlockGyroBias, 3, 1, theta.segment<3>(kGyroBiasOffset)},
      {"gyroscope.noise_covariance", 3, 3, RowMajor(system.gyro_noise_cov), "(rad/s)^2"}};
  if (layout.Find(kBlockGyroGain)->free) {
    out.push_back({kBlockGyroGain, 3, 3, theta.segment<9>(kGyroGainOffset)});
  }
  if (f.lever_arm_active) out.push_back({kBlockLeverArm, 3, 1, theta.segment<3>(kLeverArmOffset)});
  if (f.motion_noise_active) {
    out.push_back({"accelerometer.motion_noise_sd",
                   1,
                   1,
                   Eigen::VectorXd::Constant(1, std::exp(theta[kMotionNoiseOffset])),
                   "m/s^2"});
  }
  out.push_back(
      {"initial_orientation", 4, 1, Eigen::Vector4d(q0.w(), q0.x(), q0.y(), q0.z()), "1"});
  return out;
}

std::vector<ReportFigure> AccGyroFigures(const AccGyroSetup& setup,
                                         const AccGyroConfig& config,
                                         const Eigen::VectorXd& theta) {
  const Sequence& log = *setup.filter->log;
  return imu::AccelerometerFigures(
      log, GainOf(theta), theta.segment<3>(kAccBiasOffset), config.gravity, setup.rests);
}

namespace {

class AccGyroProblem : public PredictionErrorProblem<AccGyroFilter> {
 public:
  AccGyroProblem(AccGyroSetup setup, const AccGyroConfig& config)
      : PredictionErrorProblem(setup.filter, std::move(setup.layout)),
        setup_(std::move(setup)),
        config_(config),
        initial_extra_acc_variance_(setup_.filter->extra_acc_variance) {
    SetSamplePeriod(setup_.filter->log->MedianPeriod());
    if (setup_.filter->body_motion_active) {
      SetFilterProblem(MakeBodyMotionProblem(setup_.filter, layout()));
    }
    // Frozen weights: the robust weights of the accelerometer innovations
    // and the calibrated motion mask (not smooth in theta: held by the
    // sandwich's refreeze).
    if (HasFrozenWeights(config_)) {
      SetFrozenWeights({config_.robust.max_outer_iterations,
                        config_.robust.weight_tolerance,
                        [this](const Eigen::VectorXd& theta, bool smooth_only) {
                          return RefreezeAccGyro(config_, theta, setup_.filter.get(), smooth_only);
                        },
                        [this] {
                          setup_.filter->extra_acc_variance = initial_extra_acc_variance_;
                          setup_.filter->noise_scale.clear();
                        }});
    }
  }

  std::string Advice(const std::vector<std::string>& entries) const override {
    return AccGyroAdvice(entries);
  }

  std::string MisfitAdvice() const override {
    const auto free = [&](const char* b) { return layout().Find(b)->free; };
    std::vector<std::string> tries;
    if (!free(kBlockGyroBias) || !free(kBlockGyroGain) || !free(kBlockLeverArm)) {
      tries.push_back(
          "model.free: auto, which tests the gyroscope bias and gain and the lever "
          "arm (or free the ones not yet free)");
    }
    if (config_.motion_accel_sigma == 0.0) {
      tries.push_back(
          "model.motion_accel_sigma: 1.0 when the hand also moved the sensor along "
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
    std::vector<NamedValue> out = ReportAccGyro(*setup_.filter, layout(), theta);
    if (filter_problem()) {
      for (NamedValue& v : ReportBodyMotion(theta)) out.push_back(std::move(v));
    }
    return out;
  }

  bool Attitude(const Eigen::VectorXd& theta,
                AttitudeEstimate estimate,
                std::vector<AttitudeSample>* out) const override {
    if (filter_problem()) {
      // The smoother over the motion states has their F (motion_smoother.h).
      return estimate == AttitudeEstimate::kFiltered
                 ? BodyMotionAttitude(*setup_.filter, theta, out)
                 : BodyMotionSmoothedAttitude(*setup_.filter, theta, out);
    }
    return imu::AttitudeTrace(cost(), theta, estimate, setup_.filter->log->t, out);
  }

  std::vector<ReportFigure> Figures(const Eigen::VectorXd& theta) const override {
    return AccGyroFigures(setup_, config_, theta);
  }
  std::vector<NamedValue> FitChecks(const Eigen::VectorXd& theta) const override {
    return AccGyroFitChecks(setup_, config_, theta);
  }

  std::vector<NamedValue> Extras() const override {
    const Sequence& log = *setup_.filter->log;
    const AccGyroFilter& f = *setup_.filter;
    std::vector<NamedValue> out = {
        {"stationary.start_s", 1, 1, Eigen::VectorXd::Constant(1, log.t[setup_.rest.begin])},
        {"stationary.end_s", 1, 1, Eigen::VectorXd::Constant(1, log.t[setup_.rest.end - 1])}};
    if (!setup_.knocks.empty()) {
      out.push_back({"stationary.knocks",
                     1,
                     1,
                     Eigen::VectorXd::Constant(1, static_cast<double>(setup_.knocks.size()))});
    }
    const int acc_clipped = setup_.acc_saturation.count();
    const int gyro_clipped = setup_.gyro_saturation.count();
    if (acc_clipped + gyro_clipped > 0) {
      out.push_back(
          {"saturation.accelerometer_samples", 1, 1, Eigen::VectorXd::Constant(1, acc_clipped)});
      out.push_back(
          {"saturation.gyroscope_samples", 1, 1, Eigen::VectorXd::Constant(1, gyro_clipped)});
    }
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

  // "\n  knocks: ..." when the rest detector took samples out of rests.
  std::string KnockNote() const {
    if (setup_.knocks.empty()) return "";
    return "\n  knocks: " + std::to_string(setup_.knocks.size()) +
           " samples inside rests left out (framework/stationary.h), the first at " +
           Fmt(setup_.filter->log->Elapsed(setup_.knocks.front())) + " s";
  }

  // "\n  saturation: ..." for each sensor with clipped samples
  // (framework/saturation.h): its clip levels and what was done.
  std::string SaturationNote() const {
    const std::vector<double>& t = setup_.filter->log->t;
    std::string out;
    auto sensor = [&](const Saturation& s, const char* name, const char* unit, const char* done) {
      if (s.levels.empty()) return;
      out += "\n  saturation: the " + std::string(name) + " reads the end of its range on " +
             std::to_string(s.count()) + " samples (";
      for (std::size_t i = 0; i < s.levels.size(); ++i) {
        const ClipLevel& c = s.levels[i];
        out += (i ? "; " : "") + std::string(1, "xyz"[c.axis]) + " at " + Fmt(c.level) + " " +
               unit + ", " + std::to_string(c.runs) + " run(s), the first at " +
               Fmt(t[c.first] - t.front()) + " s";
      }
      out += "): " + std::string(done);
    };
    sensor(setup_.acc_saturation, "accelerometer", "m/s^2", "those samples are left out");
    sensor(setup_.gyro_saturation,
           "gyroscope",
           "rad/s",
           "each run is repaired from the samples either side (framework/saturation.h), the "
           "attitude gets the repair's uncertainty about the clipped axis, and the "
           "accelerometer is left out up to the next rest (at most 1 s); a wider range or "
           "slower turns keep the turns' information");
    return out;
  }

  std::string Preamble() const override {
    const AccGyroFilter& f = *setup_.filter;
    const Sequence& log = *f.log;
    const Eigen::Vector3d bg = layout().BlockValues(kBlockGyroBias);
    std::ostringstream ss;
    ss << "rest detected: " << Fmt(log.Elapsed(setup_.rest.begin)) << " s to "
       << Fmt(log.Elapsed(setup_.rest.end - 1)) << " s (" << setup_.rest.size() << " samples, "
       << setup_.detection.segments.size() << " rest segments in the first part)\n"
       << "  gyroscope bias [rad/s]: " << Fmt(bg.x()) << " " << Fmt(bg.y()) << " " << Fmt(bg.z())
       << "\n  noise s.d. accelerometer [m/s^2]: " << Fmt(std::sqrt(f.acc_noise_cov(0, 0))) << " "
       << Fmt(std::sqrt(f.acc_noise_cov(1, 1))) << " " << Fmt(std::sqrt(f.acc_noise_cov(2, 2)))
       << ", gyroscope [rad/s]: " << Fmt(std::sqrt(f.gyro_noise_cov(0, 0))) << " "
       << Fmt(std::sqrt(f.gyro_noise_cov(1, 1))) << " " << Fmt(std::sqrt(f.gyro_noise_cov(2, 2)))
       << KnockNote() << SaturationNote() << "\n  " << setup_.start_note
       << "\n  filtered: " << f.parts.size() << " part(s), free blocks:";
    for (const auto& b : layout().blocks()) {
      if (b.free) ss << " " << b.name;
    }
    return ss.str();
  }

 private:
  AccGyroSetup setup_;  ///< without its layout, which the base holds (layout())
  AccGyroConfig config_;
  std::vector<double> initial_extra_acc_variance_;  ///< from the rest detector
};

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
    return ApplyAccGyro(parameters, log);
  }

  std::vector<std::string> BlockNames() const override { return kTable.ListText(); }

  std::vector<std::pair<std::string, std::string>> ExportFormats() const override {
    return imu::ImuExportFormats();
  }
  std::vector<std::pair<std::string, std::string>> Export(
      const ConfigNode& result, const std::string& format) const override {
    return imu::ExportImu(imu::ReadImuCalibration(result), format);
  }

  std::string CalibratedOutput() const override {
    return "accelerometer: D^-1 (y_a - b_a); gyroscope: G^-1 (y_g - b_g) (G = I when not "
           "estimated)";
  }

  SelectionPlan Selection(const ModelConfig& config) const override {
    const auto& c = dynamic_cast<const AccGyroConfig&>(config);
    SelectionPlan plan;
    plan.enabled = c.select;
    plan.base = c.free;
    plan.level = c.select_level;
    plan.bic = c.select_bic;
    for (const std::string& b : c.select_candidates) {
      // The body motion is one candidate: its s.d. and time constant.
      if (b == kBlockBodyMotionSd) {
        plan.candidates.push_back({"motion", {kBlockBodyMotionSd, kBlockBodyMotionTime}});
      } else {
        plan.candidates.push_back({b, {b}});
      }
    }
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
    Eigen::VectorXd t =
        has(kBlockGain) && has(kBlockGyroGain) ? ToUpperTriangularGauge(*theta) : *theta;
    // The start values of D, b_a, G and r are the configuration's; b_g, the
    // noise and the tilt correction come from the start vector.
    c->initial_gain = GainOf(t);
    if (has(kBlockGyroGain) && has(kBlockGain)) {
      c->initial_gain(1, 0) = c->initial_gain(2, 0) = c->initial_gain(2, 1) = 0.0;
    }
    c->initial_acc_bias = t.segment<3>(kAccBiasOffset);
    c->static_start = false;  // the start is this estimate
    c->initial_gyro_gain =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(t.data() + kGyroGainOffset);
    c->initial_lever_arm = t.segment<3>(kLeverArmOffset);
    if (has(kBlockMotionNoise)) c->initial_motion_noise_sd = std::exp(t[kMotionNoiseOffset]);
    if (start) *start = t;
    return c;
  }
};

}  // namespace

Sequence ApplyAccGyro(const ConfigNode& parameters, const Sequence& log) {
  const ConfigNode acc = parameters.Section("accelerometer");
  const ConfigNode gyro = parameters.Section("gyroscope");
  const Eigen::Matrix3d D = imu::ReadMatrix(acc, "gain_misalignment");
  const Eigen::Vector3d b_a = imu::ReadVector(acc, "bias");
  const Eigen::Vector3d b_g = imu::ReadVector(gyro, "bias");
  const Eigen::Matrix3d G = gyro.Has("gain_misalignment")
                                ? gyro.GetMatrix3("gain_misalignment", Eigen::Matrix3d::Identity())
                                : Eigen::Matrix3d::Identity();
  parameters.ThrowIfErrors();  // missing keys; other quantities in the file are ignored
  const Eigen::Matrix3d D_inv =
      imu::InverseOrThrow(D, parameters.Where("accelerometer.gain_misalignment"));
  const Eigen::Matrix3d G_inv =
      imu::InverseOrThrow(G, parameters.Where("gyroscope.gain_misalignment"));
  Sequence out = log;
  imu::ApplyInverseAffine(D_inv, b_a, &out.acc);
  imu::ApplyInverseAffine(G_inv, b_g, &out.gyro);
  return out;
}

// The order in which `free: auto` tries blocks: the gyroscope bias first (it
// drives the attitude drift that leaks into D), then the initial tilt (two
// numbers the first rest sets only to its noise), then the lever arm (the
// turns of a hand-held log), then the gyroscope gain (which needs fast turns
// about every axis and costs the accelerometer's frame gauge), then the
// motion noise (what the hand's path adds while it turns). The body's
// acceleration as filter states (motion.acceleration_log_sd) is not among
// them yet: it raises the likelihood of every bundled MPU-9150 log by far
// more than any other block, but on simulated spikes in motion it takes the
// spikes for accelerations and gives up the turns' information on D (RMSE
// of D 6x the plain model's, docs/model.md, "The body's own acceleration");
// a user lists it in model.select.candidates, after initial_tilt.
// The noise covariances stay the rests' estimates: freed, Sigma_a would absorb the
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
  const Eigen::Matrix3d G = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
      theta.data() + kGyroGainOffset);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Gr = G * Q.transpose();
  for (int i = 0; i < 9; ++i) out[kGyroGainOffset + i] = Gr.data()[i];
  out.segment<3>(kLeverArmOffset) = Q * theta.segment<3>(kLeverArmOffset);
  return out;
}

AccGyroConfig ParseAccGyroConfig(const ConfigNode& model, const BlockTable* blocks) {
  const BlockTable& table = blocks ? *blocks : kTable;
  AccGyroConfig c;
  model.Accept("name");
  c.gravity = model.GetDouble("gravity", c.gravity, 1.0, 30.0);
  if (model.Has("free")) c.free = model.GetStringList("free");
  const std::string known = table.NameList();
  auto is_block = [&](const std::string& name) { return table.Find(name) != nullptr; };
  if (c.free.size() == 1 && c.free[0] == "auto") {
    c.select = true;
    c.free = {kBlockGain, kBlockAccBias};
  }
  const ConfigNode select = model.Section("select");
  if (select.IsDefined() && !c.select) {
    model.AddError("select", "only read with 'free: auto'; remove it or set free: auto");
  }
  c.select_level = select.GetDouble("level", c.select_level, 0.5, 1.0 - 1e-12);
  c.select_bic = select.GetBool("bic", c.select_bic);
  c.select_candidates =
      select.Has("candidates") ? select.GetStringList("candidates") : DefaultSelectionCandidates();
  for (const auto& name : c.select_candidates) {
    if (!is_block(name) || name == kBlockGain || name == kBlockAccBias ||
        name == kBlockBodyMotionTime) {
      select.AddError("candidates",
                      "'" + name + "' is not a candidate block; expected any of: " + known +
                          " (except the gain and bias, always free, and "
                          "motion.log_time_constant, tried with motion.acceleration_log_sd)");
    }
  }
  for (const auto& name : c.free) {
    if (!is_block(name)) {
      model.AddError(
          "free",
          "unknown parameter block '" + name + "'; expected any of: " + known + " (or free: auto)");
    }
  }
  const ConfigNode acc = model.Section("initial").Section("accelerometer");
  // Given start values of D or b_a are used as given unless start: static.
  const bool initial_given = acc.Has("gain_misalignment") || acc.Has("bias");
  c.static_start =
      model.GetChoice("start", initial_given ? "initial" : "static", {"static", "initial"}) ==
      "static";
  c.initial_gain = acc.GetMatrix3("gain_misalignment", c.initial_gain);
  c.initial_acc_bias = acc.GetVector("bias", c.initial_acc_bias, 3);
  c.initial_gyro_gain = model.Section("initial")
                            .Section("gyroscope")
                            .GetMatrix3("gain_misalignment", c.initial_gyro_gain);
  c.initial_lever_arm = acc.GetVector("lever_arm", c.initial_lever_arm, 3);
  c.angular_acceleration_window_s =
      model.GetDouble("angular_acceleration_window_s", c.angular_acceleration_window_s, 1e-3, 10.0);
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
  c.robust = ParseRobustOptions(model.Section("robust"));
  c.pool_rests = model.GetBool("pool_rests", c.pool_rests);
  c.hold_attitude_at_rest = model.GetBool("hold_attitude_at_rest", c.hold_attitude_at_rest);
  c.stationary = ParseStationaryOptions(model.Section("stationary"));
  c.saturation = ParseSaturationOptions(model.Section("saturation"));
  if (c.select && HasFrozenWeights(c)) {
    model.AddError("free",
                   "'auto' compares likelihoods at fixed data weights; it cannot be combined "
                   "with a robust loss or the calibrated motion detector (their weights change "
                   "with every fit): name the free blocks instead");
  }
  c.ekf = ParseEkfOptions(model.Section("ekf"));
  return c;
}

AccGyroSetup SetUpAccGyro(const AccGyroConfig& config, std::shared_ptr<const Sequence> log) {
  const Sequence& seq = *log;
  const imu::FirstRest first =
      imu::AnalyseFirstRest(seq, config.stationary, config.pool_rests, config.gravity);
  AccGyroSetup setup;
  auto filter = std::make_shared<AccGyroFilter>();
  filter->log = log;
  filter->gravity = config.gravity;
  filter->ekf = config.ekf;
  setup.detection = first.detection;
  setup.rest = first.rest;
  filter->acc_noise_cov = first.acc_noise_cov;
  filter->gyro_noise_cov = first.gyro_noise_cov;
  const Eigen::Vector3d gyro_mean = first.gyro_mean;

  const double acc_var = filter->acc_noise_cov.trace() / 3.0;
  const double gyro_var = filter->gyro_noise_cov.trace() / 3.0;
  auto is_free = [&](const std::string& name) {
    return std::find(config.free.begin(), config.free.end(), name) != config.free.end();
  };
  // The lever-arm term needs the turning samples and the gyroscope's slopes.
  const bool lever_arm_active =
      is_free(kBlockLeverArm) || config.initial_lever_arm.squaredNorm() > 0.0;
  filter->motion_noise_active = is_free(kBlockMotionNoise) || config.initial_motion_noise_sd > 0.0;
  filter->body_motion_active = is_free(kBlockBodyMotionSd) || is_free(kBlockBodyMotionTime);
  if (lever_arm_active || filter->motion_noise_active || filter->body_motion_active) {
    filter->turning.assign(seq.size(), 0);
  }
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
  // Rests of every part: the static start and the saturation detector's
  // rest readings.
  std::vector<StationaryResult> detections(seq.parts.size());
  std::vector<SampleRange> all_rests;
  std::vector<Eigen::Vector3d> rest_means;
  std::vector<int> rest_counts;
  for (std::size_t p = 0; p < seq.parts.size(); ++p) {
    if (seq.parts[p].size() < 2) continue;
    detections[p] =
        p == 0 ? setup.detection : DetectStationary(seq, seq.parts[p], config.stationary);
    for (const SampleRange& rest : detections[p].segments) {
      Eigen::Vector3d mean;
      Eigen::Matrix3d unused;
      MeanAndCovariance(seq.acc, rest, &mean, &unused);
      rest_means.push_back(mean);
      rest_counts.push_back(rest.size());
      all_rests.push_back(rest);
    }
    setup.knocks.insert(
        setup.knocks.end(), detections[p].knocks.begin(), detections[p].knocks.end());
  }
  setup.rests = all_rests;
  setup.acc_saturation = DetectSaturation(seq.acc, all_rests, config.saturation);
  setup.gyro_saturation = DetectSaturation(seq.gyro, all_rests, config.saturation);
  // The filter integrates the repaired gyroscope readings (and its
  // lever-arm slopes come from them).
  RepairedValues gyro_repair;
  if (!setup.gyro_saturation.levels.empty()) {
    gyro_repair = RepairClipped(seq.t, seq.gyro, setup.gyro_saturation);
    auto repaired = std::make_shared<Sequence>(seq);
    repaired->gyro = gyro_repair.values;
    filter->log = repaired;
  }
  // Left out of the accelerometer's likelihood: knocks, clipped accelerometer
  // samples, and the accelerometer samples of clipped gyroscope samples
  // (where the rate in the lever-arm term and the attitude are both wrong).
  if (!setup.knocks.empty() || !setup.acc_saturation.levels.empty() ||
      !setup.gyro_saturation.levels.empty()) {
    filter->left_out.assign(seq.size(), 0);
    for (int k : setup.knocks) filter->left_out[k] = 1;
    for (int k = 0; k < seq.size(); ++k) {
      filter->left_out[k] |= setup.acc_saturation.clipped[k] | setup.gyro_saturation.clipped[k];
    }
  }

  for (std::size_t p = 0; p < seq.parts.size(); ++p) {
    const SampleRange part = seq.parts[p];
    if (part.size() < 2) continue;
    const StationaryResult& det = detections[p];
    if (motion_var > 0.0) {
      for (int k = part.begin; k < part.end; ++k) {
        if (!det.at_rest[k - part.begin]) filter->extra_acc_variance[k] = motion_var;
      }
    }
    if (!filter->turning.empty()) {
      for (int k = part.begin; k < part.end; ++k) filter->turning[k] = !det.at_rest[k - part.begin];
    }
    // After a gyroscope clip the attitude is uncertain about the clipped
    // axis, and the rest of the turn's accelerometer samples would decide it
    // through their linear and centripetal accelerations, which a model
    // without the lever arm (the base model of model.free: auto) cannot
    // explain: they are left out up to the next rest, whose gravity
    // direction anchors it, for at most kClipHoldSeconds. Measured on
    // simulated fast turns clipped at 500 deg/s (scripts/motion_sweep.py
    // profiles): without the hold the base model stalls on 8 of 9 logs.
    if (!setup.gyro_saturation.levels.empty()) {
      for (int k = part.begin; k < part.end; ++k) {
        if (!setup.gyro_saturation.clipped[k]) continue;
        int e = k;
        while (e < part.end && !det.at_rest[e - part.begin] &&
               seq.t[e] - seq.t[k] < kClipHoldSeconds) {
          filter->left_out[e++] = 1;
        }
        k = e;
      }
    }
    if (lever_arm_active) {
      const LocalSlopes slopes = EstimateLocalSlopes(
          seq.t, filter->log->gyro, part, 0.0, config.angular_acceleration_window_s, gyro_var);
      for (int k = part.begin; k < part.end; ++k) {
        filter->gyro_rate_slope[k] = slopes.slope[k - part.begin];
        filter->gyro_rate_slope_variance[k] = slopes.variance[k - part.begin];
      }
    }
    FilterPart fp;
    fp.range = part;
    Eigen::Matrix3d unused;
    if (!det.segments.empty() && det.segments.front().begin <= part.begin + start_slack) {
      const SampleRange rest = det.segments.front();
      MeanAndCovariance(seq.acc, rest, &fp.initial_acc_mean, &unused);
      fp.tilt_variance = std::max(acc_var / (config.gravity * config.gravity * rest.size()), 1e-10);
    } else {
      const int n0 = std::max(1, std::min(part.size(), static_cast<int>(0.1 / period)));
      MeanAndCovariance(seq.acc, {part.begin, part.begin + n0}, &fp.initial_acc_mean, &unused);
      fp.tilt_variance = 0.09;
    }
    filter->parts.push_back(fp);
  }
  // A clipped gyroscope sample turns the filter by less than the body turned.
  // Its reading is repaired (framework/saturation.h: the mean of two shapes
  // fitted to the samples either side), and the step's attitude error gets
  // the repair's uncertainty about the clipped axis (accgyro_filter.h,
  // ExtraProcessNoise): a run's errors share their sign, so the run's angle
  // error has the s.d. sum_k sd_k dt_k, spread evenly over its L steps
  // (variance (sum)^2 / L each). The next rest re-anchors the attitude (the
  // hold above).
  if (!setup.gyro_saturation.levels.empty()) {
    filter->clip_variance.assign(seq.size(), Eigen::Vector3d::Zero());
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < seq.size();) {
        if (gyro_repair.error_sd[k][a] == 0.0) {
          ++k;
          continue;
        }
        int e = k;
        double angle_sd = 0.0;
        for (; e < seq.size() && gyro_repair.error_sd[e][a] > 0.0; ++e) {
          if (e + 1 < seq.size())
            angle_sd += gyro_repair.error_sd[e][a] * (seq.t[e + 1] - seq.t[e]);
        }
        for (int i = k; i < e; ++i) filter->clip_variance[i][a] = angle_sd * angle_sd / (e - k);
        k = e;
      }
    }
  }

  // The rest likelihood uses the same rests as the nuisance estimates.
  filter->gyro_rests =
      config.pool_rests ? setup.detection.segments : std::vector<SampleRange>{setup.rest};
  if (config.hold_attitude_at_rest) {
    filter->rest_step.assign(seq.size(), 0);
    for (const SampleRange& r : filter->gyro_rests) {
      for (int k = r.begin; k + 1 < r.end; ++k) filter->rest_step[k] = 1;
    }
  }

  // The start of D and b_a: the static fit of the rests puts the first
  // filter pass near the optimum (two to three fewer Gauss-Newton passes on
  // a many-pose log); it is upper triangular, the frame gauge with G free,
  // and a start the filter rotates away from when G is fixed.
  Eigen::Matrix3d gain0 = config.initial_gain;
  Eigen::Vector3d acc_bias0 = config.initial_acc_bias;
  if (config.static_start && is_free(kBlockGain) && is_free(kBlockAccBias)) {
    const imu::SphereFit fit = imu::FitSphere(rest_means, rest_counts, config.gravity);
    if (fit.ok) {
      gain0 = fit.D;
      acc_bias0 = fit.b;
      setup.start_note = "start: static fit of D and b_a to " + std::to_string(rest_means.size()) +
                         " rests (rms norm residual " + imu::FormatNumber(fit.rms_residual) +
                         " m/s^2)";
    } else {
      setup.start_note = "start: the configured D and b_a (static fit not used: " + fit.why + ")";
    }
  } else {
    setup.start_note = "start: the configured D and b_a";
  }

  ParameterLayout& layout = setup.layout;
  Eigen::VectorXd theta0 = PackTheta(gain0,
                                     acc_bias0,
                                     gyro_mean,
                                     filter->acc_noise_cov,
                                     filter->gyro_noise_cov,
                                     config.initial_gyro_gain);
  theta0.segment<3>(kLeverArmOffset) = config.initial_lever_arm;
  theta0[kMotionNoiseOffset] = std::log(
      config.initial_motion_noise_sd > 0.0 ? config.initial_motion_noise_sd : kMotionNoiseStart);
  theta0.segment<2>(kBodyMotionSdOffset).setConstant(std::log(kBodyMotionSdStart));
  theta0[kBodyMotionTimeOffset] = std::log(kBodyMotionTimeStart);
  layout = kTable.Layout(theta0, config.free);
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

std::vector<char> MotionMask(const AccGyroConfig& config,
                             const AccGyroFilter& filter,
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

bool HasFrozenWeights(const AccGyroConfig& config) {
  return config.robust.loss != RobustLoss::kGaussian ||
         (config.calibrated_motion_detector && config.motion_accel_sigma > 0.0);
}

double RefreezeAccGyro(const AccGyroConfig& config,
                       const Eigen::VectorXd& theta,
                       AccGyroFilter* filter,
                       bool smooth_only) {
  double change = 0.0;
  const int n = filter->log->size();
  if (!smooth_only && config.calibrated_motion_detector && config.motion_accel_sigma > 0.0) {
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
    const AccGyroSystem<double> system = filter->MakeSystem(theta.data());
    // A non-owning view: the cost runs once, here.
    const AccGyroCost cost(std::shared_ptr<const AccGyroFilter>(std::shared_ptr<void>(), filter));
    change = std::max(change,
                      RefreezeRobustWeights<AccGyroCost::kMeasurementDim>(
                          cost,
                          theta,
                          0,
                          [&](int k) { return filter->NominalMeasurementNoise(system, k); },
                          config.robust,
                          n,
                          &filter->noise_scale));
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
