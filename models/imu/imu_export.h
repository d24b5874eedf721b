// An IMU calibration in the file formats other tools read (README, "Use the
// result"). Shared by the IMU model plugins.
//
// pemcal's model (docs/theory.md section 1), units as `pemcal apply` reads a
// log (m/s^2, rad/s; a log in g or deg/s is converted when it is loaded):
//   y_a = D a + b_a + e_a,  calibrated a = D^-1 (y_a - b_a)
//   y_g = G w + b_g + e_g,  calibrated w = G^-1 (y_g - b_g)      (G = I when fixed)
//   e_a ~ N(0, Sigma_a), e_g ~ N(0, Sigma_g) per sample at sample_rate_hz.
// Each format below states the target's own formula and how D, G, b_a, b_g
// map onto it; tests/models/imu_export_test.cc applies each target's formula
// to the exported numbers and compares with `apply`.
//
//   kalibr    Kalibr imu.yaml: update_rate and the noise densities
//             sigma / sqrt(rate), sigma the root mean square of the three
//             axes' standard deviations (Kalibr's noise is isotropic). The
//             random walks are not estimated by pemcal: the file says so in a
//             comment and leaves them for an Allan-variance analysis.
//   openvins  OpenVINS kalibr_imu_chain.yaml, model "rpng": OpenVINS corrects
//             a = R_ACCtoIMU Da (a_m - b_a), w = R_GYROtoIMU Dw (w_m - b_g - Tg a)
//             with Da = Ta^-1, Dw = Tw^-1 upper triangular and R_XtoIMU =
//             R_IMUtoX^T. D^-1 = Q U (QR, diag(U) > 0) gives R_IMUtoACC = Q^T,
//             Ta = U^-1; G^-1 likewise; Tg = 0. Biases are OpenVINS states: the
//             result's values are written as comments, to start them from.
//   imu_tk    two imu_tk CalibratedTriad files, <output>_acc.calib and
//             <output>_gyro.calib: x = T K (y - B), K = diag(M_ii), T = M K^-1
//             (unit diagonal) with M = D^-1 (G^-1); T is upper triangular, as
//             imu_tk's accelerometer model has it, when D is.
//   imucal    imucal's Ferraris calibration JSON: a = R_a^-1 K_a^-1 (y_a - b_a),
//             w = R_g^-1 K_g^-1 (y_g - K_ga a - b_g): K_a = diag(|row i of D|),
//             R_a = K_a^-1 D (unit rows, the Ferraris convention), K_g, R_g from
//             G likewise, K_ga = 0; units m/s^2 and rad/s in and out.
#ifndef PEMCAL_MODELS_IMU_IMU_EXPORT_H_
#define PEMCAL_MODELS_IMU_IMU_EXPORT_H_

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "framework/config.h"

namespace pemcal {
namespace imu {

struct ImuCalibration {
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();    ///< accelerometer gain/misalignment
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();      ///< m/s^2
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();    ///< gyroscope gain/misalignment
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();      ///< rad/s
  Eigen::Matrix3d Sigma_a = Eigen::Matrix3d::Zero();  ///< (m/s^2)^2 per sample
  Eigen::Matrix3d Sigma_g = Eigen::Matrix3d::Zero();  ///< (rad/s)^2 per sample
  double sample_rate_hz = 0.0;
  std::string source;  ///< the result file, named in the exported files
};

/// The calibration of a result file (root node): parameters.accelerometer
/// {gain_misalignment, bias, noise_covariance}, parameters.gyroscope {bias,
/// noise_covariance, gain_misalignment (optional: I)}, sample_rate_hz.
/// Missing keys are reported to the node; D and G must be invertible with
/// a positive determinant (Error naming the key otherwise).
ImuCalibration ReadImuCalibration(const ConfigNode& result);

/// The formats above as (name, description), and their files as (suffix, text).
std::vector<std::pair<std::string, std::string>> ImuExportFormats();
std::vector<std::pair<std::string, std::string>> ExportImu(const ImuCalibration& c,
                                                           const std::string& format);

/// The keys the reader of a format requires in its file, as that reader
/// reads them (the sources are named in imu_export.cc). `pemcal export`
/// checks the written text for each (RequiredKeysMissing) and warns of the
/// missing ones; a key pemcal learns to write leaves the warning by itself.
struct RequiredKey {
  std::string name;
  std::string unit;  ///< empty: none said
  /// What to do when the file lacks it; empty: pemcal writes it.
  std::string how;
};
struct FormatRequirements {
  std::string format;
  std::string consumer;  ///< the reader, as the warning names it
  std::vector<RequiredKey> keys;
  bool has_rostopic = false;  ///< the file names its ROS topic (`rostopic:`)
};
/// Every format above that has required keys or a topic.
const std::vector<FormatRequirements>& ImuFormatRequirements();
/// The entry of `format`; nullptr when it has none (imu_tk: no keys).
const FormatRequirements* FindFormatRequirements(const std::string& format);
/// The keys no line of `text` sets: a key is set by a line whose first token
/// is `name:` or `"name":` (a comment mentioning it does not count).
std::vector<RequiredKey> RequiredKeysMissing(const std::string& text,
                                             const std::vector<RequiredKey>& keys);

/// The topic the kalibr and openvins files name unless told otherwise.
inline constexpr const char* kDefaultRosTopic = "/imu0";
/// Empty if `topic` is a ROS graph name (a letter, '/' or '~' first; then
/// letters, digits, '_' and '/'), else what is wrong with it.
std::string RosTopicProblem(const std::string& topic);
/// `text` with the value of its `rostopic:` line replaced by `topic` (the
/// line's indentation kept); throws Error if the text has no such line.
std::string WithRosTopic(const std::string& text, const std::string& topic);

/// M = Q U with Q a rotation and U upper triangular with a positive
/// diagonal (det M > 0). Exposed for the tests.
void RotationTimesUpper(const Eigen::Matrix3d& M, Eigen::Matrix3d* Q, Eigen::Matrix3d* U);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_IMU_EXPORT_H_
