// The magnetometer model in the simulation settings of Huang, Hendeby and
// Skog, "Joint magnetometer-IMU calibration" (2025), their MATLAB code's
// configuration: 80 Hz; noise densities acc 0.02 m/s^2/sqrt(Hz), gyro
// 8.7e-4 rad/s/sqrt(Hz), magnetometer 0.003 uT/sqrt(Hz) (s.d. = density x
// sqrt(80)); D_m = 27 uT diag(U[0.9, 1.1]) x a skew (shear) matrix of
// angles U[-10, 10] deg x a rotation of angles U[-5, 5] deg; hard iron
// U[-2, 2] uT; accelerometer bias U[-0.5, 0.5] m/s^2; dip 72 deg +
// U[-5, 5]; gyroscope bias 0.01 rad/s + U[-0.1, 0.1] deg/s; one full turn
// each about x, y, z, x+y, x+z, y+z at 0.1 rad/s with a random rate of
// 0.05 rad/s. pemcal's start needs a rest, so each log begins with 5 s at
// rest (their logs have none). The hand-held variant: a 3 s rest, then the
// same six turns in 4 s each with 1 s rests.
//
// Shared by bench/magnetometer_benchmark (--study RUNS: the figures of
// docs/results.md) and tests/models/magnetometer_monte_carlo_test.cc.
#ifndef PEMCAL_TESTS_TEST_UTILS_MAGNETOMETER_STUDY_H_
#define PEMCAL_TESTS_TEST_UTILS_MAGNETOMETER_STUDY_H_

#include <cstdint>
#include <string>
#include <vector>

namespace pemcal {
namespace testing {

/// The free blocks of the study, in the order they are reported.
const std::vector<std::string>& MagnetometerStudyBlocks();

/// The experiment YAML of one sensor of the study (its truth drawn from the
/// distributions above with `seed`); data and output are log.csv and
/// result.yaml in the working folder.
std::string MagnetometerStudyExperiment(std::uint64_t seed, bool handheld);

struct MagnetometerStudyBlock {
  std::string name;
  double rmse = 0.0;   ///< over runs and entries
  double bound = 0.0;  ///< root mean Fisher (Cramer-Rao) variance, same entries
  long entries = 0;    ///< squared errors averaged
};
struct MagnetometerStudy {
  int runs = 0, converged = 0;
  std::vector<MagnetometerStudyBlock> blocks;  ///< MagnetometerStudyBlocks() order
  double heading_rms_deg = 0.0;                ///< filtered attitude, RMS over samples and runs
  double seconds_per_calibration = 0.0;
};

/// Simulates and calibrates the sensors of seeds 1..runs, one after another.
MagnetometerStudy RunMagnetometerStudy(int runs, bool handheld);

}  // namespace testing
}  // namespace pemcal

#endif  // PEMCAL_TESTS_TEST_UTILS_MAGNETOMETER_STUDY_H_
