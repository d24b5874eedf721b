#include "models/magnetometer/magnetometer_plugin.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include "framework/availability.h"
#include "framework/error.h"
#include "framework/prediction_error_problem.h"
#include "framework/robust_weight_sink.h"
#include "framework/stationary.h"
#include "models/imu/imu_apply.h"
#include "models/imu/imu_export.h"
#include "models/imu/imu_report.h"
#include "models/imu/imu_rests.h"
#include "models/magnetometer/magnetometer_motion.h"
#include "models/magnetometer/magnetometer_simulator.h"

PEMCAL_AUTODIFF_CLASS(pemcal::magnetometer::MagCost)

namespace pemcal {
namespace magnetometer {
namespace {

const char* const kDefaultFree[] = {
    accgyro::kBlockGain, accgyro::kBlockAccBias, kBlockMagGain, kBlockMagBias, kBlockDip};
// Distinct values a working magnetometer axis shows over a calibration's
// turns; a stuck or saturated one shows a handful.
constexpr int kMinDistinctValues = 10;

Eigen::VectorXd RowMajor(const Eigen::Matrix3d& m) {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
  return Eigen::Map<Eigen::VectorXd>(r.data(), 9);
}

std::string Fmt(double v) { return imu::FormatNumber(v); }

// The magnetometer column must carry a signal: fresh samples, each axis
// varying over more than a few values. Returns the number of fresh samples;
// *warning says so when some samples (fewer than half) are empty.
int CheckMagnetometerColumn(const Sequence& log,
                            const std::vector<char>& fresh,
                            std::string* warning) {
  int fresh_count = 0, finite = 0;
  for (std::size_t k = 0; k < log.mag.size(); ++k) {
    fresh_count += fresh[k] != 0;
    finite += log.mag[k].allFinite();
  }
  const char* names[3] = {"mx", "my", "mz"};
  if (finite < static_cast<int>(log.mag.size()) / 2) {
    throw Error(log.source + ": mx,my,mz: " + std::to_string(log.mag.size() - finite) + " of " +
                std::to_string(log.mag.size()) +
                " samples are empty; the magnetometer model needs the magnetometer on most of the "
                "log");
  }
  for (int i = 0; i < 3; ++i) {
    std::set<double> distinct;
    for (std::size_t k = 0; k < log.mag.size() && distinct.size() < kMinDistinctValues; ++k) {
      if (fresh[k]) distinct.insert(log.mag[k][i]);
    }
    if (static_cast<int>(distinct.size()) < kMinDistinctValues) {
      throw Error(log.source + ": " + names[i] + ": only " + std::to_string(distinct.size()) +
                  " distinct value(s) over the log (a missing, stuck or saturated sensor?); the "
                  "magnetometer model needs its field to change as the sensor turns");
    }
  }
  if (finite < static_cast<int>(log.mag.size())) {
    *warning = "mx,my,mz: " + std::to_string(log.mag.size() - finite) + " of " +
               std::to_string(log.mag.size()) +
               " samples are empty; the magnetometer is used where it has values";
  }
  if (fresh_count < 50) {
    throw Error(log.source + ": mx,my,mz: only " + std::to_string(fresh_count) +
                " fresh samples; the magnetometer model needs at least 50");
  }
  return fresh_count;
}

// Mean of the fresh magnetometer samples of a range, and their count.
int FreshMean(const Sequence& log,
              const std::vector<char>& fresh,
              SampleRange r,
              Eigen::Vector3d* mean) {
  int n = 0;
  mean->setZero();
  for (int k = r.begin; k < r.end; ++k) {
    if (!fresh[k]) continue;
    *mean += log.mag[k];
    ++n;
  }
  if (n > 0) *mean /= n;
  return n;
}

class MagProblem : public PredictionErrorProblem<MagFilter> {
 public:
  MagProblem(MagSetup setup, const MagConfig& config)
      : PredictionErrorProblem(setup.filter, std::move(setup.layout)),
        setup_(std::move(setup)),
        config_(config),
        initial_extra_acc_variance_(setup_.filter->inertial->extra_acc_variance),
        initial_disturbed_(setup_.filter->disturbed) {
    SetSamplePeriod(setup_.filter->log().MedianPeriod());
    if (setup_.filter->inertial->body_motion_active) {
      SetFilterProblem(MakeMagMotionProblem(setup_.filter, layout()));
    }
    // The accelerometer's frozen weights, as the accgyro model has them
    // (robust loss, calibrated motion mask), computed by the accelerometer
    // and gyroscope filter at the current estimate.
    // The magnetometer's weights come after the accelerometer's, from a run
    // of the whole filter at the same theta.
    const accgyro::AccGyroConfig& c = config_.inertial;
    const bool inertial_weights = accgyro::HasFrozenWeights(c);
    const bool mag_weights = config_.robust.loss != RobustLoss::kGaussian;
    const bool gate = config_.gate.norm_tolerance > 0.0;
    if (inertial_weights || mag_weights || gate) {
      const RobustOptions& outer = inertial_weights ? c.robust : config_.robust;
      SetFrozenWeights(
          {outer.max_outer_iterations,
           outer.weight_tolerance,
           [this, inertial_weights, mag_weights, gate](const Eigen::VectorXd& theta,
                                                       bool smooth_only) {
             double change = 0.0;
             if (inertial_weights) {
               change = accgyro::RefreezeAccGyro(
                   config_.inertial, theta, setup_.filter->inertial.get(), smooth_only);
             }
             if (gate && !smooth_only) change = std::max(change, RegateDisturbances(theta));
             if (mag_weights) change = std::max(change, RefreezeMagWeights(theta));
             return change;
           },
           [this] {
             setup_.filter->inertial->extra_acc_variance = initial_extra_acc_variance_;
             setup_.filter->inertial->noise_scale.clear();
             setup_.filter->noise_scale.clear();
             setup_.filter->disturbed = initial_disturbed_;
           },
           // The gate alone is a discrete data selection, like a mask.
           inertial_weights || mag_weights});
    }
  }

