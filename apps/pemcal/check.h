// `pemcal check OLD_RESULT.yaml --data NEW_LOG`: is a stored calibration
// still valid for a new recording of the same sensor?
//
// The new log is fitted with the old result's configuration and free blocks
// (no model selection: both fits estimate the same parameters), read as the
// old calibration read its log (its data_format). The two estimates are then
// compared by a Wald test that uses both Fisher informations: with d the
// difference of the free entries and C = F^-1 each fit's covariance,
//   W = d^T (C_old + C_new)^-1 d  ~  chi^2(dof)  when nothing changed,
// per block and over the tested blocks together (docs/user-guide.md, "Is my
// old calibration still valid?").
#ifndef PEMCAL_APPS_PEMCAL_CHECK_H_
#define PEMCAL_APPS_PEMCAL_CHECK_H_

#include <Eigen/Core>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace pemcal {

class ParameterLayout;

/// What a free block is to the check.
enum class CheckRole {
  kCalibration,  ///< a property of the sensor: in the overall test
  kTurnOn,       ///< gyroscope.bias: reported, in the overall test only on request
  kNuisance,     ///< of the recording (initial_tilt, noise, the site's dip angle): not tested
};
/// The role of a parameter block, with the reason when it is not tested.
CheckRole BlockCheckRole(const std::string& block, std::string* reason);

struct CheckRequest {
  std::string result_path, data_path;
  double level = 0.001;                    ///< reject when the overall p-value is below
  std::optional<std::string> config_path;  ///< overrides reproduce.config
  std::optional<std::string> output_path;  ///< the check's YAML
  bool include_gyroscope_bias = false;     ///< gyroscope.bias in the overall test
  std::optional<int> threads;
};

struct BlockCheck {
  std::string name;
  CheckRole role = CheckRole::kCalibration;
  std::string not_tested_reason;  ///< empty for the blocks of the overall test
  bool in_overall = false;
  int dof = 0;
  double statistic = 0.0, p_value = 1.0;
  bool moved = false;  ///< its own test rejects at the level
  std::vector<std::string> entries;
  Eigen::VectorXd old_values, new_values;
  /// (new - old) / sqrt(se_old^2 + se_new^2) per entry.
  Eigen::VectorXd change_in_standard_errors;
};

struct CheckOutcome {
  std::vector<BlockCheck> blocks;  ///< every free block, in the layout's order
  std::vector<std::string> overall_blocks;
  int dof = 0;
  double statistic = 0.0, p_value = 1.0, level = 0.001;
  bool valid = true;  ///< p_value >= level
  std::string yaml;   ///< what --output writes (CheckCommand)
  /// CheckCommand: the free entries of both estimates and their Fisher
  /// informations, for CompareEstimates with other options.
  Eigen::VectorXd x_old, x_new;
  Eigen::MatrixXd fisher_old, fisher_new;
};

/// The comparison alone: the free entries of `layout` at the old and the
/// new estimate (x) with their Fisher informations (free x free). Throws
/// Error when a Fisher information is not positive definite.
/// one_covariance (for the tests only): C_new is left out of the sum.
CheckOutcome CompareEstimates(const ParameterLayout& layout,
                              const Eigen::VectorXd& x_old,
                              const Eigen::MatrixXd& fisher_old,
                              const Eigen::VectorXd& x_new,
                              const Eigen::MatrixXd& fisher_new,
                              double level,
                              bool include_gyroscope_bias,
                              bool one_covariance = false);

/// The text on stderr: one line per block, the changes of the moved ones,
/// the overall test and the verdict.
std::string CheckText(const CheckOutcome& outcome,
                      const std::string& result_path,
                      const std::string& data_path);
/// The check's YAML (CheckOutcome::yaml).
std::string CheckYaml(const CheckOutcome& outcome,
                      const std::string& result_path,
                      const std::string& data_path);

/// Fits the new log and compares (above); writes --output atomically and
/// the text to `log`. Bad input: Error (status 2) naming the key or file.
/// The verdict is the outcome's `valid`: the command line exits with
/// kExitCalibrationRejected when it is false.
CheckOutcome CheckCommand(const CheckRequest& request, std::ostream* log);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_CHECK_H_
