// Exporters (models/imu/imu_export.h): for each target format, samples
// corrected with the target's own formula (as its documentation and code
// state it) applied to the exported numbers equal the samples `apply`
// corrects, for a result with G free and D full and one with G fixed and D
// upper triangular; the noise densities follow sigma / sqrt(rate); bad
// results are refused with the key named.
#include "models/imu/imu_export.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "framework/model_plugin.h"
#include "framework/sequence.h"

namespace pemcal {
namespace {

std::string Num(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}
std::string Yaml(const Eigen::Matrix3d& M) {
  std::string out = "[";
  for (int r = 0; r < 3; ++r) {
    out += std::string(r ? ", " : "") + "[" + Num(M(r, 0)) + ", " + Num(M(r, 1)) + ", " +
           Num(M(r, 2)) + "]";
  }
  return out + "]";
}
std::string Yaml(const Eigen::Vector3d& v) {
  return "[" + Num(v[0]) + ", " + Num(v[1]) + ", " + Num(v[2]) + "]";
}

struct Case {
  Eigen::Matrix3d D, G;
  Eigen::Vector3d b_a, b_g;
  bool g_free;
};

// The two shapes of result `calibrate` writes: G free (D upper triangular,
// the frame gauge, docs/model.md, "The frame gauge") and G fixed (D full, no G key).
Case WithGFree() {
  Case c;
  c.D << 1.03, 0.012, -0.021, 0.0, 0.97, 0.033, 0.0, 0.0, 1.011;
  c.G << 0.956, -0.005, -0.0016, -0.009, 0.953, 0.0516, -0.0235, 0.0016, 0.954;
  c.b_a << 0.89, 1.27, -1.01;
  c.b_g << 6.9e-4, -0.0624, -0.0513;
  c.g_free = true;
  return c;
}
Case WithGFixed() {
  Case c;
  c.D << 1.05, 0.02, -0.03, 0.01, 0.96, 0.04, -0.02, 0.03, 1.02;
  c.G.setIdentity();
  c.b_a << 0.1, -0.2, 0.15;
  c.b_g << 0.01, -0.02, 0.005;
  c.g_free = false;
  return c;
}

const Eigen::Matrix3d kSigmaA =
    (Eigen::Matrix3d() << 7.1e-5, -2.4e-5, 0, -2.4e-5, 6.5e-5, 0, 0, 0, 7.7e-5).finished();
const Eigen::Matrix3d kSigmaG = Eigen::Vector3d(2.8e-5, 2.9e-5, 3.1e-5).asDiagonal();

std::string ResultText(const Case& c) {
  std::string s = "pemcal_result: 1\nmodel: accgyro\nsample_rate_hz: 102.4\nparameters:\n";
  s += "  accelerometer:\n    gain_misalignment: " + Yaml(c.D) + "\n    bias: " + Yaml(c.b_a) +
       "\n    noise_covariance: " + Yaml(kSigmaA) + "\n";
  s += "  gyroscope:\n    bias: " + Yaml(c.b_g) + "\n    noise_covariance: " + Yaml(kSigmaG) + "\n";
  if (c.g_free) s += "    gain_misalignment: " + Yaml(c.G) + "\n";
  return s;
}

std::vector<std::pair<std::string, std::string>> Export(const Case& c, const std::string& format) {
  const ConfigNode result = ConfigNode::LoadString(ResultText(c), "result.yaml");
  return Models().Create("accgyro")->Export(result, format);
}

// `apply` on 20 random raw samples, and the raw samples.
struct Samples {
  Sequence raw, calibrated;
};
Samples Applied(const Case& c) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 5.0);
  Samples s;
  for (int k = 0; k < 20; ++k) {
    s.raw.t.push_back(0.01 * k);
    s.raw.acc.emplace_back(n(rng), n(rng), n(rng) + 9.8);
    s.raw.gyro.emplace_back(0.3 * n(rng), 0.3 * n(rng), 0.3 * n(rng));
  }
  s.raw.parts.push_back({0, 20});
  const ConfigNode result = ConfigNode::LoadString(ResultText(c), "result.yaml");
  s.calibrated = Models().Create("accgyro")->Apply(result.Section("parameters"), s.raw);
  return s;
}

Eigen::Matrix3d Mat(const YAML::Node& rows) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = rows[r][c].as<double>();
  }
  return M;
}
Eigen::Vector3d Vec(const YAML::Node& v) {
  return Eigen::Vector3d(v[0].as<double>(), v[1].as<double>(), v[2].as<double>());
}