  std::vector<NamedValue> Report(const Eigen::VectorXd& theta) const override {
    const MagFilter& f = *setup_.filter;
    std::vector<NamedValue> out = accgyro::ReportAccGyro(*f.inertial, layout(), theta);
    const MagSystem<double> s = f.MakeSystem(theta.data());
    Quat<double> q0 = Quat<double>::Identity();
    Mat3<double> P0;
    f.InitialState(0, s, &q0, &P0);
    for (NamedValue& v : out) {
      // With the magnetometer the initial orientation has a yaw: x along the
      // horizontal field.
      if (v.name == "initial_orientation")
        v.values = Eigen::Vector4d(q0.w(), q0.x(), q0.y(), q0.z());
    }
    out.push_back({kBlockMagGain, 3, 3, theta.segment<9>(kMagGainOffset)});
    out.push_back({kBlockMagBias, 3, 1, theta.segment<3>(kMagBiasOffset)});
    out.push_back({kBlockDip, 1, 1, theta.segment<1>(kDipOffset)});
    out.push_back({"magnetometer.dip_angle_deg",
                   1,
                   1,
                   Eigen::VectorXd::Constant(1, theta[kDipOffset] * 180.0 / M_PI),
                   "deg"});
    out.push_back(
        {"magnetometer.noise_covariance", 3, 3, RowMajor(s.mag_noise_cov), "(log unit)^2"});
    if (filter_problem()) {
      for (NamedValue& v : accgyro::ReportBodyMotion(theta)) out.push_back(std::move(v));
    }
    return out;
  }

