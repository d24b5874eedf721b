#include "models/imu/imu_export.h"

#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "framework/error.h"
#include "models/imu/imu_apply.h"

namespace pemcal {
namespace imu {
namespace {

// Every number with 17 significant digits: read back, it is the same double.
std::string Num(double x) {
  if (x == 0.0) x = 0.0;  // no "-0" in the files
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

// [a, b, c]
std::string Row(const Eigen::RowVector3d& r) {
  return "[" + Num(r[0]) + ", " + Num(r[1]) + ", " + Num(r[2]) + "]";
}
// [[..], [..], [..]]: a list of rows.
std::string Nested(const Eigen::Matrix3d& M) {
  return "[" + Row(M.row(0)) + ", " + Row(M.row(1)) + ", " + Row(M.row(2)) + "]";
}
// YAML block form, one row per line under `indent`.
std::string BlockRows(const Eigen::Matrix3d& M, const std::string& indent) {
  std::string out;
  for (int i = 0; i < 3; ++i) out += indent + "- " + Row(M.row(i)) + "\n";
  return out;
}

// A continuous noise density from a per-sample covariance: the root mean
// square of the per-axis standard deviations, sqrt(tr / 3), over sqrt(rate).
double NoiseDensity(const Eigen::Matrix3d& Sigma, double rate_hz) {
  return std::sqrt(Sigma.trace() / 3.0) / std::sqrt(rate_hz);
}

// "a b c": one row as imu_tk's files hold it.
std::string SpacedRow(const Eigen::RowVector3d& r) {
  return Num(r[0]) + " " + Num(r[1]) + " " + Num(r[2]) + "\n";
}

// Refuses a gain matrix that is singular or mirrors the axes.
void CheckGain(const Eigen::Matrix3d& M, const ConfigNode& node, const std::string& key) {
  if (!(M.determinant() > 0.0)) {
    throw Error(node.Where(key) + ": the matrix has a determinant of " + Num(M.determinant()) +
                "; expected a positive one (a gain matrix that keeps the axes' handedness)");
  }
  InverseOrThrow(M, node.Where(key));
}

// Refuses a noise covariance the densities cannot come from.
void CheckNoise(const Eigen::Matrix3d& Sigma, const ConfigNode& node) {
  if (!(Sigma.trace() > 0.0) || !std::isfinite(Sigma.trace())) {
    throw Error(node.Where("noise_covariance") + ": expected a covariance with a positive trace");
  }
}

std::string Kalibr(const ImuCalibration& c) {
  std::string out;
  out += "# Kalibr IMU configuration written by `pemcal export` from " + c.source + ".\n";
  out += "# Noise densities: the per-sample standard deviation / sqrt(update_rate), from the\n";
  out += "# estimated noise covariances (root mean square of the three axes).\n";
  out += "# The bias random walks are not estimated by pemcal; add accelerometer_random_walk\n";
  out += "# (m/s^3/sqrt(Hz)) and gyroscope_random_walk (rad/s^2/sqrt(Hz)) from an\n";
  out += "# Allan-variance analysis of a long rest before using this file.\n";
  out += std::string("rostopic: ") + kDefaultRosTopic + "\n";
  out += "update_rate: " + Num(c.sample_rate_hz) + "  # Hz\n";
  out += "accelerometer_noise_density: " + Num(NoiseDensity(c.Sigma_a, c.sample_rate_hz)) +
         "  # m/s^2/sqrt(Hz)\n";
  out += "gyroscope_noise_density: " + Num(NoiseDensity(c.Sigma_g, c.sample_rate_hz)) +
         "  # rad/s/sqrt(Hz)\n";
  return out;
}

std::string OpenVins(const ImuCalibration& c) {
  Eigen::Matrix3d Q_a, U_a, Q_g, U_g;
  RotationTimesUpper(c.D.inverse(), &Q_a, &U_a);
  RotationTimesUpper(c.G.inverse(), &Q_g, &U_g);
  std::string out = "%YAML:1.0\n";
  out += "# OpenVINS IMU chain written by `pemcal export` from " + c.source + ".\n";
  out += "# Intrinsics, model rpng: a = R_IMUtoACC^T Ta^-1 (a_m - b_a),\n";
  out += "# w = R_IMUtoGYRO^T Tw^-1 (w_m - b_g) (Tg = 0: no g-sensitivity estimated).\n";
  out += "# Biases are OpenVINS states, not read from this file; pemcal's estimates:\n";
  out += "#   accelerometer bias b_a (m/s^2): " + Row(c.b_a.transpose()) + "\n";
  out += "#   gyroscope bias b_g (rad/s): " + Row(c.b_g.transpose()) + "\n";
  out += "# The bias random walks are not estimated by pemcal; add accelerometer_random_walk\n";
  out += "# and gyroscope_random_walk to imu0 from an Allan-variance analysis.\n";
  out += "imu0:\n";
  out += "  T_i_b:\n";
  out +=
      "    - [1.0, 0.0, 0.0, 0.0]\n    - [0.0, 1.0, 0.0, 0.0]\n"
      "    - [0.0, 0.0, 1.0, 0.0]\n    - [0.0, 0.0, 0.0, 1.0]\n";
  out += "  accelerometer_noise_density: " + Num(NoiseDensity(c.Sigma_a, c.sample_rate_hz)) + "\n";
  out += "  gyroscope_noise_density: " + Num(NoiseDensity(c.Sigma_g, c.sample_rate_hz)) + "\n";
  out += "  model: \"rpng\"\n";
  out += std::string("  rostopic: ") + kDefaultRosTopic + "\n";
  out += "  time_offset: 0.0\n";
  out += "  update_rate: " + Num(c.sample_rate_hz) + "\n";
  out += "  Tw:\n" + BlockRows(U_g.inverse(), "    ");
  out += "  R_IMUtoGYRO:\n" + BlockRows(Q_g.transpose(), "    ");
  out += "  Ta:\n" + BlockRows(U_a.inverse(), "    ");
  out += "  R_IMUtoACC:\n" + BlockRows(Q_a.transpose(), "    ");
  out += "  Tg:\n" + BlockRows(Eigen::Matrix3d::Zero(), "    ");
  return out;
}

// One imu_tk CalibratedTriad: T (3 rows), K (3 rows), B (3 lines), as its
// save() writes them (whitespace-separated; load() reads them row-major).
std::string ImuTkTriad(const Eigen::Matrix3d& M, const Eigen::Vector3d& bias) {
  const Eigen::Matrix3d K = M.diagonal().asDiagonal();
  Eigen::Matrix3d T = M * K.inverse();
  T.diagonal().setOnes();  // exactly 1, as imu_tk's misalignment matrix has it
  std::string out;
  for (int i = 0; i < 3; ++i) out += SpacedRow(T.row(i));
  out += "\n";
  for (int i = 0; i < 3; ++i) out += SpacedRow(K.row(i));
  out += "\n";
  for (int i = 0; i < 3; ++i) out += Num(bias[i]) + "\n";
  out += "\n";
  return out;
}

// The characters a JSON string cannot hold as they are.
std::string JsonEscaped(const std::string& text) {
  std::string out;
  for (const char ch : text) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned char>(ch));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

// K = diag(|row i of M|), R = K^-1 M: M = K R with unit rows.
void ScaleTimesUnitRows(const Eigen::Matrix3d& M, Eigen::Matrix3d* K, Eigen::Matrix3d* R) {
  const Eigen::Vector3d norms = M.rowwise().norm();
  *K = norms.asDiagonal();
  *R = norms.cwiseInverse().asDiagonal() * M;
}

std::string Imucal(const ImuCalibration& c) {
  Eigen::Matrix3d K_a, R_a, K_g, R_g;
  ScaleTimesUnitRows(c.D, &K_a, &R_a);
  ScaleTimesUnitRows(c.G, &K_g, &R_g);
  std::string out = "{\n";
  out += "    \"acc_unit\": \"m/s^2\",\n";
  out += "    \"gyr_unit\": \"rad/s\",\n";
  out += "    \"from_acc_unit\": \"m/s^2\",\n";
  out += "    \"from_gyr_unit\": \"rad/s\",\n";
  out += "    \"comment\": \"written by pemcal export from " + JsonEscaped(c.source) +
         "; samples in m/s^2 and rad/s as pemcal reads the log; K_ga = 0 (not estimated)\",\n";
  out += "    \"K_a\": " + Nested(K_a) + ",\n";
  out += "    \"R_a\": " + Nested(R_a) + ",\n";
  out += "    \"b_a\": " + Row(c.b_a.transpose()) + ",\n";
  out += "    \"K_g\": " + Nested(K_g) + ",\n";
  out += "    \"R_g\": " + Nested(R_g) + ",\n";
  out += "    \"K_ga\": " + Nested(Eigen::Matrix3d::Zero()) + ",\n";
  out += "    \"b_g\": " + Row(c.b_g.transpose()) + ",\n";
  out += "    \"cal_type\": \"Ferraris\",\n";
  out += "    \"_format_version\": \"2.0.0\"\n";
  out += "}\n";
  return out;
}

}  // namespace

void RotationTimesUpper(const Eigen::Matrix3d& M, Eigen::Matrix3d* Q, Eigen::Matrix3d* U) {
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr(M);
  Eigen::Matrix3d q = qr.householderQ();
  Eigen::Matrix3d u = qr.matrixQR().triangularView<Eigen::Upper>();
  // Signs: U's diagonal positive (M = (Q S)(S U) for S = diag(+-1)); then
  // det Q = det M / det U > 0, a rotation.
  for (int i = 0; i < 3; ++i) {
    if (u(i, i) < 0.0) {
      u.row(i) *= -1.0;
      q.col(i) *= -1.0;
    }
  }
  *Q = q;
  *U = u;
}

ImuCalibration ReadImuCalibration(const ConfigNode& result) {
  const ConfigNode parameters = result.Section("parameters");
  if (!parameters.IsDefined()) result.AddError("parameters", "missing");
  result.ThrowIfErrors();
  const ConfigNode acc = parameters.Section("accelerometer");
  const ConfigNode gyro = parameters.Section("gyroscope");
  ImuCalibration c;
  c.D = ReadMatrix(acc, "gain_misalignment");
  c.b_a = ReadVector(acc, "bias");
  c.Sigma_a = ReadMatrix(acc, "noise_covariance");
  c.b_g = ReadVector(gyro, "bias");
  c.Sigma_g = ReadMatrix(gyro, "noise_covariance");
  c.G = gyro.Has("gain_misalignment")
            ? gyro.GetMatrix3("gain_misalignment", Eigen::Matrix3d::Identity())
            : Eigen::Matrix3d::Identity();
  if (!result.Has("sample_rate_hz")) result.AddError("sample_rate_hz", "missing; expected Hz > 0");
  c.sample_rate_hz = result.GetDouble("sample_rate_hz", 100.0, 1e-9, 1e9);
  result.ThrowIfErrors();
  CheckGain(c.D, acc, "gain_misalignment");
  CheckGain(c.G, gyro, "gain_misalignment");
  CheckNoise(c.Sigma_a, acc);
  CheckNoise(c.Sigma_g, gyro);
  // Named in comments of the exported files: one line, whatever the path.
  c.source = result.source();
  for (char& ch : c.source) {
    if (static_cast<unsigned char>(ch) < 0x20) ch = '?';
  }
  return c;
}

std::vector<std::pair<std::string, std::string>> ImuExportFormats() {
  return {{"kalibr", "Kalibr imu.yaml (noise densities; random walks left to the user)"},
          {"openvins", "OpenVINS kalibr_imu_chain.yaml, intrinsics model rpng"},
          {"imu_tk", "imu_tk CalibratedTriad files OUTPUT_acc.calib and OUTPUT_gyro.calib"},
          {"imucal", "imucal Ferraris calibration JSON (format 2.0.0)"}};
}

namespace {

// Where the first line whose first token (after blanks) starts with
// `prefix` begins; npos if none does.
std::size_t LineStarting(const std::string& text, const std::string& prefix) {
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::size_t first = text.find_first_not_of(" \t", start);
    if (first < end && text.compare(first, prefix.size(), prefix) == 0) return first;
    start = end + 1;
  }
  return std::string::npos;
}

}  // namespace

// What each reader requires, from its code:
//   kalibr    Kalibr, aslam_offline_calibration/kalibr/python/kalibr_common/
//             ConfigReader.py, class ImuParameters: getRosTopic, getUpdateRate,
//             getAccelerometerStatistics and getGyroStatistics read
//             self.data[key] for these six keys (a missing one raises "Field
//             ... missing in file"; a random walk must be > 0).
//   openvins  OpenVINS, ov_msckf/src/core/VioManagerOptions.h,
//             print_and_load_noise: parse_external("relative_config_imu",
//             "imu0", key) for the four noise keys; a key not found fails the
//             parse of the configuration.
//   imucal    imucal, imucal/calibration_info.py, CalibrationInfo.from_json_file:
//             pops "_format_version" (absent: format 1.0, refused) and
//             "cal_type", then indexes FerrarisCalibrationInfo._cal_paras
//             (K_a, R_a, b_a, K_g, R_g, K_ga, b_g).
//   imu_tk    positional numbers, no keys.
const std::vector<FormatRequirements>& ImuFormatRequirements() {
  static const std::vector<FormatRequirements> table = [] {
    const std::string random_walk =
        "the bias random walks are not estimated by pemcal: measure them from a long rest (an "
        "Allan-variance analysis of an hour or more at rest) or take them from the sensor's "
        "datasheet, and add them to the file";
    const RequiredKey acc_rw{"accelerometer_random_walk", "m/s^3/sqrt(Hz)", random_walk};
    const RequiredKey gyro_rw{"gyroscope_random_walk", "rad/s^2/sqrt(Hz)", random_walk};
    const RequiredKey acc_nd{"accelerometer_noise_density", "m/s^2/sqrt(Hz)", ""};
    const RequiredKey gyro_nd{"gyroscope_noise_density", "rad/s/sqrt(Hz)", ""};
    auto key = [](const char* name) { return RequiredKey{name, "", ""}; };
    return std::vector<FormatRequirements>{
        {"kalibr",
         "Kalibr's IMU configuration reader (kalibr_common ImuParameters)",
         {acc_nd, acc_rw, gyro_nd, gyro_rw, key("update_rate"), key("rostopic")},
         true},
        {"openvins",
         "OpenVINS (imu0 of its IMU configuration, print_and_load_noise)",
         {acc_nd, acc_rw, gyro_nd, gyro_rw},
         true},
        {"imucal",
         "imucal's CalibrationInfo.from_json_file",
         {key("_format_version"),
          key("cal_type"),
          key("K_a"),
          key("R_a"),
          key("b_a"),
          key("K_g"),
          key("R_g"),
          key("K_ga"),
          key("b_g")},
         false}};
  }();
  return table;
}

const FormatRequirements* FindFormatRequirements(const std::string& format) {
  for (const FormatRequirements& r : ImuFormatRequirements()) {
    if (r.format == format) return &r;
  }
  return nullptr;
}

std::vector<RequiredKey> RequiredKeysMissing(const std::string& text,
                                             const std::vector<RequiredKey>& keys) {
  std::vector<RequiredKey> missing;
  for (const RequiredKey& k : keys) {
    if (LineStarting(text, k.name + ":") == std::string::npos &&
        LineStarting(text, "\"" + k.name + "\":") == std::string::npos) {
      missing.push_back(k);
    }
  }
  return missing;
}

std::string RosTopicProblem(const std::string& topic) {
  if (topic.empty()) return "is empty";
  const auto letter = [](char ch) { return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z'); };
  if (!letter(topic[0]) && topic[0] != '/' && topic[0] != '~') {
    return "starts with '" + topic.substr(0, 1) + "'; a ROS name starts with a letter, '/' or '~'";
  }
  for (const char ch : topic.substr(1)) {
    if (!letter(ch) && !(ch >= '0' && ch <= '9') && ch != '_' && ch != '/') {
      return "holds '" + std::string(1, ch) +
             "'; a ROS name holds only letters, digits, '_' and '/'";
    }
  }
  if (topic.find("//") != std::string::npos) return "holds '//'; a ROS name has no empty part";
  if (topic.size() > 1 && topic.back() == '/') return "ends with '/'; a ROS name does not";
  return "";
}

std::string WithRosTopic(const std::string& text, const std::string& topic) {
  const std::size_t first = LineStarting(text, "rostopic:");
  if (first == std::string::npos) throw Error("the exported file has no rostopic key to set");
  const std::size_t end = std::min(text.find('\n', first), text.size());
  return text.substr(0, first) + "rostopic: " + topic + text.substr(end);
}

std::vector<std::pair<std::string, std::string>> ExportImu(const ImuCalibration& c,
                                                           const std::string& format) {
  if (format == "kalibr") return {{"", Kalibr(c)}};
  if (format == "openvins") return {{"", OpenVins(c)}};
  if (format == "imu_tk") {
    return {{"_acc.calib", ImuTkTriad(c.D.inverse(), c.b_a)},
            {"_gyro.calib", ImuTkTriad(c.G.inverse(), c.b_g)}};
  }
  if (format == "imucal") return {{"", Imucal(c)}};
  throw Error("unknown export format '" + format + "'");
}

}  // namespace imu
}  // namespace pemcal