// |a - b| <= 1e-12 max(1, |b|) per entry, for every sample.
void ExpectSame(const std::vector<Eigen::Vector3d>& ours,
                const std::vector<Eigen::Vector3d>& theirs,
                const std::string& what) {
  ASSERT_EQ(ours.size(), theirs.size());
  for (size_t k = 0; k < ours.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(theirs[k][i], ours[k][i], 1e-12 * std::max(1.0, std::abs(ours[k][i])))
          << what << " sample " << k << " axis " << i;
    }
  }
}

TEST(ImuExport, OpenVinsIntrinsicsReproduceApply) {
  for (const Case& c : {WithGFree(), WithGFixed()}) {
    const auto files = Export(c, "openvins");
    ASSERT_EQ(files.size(), 1u);
    const std::string& text = files[0].second;
    ASSERT_EQ(text.rfind("%YAML:1.0\n", 0), 0u);  // OpenCV's FileStorage header
    const YAML::Node imu = YAML::Load(text.substr(text.find('\n') + 1))["imu0"];
    EXPECT_EQ(imu["model"].as<std::string>(), "rpng");
    EXPECT_FALSE(imu["accelerometer_random_walk"]) << "not estimated: not invented";
    const Eigen::Matrix3d Da = Mat(imu["Ta"]).inverse(), Dw = Mat(imu["Tw"]).inverse();
    const Eigen::Matrix3d R_acc = Mat(imu["R_IMUtoACC"]), R_gyro = Mat(imu["R_IMUtoGYRO"]);
    // OpenVINS keeps only the upper triangle of Da, Dw for model rpng: the
    // rest must be zero, and the R's rotations.
    for (const Eigen::Matrix3d* M : {&Da, &Dw}) {
      EXPECT_LT(M->triangularView<Eigen::StrictlyLower>().toDenseMatrix().cwiseAbs().maxCoeff(),
                1e-14);
    }
    for (const Eigen::Matrix3d* R : {&R_acc, &R_gyro}) {
      EXPECT_LT((*R * R->transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
      EXPECT_NEAR(R->determinant(), 1.0, 1e-14);
    }
    EXPECT_EQ(Mat(imu["Tg"]), Eigen::Matrix3d::Zero());
    // a = R_ACCtoIMU Da (a_m - b_a), w = R_GYROtoIMU Dw (w_m - b_g - Tg a),
    // R_XtoIMU = R_IMUtoX^T; the biases are OpenVINS states (ours here).
    const Samples s = Applied(c);
    std::vector<Eigen::Vector3d> acc, gyro;
    const Eigen::Matrix3d Da_upper = Da.triangularView<Eigen::Upper>();
    const Eigen::Matrix3d Dw_upper = Dw.triangularView<Eigen::Upper>();
    for (size_t k = 0; k < s.raw.acc.size(); ++k) {
      acc.push_back(R_acc.transpose() * Da_upper * (s.raw.acc[k] - c.b_a));
      gyro.push_back(R_gyro.transpose() * Dw_upper * (s.raw.gyro[k] - c.b_g));
    }
    ExpectSame(s.calibrated.acc, acc, "openvins accelerometer");
    ExpectSame(s.calibrated.gyro, gyro, "openvins gyroscope");
  }
}

TEST(ImuExport, ImuTkTriadsReproduceApply) {
  for (const Case& c : {WithGFree(), WithGFixed()}) {
    const auto files = Export(c, "imu_tk");
    ASSERT_EQ(files.size(), 2u);
    EXPECT_EQ(files[0].first, "_acc.calib");
    EXPECT_EQ(files[1].first, "_gyro.calib");
    const Samples s = Applied(c);
    for (int f = 0; f < 2; ++f) {
      // load(): 9 numbers into T, 9 into K (row-major), 3 into B.
      std::istringstream in(files[f].second);
      Eigen::Matrix3d T, K;
      Eigen::Vector3d B;
      for (int i = 0; i < 9; ++i) in >> T(i / 3, i % 3);
      for (int i = 0; i < 9; ++i) in >> K(i / 3, i % 3);
      for (int i = 0; i < 3; ++i) in >> B[i];
      ASSERT_FALSE(in.fail());
      double extra;
      EXPECT_FALSE(in >> extra) << "21 numbers, no more";
      EXPECT_EQ(T.diagonal(), Eigen::Vector3d::Ones());
      EXPECT_EQ(K, Eigen::Matrix3d(K.diagonal().asDiagonal()));
      if (f == 0 && c.g_free) {
        // D upper triangular: T upper triangular, imu_tk's accelerometer shape.
        EXPECT_EQ(T(1, 0), 0.0);
        EXPECT_EQ(T(2, 0), 0.0);
        EXPECT_EQ(T(2, 1), 0.0);
      }
      const auto& raw = f == 0 ? s.raw.acc : s.raw.gyro;
      std::vector<Eigen::Vector3d> theirs;
      for (const Eigen::Vector3d& y : raw) theirs.push_back(T * K * (y - B));  // unbiasNormalize
      ExpectSame(f == 0 ? s.calibrated.acc : s.calibrated.gyro, theirs, files[f].first);
    }
  }
}

TEST(ImuExport, ImucalFerrarisJsonReproducesApply) {
  for (const Case& c : {WithGFree(), WithGFixed()}) {
    const auto files = Export(c, "imucal");
    ASSERT_EQ(files.size(), 1u);
    const YAML::Node j = YAML::Load(files[0].second);  // JSON is YAML
    EXPECT_EQ(j["cal_type"].as<std::string>(), "Ferraris");
    EXPECT_EQ(j["_format_version"].as<std::string>(), "2.0.0");
    const Eigen::Matrix3d K_a = Mat(j["K_a"]), R_a = Mat(j["R_a"]), K_g = Mat(j["K_g"]),
                          R_g = Mat(j["R_g"]), K_ga = Mat(j["K_ga"]);
    for (const Eigen::Matrix3d* R : {&R_a, &R_g}) {
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(R->row(r).norm(), 1.0, 1e-15);  // Ferraris' unit rows
    }
    const Samples s = Applied(c);
    std::vector<Eigen::Vector3d> acc, gyro;
    for (size_t k = 0; k < s.raw.acc.size(); ++k) {
      const Eigen::Vector3d a = R_a.inverse() * K_a.inverse() * (s.raw.acc[k] - Vec(j["b_a"]));
      acc.push_back(a);
      gyro.push_back(R_g.inverse() * K_g.inverse() * (s.raw.gyro[k] - K_ga * a - Vec(j["b_g"])));
    }
    ExpectSame(s.calibrated.acc, acc, "imucal accelerometer");
    ExpectSame(s.calibrated.gyro, gyro, "imucal gyroscope");
  }
}

TEST(ImuExport, KalibrNoiseDensitiesAreTheSampleSdOverRootRate) {
  const auto files = Export(WithGFree(), "kalibr");
  ASSERT_EQ(files.size(), 1u);
  const YAML::Node k = YAML::Load(files[0].second);
  EXPECT_EQ(k["update_rate"].as<double>(), 102.4);
  // Kalibr: sigma_discrete = density * sqrt(update_rate).
  EXPECT_NEAR(k["accelerometer_noise_density"].as<double>() * std::sqrt(102.4),
              std::sqrt(kSigmaA.trace() / 3.0),
              1e-15);
  EXPECT_NEAR(k["gyroscope_noise_density"].as<double>() * std::sqrt(102.4),
              std::sqrt(kSigmaG.trace() / 3.0),
              1e-15);
  EXPECT_FALSE(k["accelerometer_random_walk"]) << "not estimated: not invented";
  EXPECT_FALSE(k["gyroscope_random_walk"]);
  EXPECT_NE(files[0].second.find("Allan"), std::string::npos);  // says what to add
}

TEST(ImuExport, RotationTimesUpperIsExactWithAPositiveDiagonal) {
  Eigen::Matrix3d M;
  M << 0.9, -0.3, 0.2, 0.4, 1.1, -0.1, -0.2, 0.3, 0.8;
  Eigen::Matrix3d Q, U;
  imu::RotationTimesUpper(M, &Q, &U);
  EXPECT_LT((Q * U - M).norm(), 1e-15);
  EXPECT_GT(U.diagonal().minCoeff(), 0.0);
  EXPECT_NEAR(Q.determinant(), 1.0, 1e-15);
  EXPECT_EQ(U(1, 0), 0.0);
}

TEST(ImuExport, BadResultsAreRefusedWithTheKeyNamed) {
  // A missing noise covariance (an older or hand-written result).
  std::string text = ResultText(WithGFixed());
  text.replace(text.find("    noise_covariance"), 0, "    # ");
  try {
    Models().Create("accgyro")->Export(ConfigNode::LoadString(text, "old.yaml"), "kalibr");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("noise_covariance"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("old.yaml"), std::string::npos) << e.what();
  }
  // A mirror-image D (negative determinant): no rotation + triangle exists.
  Case mirror = WithGFixed();
  mirror.D.row(0) *= -1.0;
  try {
    Export(mirror, "openvins");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gain_misalignment"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("determinant"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pemcal