  std::vector<NamedValue> Extras() const override {
    const Sequence& log = setup_.filter->log();
    std::vector<NamedValue> out = {
        {"stationary.start_s",
         1,
         1,
         Eigen::VectorXd::Constant(1, log.t[setup_.inertial.rest.begin])},
        {"stationary.end_s",
         1,
         1,
         Eigen::VectorXd::Constant(1, log.t[setup_.inertial.rest.end - 1])},
        {"magnetometer_data.fresh_samples",
         1,
         1,
         Eigen::VectorXd::Constant(1, setup_.fresh_samples)},
        {"magnetometer_data.ellipsoid_rms_residual",
         1,
         1,
         Eigen::VectorXd::Constant(1, setup_.ellipsoid.rms_residual)}};
    if (config_.gate.norm_tolerance > 0.0) {
      long gated = 0;
      for (char d : setup_.filter->disturbed) gated += d != 0;
      out.push_back({"magnetometer_data.gated_samples", 1, 1, Eigen::VectorXd::Constant(1, gated)});
    }
    if (config_.robust.loss != RobustLoss::kGaussian) {
      // Fresh samples whose final weight is below 1/2: the disturbed field.
      long low = 0;
      for (double v : setup_.filter->noise_scale) low += v > 2.0;
      out.push_back(
          {"magnetometer_data.downweighted_samples", 1, 1, Eigen::VectorXd::Constant(1, low)});
    }
    return out;
  }

  std::string ChannelName(int j) const override {
    return j == 0 ? "accelerometer" : "magnetometer";
  }

  // Which channel misfits is in the reason (AssessModelFit names it); the
  // advice covers both.
  std::string MisfitAdvice() const override {
    std::vector<std::string> tries;
    const auto free = [&](const char* b) { return layout().Find(b)->free; };
    if (!free(kBlockMagNoiseSd)) {
      tries.push_back(
          "for the magnetometer, free magnetometer.noise_log_sd and "
          "magnetometer.noise_cholesky_offdiag (its rest spread may understate the "
          "turns')");
    }
    if (config_.robust.loss == RobustLoss::kGaussian) {
      tries.push_back(
          "model.magnetometer.robust: {loss: student_t} when iron or a magnet near "
          "the sensor disturbs the field at times");
    }
    if (config_.gate.norm_tolerance == 0.0 || config_.gate.norm_tolerance > 0.05) {
      tries.push_back("a tighter model.magnetometer.disturbance_gate.norm_tolerance (e.g. 0.05)");
    }
    tries.push_back(std::string("for the accelerometer, ") +
                    (free(accgyro::kBlockGyroBias) ? "" : "free gyroscope.bias; ") +
                    "model.motion_accel_sigma: 1.0 when the hand also moved the sensor along a "
                    "path (the turns then carry the attitude only), or a robust loss "
                    "(model.robust.loss: student_t)");
    tries.push_back("check data.units and the time column");
    std::string out;
    for (const auto& t : tries) out += (out.empty() ? "" : "; ") + t;
    return out;
  }

  std::string Advice(const std::vector<std::string>& entries) const override {
    std::vector<std::string> inertial, mag;
    for (const std::string& e : entries) {
      (e.rfind("magnetometer.", 0) == 0 ? mag : inertial).push_back(e);
    }
    std::string out = inertial.empty() ? "" : accgyro::AccGyroAdvice(inertial);
    if (!mag.empty()) {
      out += std::string(out.empty() ? "" : "; ") +
             "turn about at least two axes that are not parallel to the local field, so that "
             "the field is seen in many directions of the sensor (the ellipsoid), and rest "
             "before the turns";
    }
    return out;
  }

  bool Attitude(const Eigen::VectorXd& theta,
                AttitudeEstimate estimate,
                std::vector<AttitudeSample>* out) const override {
    if (filter_problem()) return MagMotionAttitude(*setup_.filter, theta, estimate, out);
    return imu::AttitudeTrace(cost(), theta, estimate, setup_.filter->log().t, out);
  }

