// Simulated accelerometer + gyroscope logs with known parameters. By default
// they follow the accgyro model exactly (gravity only, no linear
// acceleration); hand-like dynamics and outliers that the model does not
// describe can be added to test robustness:
//   - smooth turns: the rate rises and falls as (A/T)(1 - cos(2 pi t/T)),
//     so the body has angular acceleration alpha;
//   - a lever arm r (body frame, m): the sensor sits at r from the centre of
//     rotation and measures f_b = R^T f_n + alpha x r + omega x (omega x r);
//   - outliers: a share of accelerometer samples (or of the moving ones)
//     gets a spike N(0, s^2 I);
//   - hand acceleration on the moving samples (those of the turns), in the
//     navigation frame: white N(0, s^2 I) per sample, and a translation
//     along a path during each turn; the sensor measures
//     f_b = R^T (f_n + a_n), f_n = (0, 0, g).
//
// Default profile: the poster's protocol — rest, then one constant-rate
// 360 deg turn about body x, y and z, with rests between, starting level.
// (A turn about z from level is uninformative: docs/theory.md section 3.4.)
//
// YAML (section `simulation`):
//   sample_rate_hz: 100
//   initial_orientation_deg: [roll, pitch, yaw]       # ZYX, default level
//   profile:                                          # in order
//     - {rest: 1.0}                                   # seconds
//     - {turn: x, angle_deg: 360, duration: 4.0}      # body axis x|y|z|xy|xz|yz
//                                                     # (xy: the diagonal x+y)
//   repeat: 1                                         # profile repetitions
//   noise: {accelerometer_sigma: 0.3, gyroscope_sigma: 0.1}  # per axis; m/s^2, rad/s
//   truth: {accelerometer: {gain_misalignment: [[..]], bias: [..]},
//           gyroscope: {bias: [..], gain_misalignment: [[..]]}}
//   random_truth: {gain_sigma: 0, acc_bias_sigma: 0, gyro_bias_sigma: 0,
//                  acc_noise_log_sigma: 0, gyro_noise_log_sigma: 0}
//     # per-run Gaussian spread added to `truth` (seeded); the noise s.d. of
//     # each axis is multiplied by exp(N(0, log_sigma^2)) (its own stream:
//     # with 0 every other sample of a seed is unchanged)
//   turn_shape: constant                              # constant | smooth
//   rate_perturbation_sigma: 0                        # rad/s, random rate during turns
//   lever_arm_m: [0, 0, 0]                            # body frame, m
//   outliers: {fraction: 0, sigma: 5.0, where: all}   # share of samples; m/s^2;
//                                                     # all | moving (the turns' samples)
//   hand_acceleration_sigma: 0                        # m/s^2 per axis, white, moving samples
//   translation: {amplitude_m: [0.1, 0.3], cycles: [1, 3]}  # absent: none; per turn
//     # p(t) = A d sin^4(pi n t / T), d a random unit vector, A uniform in
//     # amplitude_m (within [0, 0.5]), n a whole number uniform in cycles
//   timing_jitter: 0                                  # each step lasts dt (1 + u),
//                                                     # u uniform in +-jitter
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_SIMULATOR_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_SIMULATOR_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "framework/config.h"
#include "framework/model_plugin.h"

