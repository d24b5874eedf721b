#include "models/imu/rest_norm.h"

#include <Eigen/LU>
#include <cmath>

namespace pemcal {
namespace imu {

RestNorms ComputeRestNorms(const Sequence& log,
                           const Eigen::Matrix3d& D,
                           const Eigen::Vector3d& b_a,
                           double gravity,
                           const std::vector<SampleRange>& rests) {
  RestNorms out;
  const Eigen::Matrix3d D_inv = D.inverse();
  const int n = log.size();
  double raw2 = 0.0, cal2 = 0.0, sample2 = 0.0;
  long samples = 0;
  for (const SampleRange& r : rests) {
    if (r.size() <= 0 || r.begin < 0 || r.end > n) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = r.begin; k < r.end; ++k) {
      mean += log.acc[k];
      const double e = (D_inv * (log.acc[k] - b_a)).norm() - gravity;
      sample2 += e * e;
    }
    samples += r.size();
    mean /= r.size();
    const double raw = mean.norm() - gravity;
    // D^-1 (y - b) is affine: the calibrated mean is the mean calibrated.
    const double cal = (D_inv * (mean - b_a)).norm() - gravity;
    raw2 += raw * raw;
    cal2 += cal * cal;
    ++out.rests;
  }
  if (out.rests == 0) return out;
  out.rms_raw = std::sqrt(raw2 / out.rests);
  out.rms_calibrated = std::sqrt(cal2 / out.rests);
  out.sample_sd_calibrated = std::sqrt(sample2 / samples);
  return out;
}

std::vector<NamedValue> RestNormChecks(const RestNorms& norms) {
  if (norms.rests == 0) return {};
  auto scalar = [](const char* name, double v) {
    NamedValue out;
    out.name = name;
    out.values = Eigen::VectorXd::Constant(1, v);
    return out;
  };
  return {scalar("rest_norm.rms_raw", norms.rms_raw),
          scalar("rest_norm.rms_calibrated", norms.rms_calibrated),
          scalar("rest_norm.rests", static_cast<double>(norms.rests))};
}

}  // namespace imu
}  // namespace pemcal