  std::vector<ReportFigure> Figures(const Eigen::VectorXd& theta) const override {
    return accgyro::AccGyroFigures(setup_.inertial, config_.inertial, theta);
  }
  std::vector<NamedValue> FitChecks(const Eigen::VectorXd& theta) const override {
    return accgyro::AccGyroFitChecks(setup_.inertial, config_.inertial, theta);
  }

  std::string Preamble() const override {
    const Sequence& log = setup_.filter->log();
    std::ostringstream ss;
    ss << "rest detected: " << Fmt(log.Elapsed(setup_.inertial.rest.begin)) << " s to "
       << Fmt(log.Elapsed(setup_.inertial.rest.end - 1))
       << " s\n  magnetometer: " << setup_.fresh_samples << " fresh samples of " << log.size();
    if (config_.gate.norm_tolerance > 0.0) {
      ss << ", " << setup_.gated_samples << " set aside at the start (another field)";
    }
    ss << "; " << setup_.start_note;
    if (!setup_.start_warning.empty()) ss << "\n  warning: " << setup_.start_warning;
    ss << "\n  free blocks:";
    for (const auto& b : layout().blocks()) {
      if (b.free) ss << " " << b.name;
    }
    return ss.str();
  }

 private:
  // The disturbance gate at theta's D_m, o_m; 1 when it changed, else 0.
  double RegateDisturbances(const Eigen::VectorXd& theta) {
    MagFilter& f = *setup_.filter;
    std::vector<char> gated = GateDisturbances(config_.gate,
                                               f.log(),
                                               f.fresh,
                                               BlockMatrix<3, 3>(theta.data(), kMagGainOffset),
                                               theta.segment<3>(kMagBiasOffset));
    const bool changed = gated != f.disturbed;
    f.disturbed = std::move(gated);
    return changed ? 1.0 : 0.0;
  }

  // The weight step of the magnetometer channel (framework/robust_weight_sink.h).
  double RefreezeMagWeights(const Eigen::VectorXd& theta) {
    MagFilter& f = *setup_.filter;
    const MagSystem<double> system = f.MakeSystem(theta.data());
    return RefreezeRobustWeights<3>(
        cost(),
        theta,
        1,
        [&](int) { return system.mag_noise_cov; },
        config_.robust,
        f.log().size(),
        &f.noise_scale);
  }

