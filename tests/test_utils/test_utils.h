// Shared helpers for the tests: simulated accgyro problems with known truth,
// finite-difference gradients, and temporary folders.
#ifndef PEMCAL_TESTS_TEST_UTILS_TEST_UTILS_H_
#define PEMCAL_TESTS_TEST_UTILS_TEST_UTILS_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "framework/objective.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/accgyro/accgyro_simulator.h"

namespace pemcal {
namespace testing {

/// The simulation options of docs/theory.md section 5.2: the poster profile,
/// sigma_a = 0.3 m/s^2, sigma_g = 0.1 rad/s, D = I + small off-diagonals
/// and a +-5 % diagonal, b_a = (0.1, -0.2, 0.15), b_g = (0.01, -0.02, 0.015).
accgyro::SimulationOptions PosterSimulation();

/// A hand-held protocol: a 3 s rest, then smooth 90 deg turns of 1.5 s with
/// 2 s rests between that put gravity along +-x, +-y and +-z (13 turns);
/// MEMS-like noise (0.02 m/s^2, 0.002 rad/s). The information on D and b_a is
/// in the rests at many attitudes, as in a real hand-held log. The lever arm
/// points along (0.6, 0.48, 0.64) with the given length (m); outliers are
/// spikes of 2 m/s^2 per axis (100 sigma) on that share of the samples.
accgyro::SimulationOptions HandHeldSimulation(double lever_arm_m, double outlier_fraction);

/// Adds the body's own acceleration as the motion states model it
/// (models/imu/body_motion.h) to a simulated log: on the samples where
/// `moving` is set a Singer process per navigation axis (s.d. s_h, s_h, s_v
/// in m/s^2, correlation time tau in s, from its own stream seeded with
/// seed + 1000), zero elsewhere; y_a += D R^T a with the truth's D and
/// attitude of each sample.
void AddBodyMotion(const std::vector<char>& moving,
                   const accgyro::SimulatedTruth& truth,
                   double s_h,
                   double s_v,
                   double tau,
                   std::uint64_t seed,
                   Sequence* log);

/// A simulated problem with its truth. With known_nuisance, b_g, Sigma_a
/// and Sigma_g are set to their true values (the "nuisance parameters
/// known" case); otherwise they come
/// from the detected rest, as in a real calibration. The initial tilt is
/// always computed from the rest mean and the current D, b_a.
struct SimulatedProblem {
  std::shared_ptr<const Sequence> log;
  accgyro::SimulatedTruth truth;
  accgyro::AccGyroSetup setup;
  std::shared_ptr<accgyro::AccGyroCost> cost;
  Eigen::VectorXd theta_true;  ///< full theta at the truth (noise: as simulated)
};
SimulatedProblem MakeSimulatedProblem(const accgyro::SimulationOptions& sim,
                                      std::uint64_t seed,
                                      bool known_nuisance,
                                      const accgyro::AccGyroConfig& config = {});

/// The poster's protocol (PosterSimulation) with the named blocks free, the
/// nuisance blocks from the detected rest.
SimulatedProblem PosterProblem(const std::vector<std::string>& free, std::uint64_t seed);

/// The autodiff objective over the free blocks of a simulated problem.
std::unique_ptr<Objective> AutoDiff(const SimulatedProblem& p);
std::unique_ptr<Objective> NumericDiff(const SimulatedProblem& p);

/// Central-difference gradient of f at x with step h max(1, |x_i|).
Eigen::VectorXd CentralGradient(const std::function<double(const Eigen::VectorXd&)>& f,
                                const Eigen::VectorXd& x,
                                double h);

/// Checks the objective's gradient at x against central differences
/// (h = 1e-5): |autodiff - central| <= 1e-6 max(1, |autodiff|) per entry
/// (docs/theory.md T4), naming each failing entry.
void ExpectGradientMatchesCentralDifferences(const Objective& objective,
                                             const Eigen::VectorXd& x,
                                             const std::vector<std::string>& names);

/// The Fisher information of the free blocks at the truth of a problem.
Eigen::MatrixXd FisherAtTruth(const SimulatedProblem& p);

/// A fresh empty folder under the system temp dir (removed by the caller).
std::string MakeTempDir(const std::string& tag);

/// The whole content of a file ("" when it cannot be read).
std::string ReadFile(const std::string& path);

/// Path of a file of the source tree (tests run from the repository root).
std::string SourcePath(const std::string& relative);

}  // namespace testing
}  // namespace pemcal

#endif  // PEMCAL_TESTS_TEST_UTILS_TEST_UTILS_H_