namespace pemcal {
namespace accgyro {

struct ProfileSegment {
  double duration_s = 1.0;
  /// -1: rest; 0, 1, 2: turn about body x, y, z; 3, 4, 5: about the
  /// diagonals x+y, x+z, y+z (TurnAxis).
  int axis = -1;
  double angle_rad = 0.0;
};

struct SimulationOptions {
  double sample_rate_hz = 100.0;
  double gravity = 9.81;
  Eigen::Vector3d initial_rpy_deg = Eigen::Vector3d::Zero();
  std::vector<ProfileSegment> profile;
  int repeat = 1;
  double acc_sigma = 0.3;   ///< m/s^2
  double gyro_sigma = 0.1;  ///< rad/s
  Eigen::Matrix3d gain = Eigen::Matrix3d::Identity();
  Eigen::Vector3d acc_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gyro_gain = Eigen::Matrix3d::Identity();  ///< G in y_g = G omega + b_g + v
  double gain_sigma = 0.0, acc_bias_sigma = 0.0, gyro_bias_sigma = 0.0;
  /// Per-run spread of each axis's noise s.d.: sigma_i = sigma exp(s n_i),
  /// n_i ~ N(0, 1) (log-normal, so positive).
  double acc_noise_log_sigma = 0.0, gyro_noise_log_sigma = 0.0;
  bool smooth_turns = false;
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();  ///< m, body frame
  double outlier_fraction = 0.0;
  double outlier_sigma = 5.0;  ///< m/s^2 per axis
  double timing_jitter = 0.0;  ///< irregular sampling: relative spread of the step
  /// A random body rate added during turns (rad/s, s.d. per axis): a
  /// first-order Gauss-Markov process of time constant 1 s, from its own
  /// random stream (a hand that does not turn about one axis exactly).
  double rate_perturbation = 0.0;
  /// Outliers only on the moving samples (`outliers.where: moving`).
  bool outliers_moving_only = false;
  /// White hand acceleration on the moving samples (m/s^2 per axis,
  /// navigation frame), from its own random stream.
  double hand_acceleration_sigma = 0.0;
  /// A translation during each turn (TranslationPath), from its own stream.
  bool translation = false;
  Eigen::Vector2d translation_amplitude_m = Eigen::Vector2d(0.1, 0.3);  ///< [min, max]
  int translation_cycles_min = 1, translation_cycles_max = 3;

  /// The poster protocol: rest 1 s, x/y/z turns of 4 s with 1 s rests.
  static std::vector<ProfileSegment> PosterProfile();
};

SimulationOptions ParseSimulationOptions(const ConfigNode& simulation, double gravity);

/// The unit body axis of a turn (ProfileSegment::axis >= 0).
Eigen::Vector3d TurnAxis(int axis);

/// The hand's translation during one turn of duration T, navigation frame:
/// p(t) = A d sin^4(w t), w = pi n / T, for t in [0, T]: n out-and-back
/// excursions, zero position, velocity and acceleration at both ends, content
/// at n / T and 2 n / T Hz (sin^4 x = 3/8 - cos(2x)/2 + cos(4x)/8). The
/// simulator evaluates it at the nominal sample times s / sample_rate_hz.
struct TranslationPath {
  Eigen::Vector3d displacement = Eigen::Vector3d::Zero();  ///< A d (m)
  int cycles = 1;                                          ///< n
  double duration_s = 1.0;                                 ///< T
  /// Position, velocity and acceleration at t (analytic derivatives).
  void At(double t, Eigen::Vector3d* p, Eigen::Vector3d* v, Eigen::Vector3d* a) const;
};

/// Truth of one run: options' truth plus the seeded random spread.
struct SimulatedTruth {
  Eigen::Matrix3d gain;
  Eigen::Vector3d acc_bias, gyro_bias;
  Eigen::Matrix3d gyro_gain;
  /// Noise s.d. of each axis (acc_sigma, gyro_sigma times the random spread).
  Eigen::Vector3d acc_noise_sd = Eigen::Vector3d::Zero(), gyro_noise_sd = Eigen::Vector3d::Zero();
  Eigen::Quaterniond initial_orientation;
  /// q_nb at every sample (what a sensor in the navigation frame sees there,
  /// e.g. a magnetometer channel added to the log).
  std::vector<Eigen::Quaterniond> orientation;
  /// The body's acceleration at every sample in the navigation frame (m/s^2):
  /// the white hand acceleration plus the translation's (not the outliers;
  /// zero where there is none).
  std::vector<Eigen::Vector3d> nav_acceleration;
  /// The translation's position at every sample (m; zero outside the turns).
  std::vector<Eigen::Vector3d> nav_position;
};

/// Simulates one log. Deterministic for a given seed.
Sequence Simulate(const SimulationOptions& options, std::uint64_t seed, SimulatedTruth* truth);

/// The truth of a run as the result names it (Simulator::Run's `truth`).
std::vector<NamedValue> TruthValues(const SimulationOptions& options, const SimulatedTruth& truth);

std::unique_ptr<Simulator> MakeSimulator(const SimulationOptions& options);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_SIMULATOR_H_