  MagSetup setup_;
  MagConfig config_;
  std::vector<double> initial_extra_acc_variance_;  ///< from the rest detector
  std::vector<char> initial_disturbed_;             ///< the gate at the start
};

class MagPlugin : public ModelPlugin {
 public:
  std::unique_ptr<ModelConfig> ParseCalibration(const ConfigNode& model) const override {
    return std::make_unique<MagConfig>(ParseMagConfig(model));
  }
  std::unique_ptr<CalibrationProblem> CreateProblem(
      const ModelConfig& config, std::shared_ptr<const Sequence> log) const override {
    const auto& c = dynamic_cast<const MagConfig&>(config);
    return std::make_unique<MagProblem>(SetUpMagnetometer(c, std::move(log)), c);
  }
  std::unique_ptr<Simulator> ParseSimulation(const ConfigNode& model,
                                             const ConfigNode& simulation) const override {
    const double gravity = model.GetDouble("gravity", 9.81, 1.0, 30.0);
    ParseMagConfig(model);  // calibration keys of the same file
    return MakeMagSimulator(ParseMagSimulationOptions(simulation, gravity));
  }
  Sequence Apply(const ConfigNode& parameters, const Sequence& log) const override {
    const ConfigNode mag = parameters.Section("magnetometer");
    const Eigen::Matrix3d D_m = imu::ReadMatrix(mag, "gain_misalignment");
    const Eigen::Vector3d o_m = imu::ReadVector(mag, "bias");
    parameters.ThrowIfErrors();
    Sequence out = accgyro::ApplyAccGyro(parameters, log);
    if (!out.has_magnetometer()) {
      throw Error(log.source + ": no magnetometer columns (mx, my, mz) to calibrate");
    }
    imu::ApplyInverseAffine(
        imu::InverseOrThrow(D_m, parameters.Where("magnetometer.gain_misalignment")),
        o_m,
        &out.mag);
    return out;
  }
  std::vector<std::string> BlockNames() const override { return MagTable().ListText(); }
  std::string CalibratedOutput() const override {
    return "accelerometer: D^-1 (y_a - b_a); gyroscope: G^-1 (y_g - b_g) (G = I when not "
           "estimated); magnetometer: D_m^-1 (y_m - o_m), the field direction (unit norm)";
  }
  std::vector<std::pair<std::string, std::string>> ExportFormats() const override {
    return imu::ImuExportFormats();
  }
  std::vector<std::pair<std::string, std::string>> Export(
      const ConfigNode& result, const std::string& format) const override {
    return imu::ExportImu(imu::ReadImuCalibration(result), format);
  }
};

}  // namespace

const BlockTable& MagTable() {
  static const BlockTable table(accgyro::kAccGyroBlocks, kMagnetometerBlocks);
  return table;
}

MagConfig ParseMagConfig(const ConfigNode& model) {
  MagConfig c;
  c.inertial = accgyro::ParseAccGyroConfig(model, &MagTable());
  if (!model.Has("free")) c.inertial.free.assign(std::begin(kDefaultFree), std::end(kDefaultFree));
  if (c.inertial.select) {
    model.AddError("free",
                   "'auto' is not available for the magnetometer model; list the blocks to "
                   "estimate (`pemcal list` shows them)");
  }
  c.repeats_are_held = model.Section("magnetometer").GetBool("repeats_are_held", true);
  c.robust = ParseRobustOptions(model.Section("magnetometer").Section("robust"));
  const ConfigNode gate = model.Section("magnetometer").Section("disturbance_gate");
  c.gate.norm_tolerance = gate.GetDouble("norm_tolerance", c.gate.norm_tolerance, 0.0, 10.0);
  c.gate.window_s = gate.GetDouble("window_s", c.gate.window_s, 1e-3, 1e3);
  c.gate.hold_s = gate.GetDouble("hold_s", c.gate.hold_s, 0.0, 1e4);
  const ConfigNode init = model.Section("initial").Section("magnetometer");
  if (init.IsDefined()) {
    for (const char* key : {"gain_misalignment", "bias", "dip_angle_deg"}) {
      if (!init.Has(key))
        init.AddError(key,
                      "missing; give all three of gain_misalignment, bias "
                      "and dip_angle_deg, or none (start from the data)");
    }
    c.initial_given = true;
    c.initial_gain = init.GetMatrix3("gain_misalignment", c.initial_gain);
    c.initial_bias = init.GetVector("bias", c.initial_bias, 3);
    c.initial_dip = init.GetDouble("dip_angle_deg", 0.0, -90.0, 90.0) * M_PI / 180.0;
  }
  return c;
}

FieldAlignment AlignField(const std::vector<Eigen::Vector3d>& up,
                          const std::vector<Eigen::Vector3d>& h) {
  FieldAlignment out;
  const std::size_t n = std::min(up.size(), h.size());
  if (n < 20) {
    out.why = "too few samples";
    return out;
  }
  // Rows (vec(u h^T), -1) . (vec(W), s) = 0 with W = U^T, row-major vec.
  Eigen::Matrix<double, 10, 10> scatter = Eigen::Matrix<double, 10, 10>::Zero();
  double mean_vertical = 0.0;
  for (std::size_t t = 0; t < n; ++t) {
    Eigen::Matrix<double, 10, 1> row;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) row[3 * i + j] = up[t][i] * h[t][j];
    }
    row[9] = -1.0;
    scatter.noalias() += row * row.transpose();
    mean_vertical += up[t].dot(h[t]);
  }
  mean_vertical /= n;
  // The attitudes must turn the vertical through the body (turns about at
  // least two axes): else U is not determined (as the ellipsoid's coverage).
  Eigen::Vector3d up_mean = Eigen::Vector3d::Zero();
  for (std::size_t t = 0; t < n; ++t) up_mean += up[t];
  up_mean /= n;
  Eigen::Matrix3d up_spread = Eigen::Matrix3d::Zero();
  for (std::size_t t = 0; t < n; ++t)
    up_spread += (up[t] - up_mean) * (up[t] - up_mean).transpose();
  const Eigen::Vector3d extent =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(up_spread).eigenvalues();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 10, 10>> eig(scatter);
  if (eig.info() != Eigen::Success || !(extent[0] > 0.01 * extent[2])) {
    // No misalignment; the dip from the mean vertical component.
    out.why = "the turns do not move the vertical through every body axis";
    out.dip = std::asin(std::clamp(mean_vertical, -1.0, 1.0));
    return out;
  }
  Eigen::Matrix<double, 10, 1> z = eig.eigenvectors().col(0);
  Eigen::Matrix3d W;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) W(i, j) = z[3 * i + j];
  }
  if (W.determinant() < 0.0) {
    W = -W;
    z = -z;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(W, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0.0) {
    out.why = "the misalignment estimate is a reflection";
    out.dip = std::asin(std::clamp(mean_vertical, -1.0, 1.0));
    return out;
  }
  const double scale = svd.singularValues().mean();
  out.U = R.transpose();  // W = U^T
  out.dip = std::asin(std::clamp(z[9] / scale, -1.0, 1.0));
  out.ok = true;
  return out;
}

std::vector<char> GateDisturbances(const DisturbanceGate& gate,
                                   const Sequence& log,
                                   const std::vector<char>& fresh,
                                   const Eigen::Matrix3d& D_m,
                                   const Eigen::Vector3d& o_m) {
  const int n = log.size();
  std::vector<char> out(n, 0);
  Eigen::Matrix3d D_inv;
  bool invertible = false;
  D_m.computeInverseWithCheck(D_inv, invertible);
  if (!invertible || gate.norm_tolerance <= 0.0) return out;
  // The fresh samples of the trailing window: (time, |norm - 1|).
  std::vector<std::pair<double, double>> window;
  std::size_t head = 0;
  double sum = 0.0;
  double last_violation = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    if (!fresh[k]) continue;
    const double dev = std::abs((D_inv * (log.mag[k] - o_m)).norm() - 1.0);
    window.emplace_back(log.t[k], dev);
    sum += dev;
    while (window[head].first <= log.t[k] - gate.window_s) sum -= window[head++].second;
    const double mean = sum / static_cast<double>(window.size() - head);
    if (mean > gate.norm_tolerance) last_violation = log.t[k];
    out[k] = log.t[k] - last_violation <= gate.hold_s;
  }
  return out;
}

MagSetup SetUpMagnetometer(const MagConfig& config, std::shared_ptr<const Sequence> log) {
  const Sequence& seq = *log;
  if (!seq.has_magnetometer()) {
    throw Error(seq.source +
                ": no magnetometer columns (mx, my, mz); the magnetometer model needs "
                "them (model name accgyro calibrates without)");
  }
  MagSetup out;
  out.inertial = accgyro::SetUpAccGyro(config.inertial, log);
  auto filter = std::make_shared<MagFilter>();
  filter->inertial = out.inertial.filter;
  AvailabilityOptions availability;
  availability.repeats_are_held = config.repeats_are_held;
  filter->fresh = FreshSamples(seq.mag, availability);
  std::string column_warning;
  out.fresh_samples = CheckMagnetometerColumn(seq, filter->fresh, &column_warning);

  // Steps 1-3 (file comment of the header), unless the start is given.
  const Eigen::VectorXd inertial_theta = out.inertial.layout.values();
  Eigen::Matrix3d D_m = config.initial_gain;
  Eigen::Vector3d o_m = config.initial_bias;
  double dip = config.initial_dip;
  std::vector<Eigen::Vector3d> samples;
  std::vector<double> times;
  for (int k = 0; k < seq.size(); ++k) {
    if (filter->fresh[k]) samples.push_back(seq.mag[k]), times.push_back(seq.t[k]);
  }
  // Windows of another field (a magnet near the sensor for a while) are
  // left out of the start; without an ellipsoid (too few directions) the
  // sphere, whose blocks the identifiability verdict then flags.
  out.ellipsoid = imu::FitEllipsoidRobust(samples, times);
  std::string fit_note;
  if (out.ellipsoid.ok) {
    fit_note = "ellipsoid fit (rms norm residual " + Fmt(out.ellipsoid.rms_residual) + ")";
    if (out.ellipsoid.dropped_windows > 0) {
      fit_note += ", " + std::to_string(out.ellipsoid.dropped_windows) +
                  " window(s) of 5 s seeing another field left out";
    }
  } else {
    const std::string why = out.ellipsoid.why;
    out.ellipsoid = imu::FitSphereStart(samples, {});
    out.start_warning = "the magnetometer's ellipsoid is not determined by this log (" + why +
                        "); started from " +
                        (out.ellipsoid.why == "sphere" ? "a sphere fit" : "the median field norm") +
                        ": see the identifiability verdict of the magnetometer blocks";
    fit_note = out.ellipsoid.why == "sphere" ? "sphere fit (no ellipsoid: " + why + ")"
                                             : "median norm (no ellipsoid: " + why + ")";
  }
  if (!config.initial_given) {
    const accgyro::AccGyroCost inertial_cost(out.inertial.filter);
    std::vector<AttitudeSample> attitude;
    if (!imu::FilteredAttitudes(inertial_cost, inertial_theta, seq.t, &attitude)) {
      throw Error(seq.source + ": the accelerometer and gyroscope filter fails at its start");
    }
    const Eigen::Matrix3d D_inv = out.ellipsoid.D.inverse();
    std::vector<Eigen::Vector3d> up, h;
    int i = 0;
    for (int k = 0; k < seq.size(); ++k) {
      if (!filter->fresh[k]) continue;
      const bool kept = out.ellipsoid.kept.empty() || out.ellipsoid.kept[i];
      ++i;
      if (!kept) continue;
      up.push_back(attitude[k].q.toRotationMatrix().row(2).transpose());  // R^T e_z
      h.push_back(D_inv * (seq.mag[k] - out.ellipsoid.o));
    }
    out.alignment = AlignField(up, h);
    D_m = out.ellipsoid.D * out.alignment.U;
    o_m = out.ellipsoid.o;
    dip = out.alignment.dip;
    out.start_note = "start: " + fit_note + ", " +
                     (out.alignment.ok ? std::string("misalignment and dip from the vertical")
                                       : "no misalignment (" + out.alignment.why + ")") +
                     ", dip " + Fmt(dip * 180.0 / M_PI) + " deg";
  } else {
    out.start_note = "start: model.initial.magnetometer";
  }

  if (config.gate.norm_tolerance > 0.0) {
    filter->disturbed = GateDisturbances(config.gate, seq, filter->fresh, D_m, o_m);
    out.gated_samples =
        static_cast<int>(std::count(filter->disturbed.begin(), filter->disturbed.end(), char{1}));
  }

  // Sigma_m from the fresh samples of the first rest; else from the fit.
  const SampleRange rest = out.inertial.rest;
  std::vector<Eigen::Vector3d> rest_fresh;
  for (int k = rest.begin; k < rest.end; ++k) {
    if (filter->fresh[k]) rest_fresh.push_back(seq.mag[k]);
  }
  Eigen::Matrix3d Sigma_m;
  if (rest_fresh.size() >= 5) {
    Eigen::Vector3d mean;
    MeanAndCovariance(rest_fresh, {0, static_cast<int>(rest_fresh.size())}, &mean, &Sigma_m);
  } else {
    const double sd = std::max(out.ellipsoid.rms_residual, 1e-3) * D_m.norm() / std::sqrt(3.0);
    Sigma_m = Eigen::Matrix3d::Identity() * sd * sd;
  }
  // A quantised sensor can show no spread at rest: a floor of 1e-6 of the
  // field's scale (as the accelerometer's 1e-8 (m/s^2)^2).
  const double floor = 1e-12 * D_m.squaredNorm();
  for (int i = 0; i < 3; ++i) Sigma_m(i, i) = std::max(Sigma_m(i, i), floor);

  // Each part's yaw start: the first rest of the first part when the part
  // starts there, else the first 0.1 s.
  const Eigen::Matrix3d D_m_inv = D_m.inverse();
  const double unit_var = (D_m_inv * Sigma_m * D_m_inv.transpose()).trace() / 3.0;
  const double horizontal2 = std::max(1e-3, std::cos(dip) * std::cos(dip));
  const double period = seq.MedianPeriod();
  const int start_slack =
      static_cast<int>(std::lround(0.5 * config.inertial.stationary.window_s / period)) + 2;
  for (int p = 0; p < filter->NumParts(); ++p) {
    const SampleRange part = filter->Part(p);
    SampleRange window{
        part.begin, std::min(part.end, part.begin + std::max(1, static_cast<int>(0.1 / period)))};
    if (p == 0 && rest.begin <= part.begin + start_slack) window = {part.begin, rest.end};
    MagPart mp;
    const int n = FreshMean(seq, filter->fresh, window, &mp.mean);
    mp.has_mean = n > 0;
    mp.yaw_variance = mp.has_mean ? std::max(1e-10, unit_var / (n * horizontal2)) : 1.0;
    filter->parts.push_back(mp);
  }

  // The layout: accgyro's start and free entries, then the magnetometer's.
  // Without an ellipsoid the log does not determine D_m (nor o_m without
  // a sphere): those blocks stay at the start, said in the warning.
  std::vector<std::string> free = config.inertial.free;
  const bool fallback_start = !out.start_warning.empty();
  if (!config.initial_given && fallback_start) {
    std::vector<std::string> held;
    for (const char* b : {kBlockMagGain, kBlockMagBias}) {
      if (std::string(b) == kBlockMagBias && out.ellipsoid.why == "sphere") continue;
      const auto it = std::find(free.begin(), free.end(), b);
      if (it == free.end()) continue;
      free.erase(it);
      held.push_back(b);
    }
    for (const std::string& b : held) out.start_warning += "; " + b + " held at the start";
  }
  if (!column_warning.empty()) {
    out.start_warning =
        column_warning + (out.start_warning.empty() ? "" : "; " + out.start_warning);
  }
  Eigen::VectorXd theta0(kNumParameters);
  theta0.head(accgyro::kNumParameters) = inertial_theta;
  SetBlock(&theta0, kMagGainOffset, D_m);
  SetBlock(&theta0, kMagBiasOffset, o_m);
  theta0[kDipOffset] = dip;
  const auto chol = CholeskyParameters<3>(Sigma_m);
  SetBlock(&theta0, kMagNoiseLogSdOffset, chol.head<3>());
  SetBlock(&theta0, kMagNoiseOffdiagOffset, chol.tail<3>());
  out.layout = MagTable().Layout(theta0, free);
  for (const ParameterBlock& b : out.inertial.layout.blocks()) {
    if (!b.entry_free.empty()) out.layout.SetEntryMask(b.name, b.entry_free);
  }
  out.filter = filter;
  return out;
}

void RegisterMagnetometer(ModelRegistry* registry) {
  registry->Add("magnetometer",
                "magnetometer D_m, o_m and dip jointly with the accelerometer and gyroscope in one "
                "EKF; yaw from the field (EKF prediction-error ML)",
                [] { return std::make_unique<MagPlugin>(); });
}

}  // namespace magnetometer
}  // namespace pemcal
