// Named parameter blocks of a model and which of them are estimated.
//
// A model declares its full parameter vector theta as a list of blocks
// ("accelerometer.gain_misalignment", 3x3, row-major), each with a value and
// a free/fixed flag. Optimizers see only the free entries x; Expand() puts
// them back into theta with the fixed entries at their values.
#ifndef PEMCAL_FRAMEWORK_PARAMETER_LAYOUT_H_
#define PEMCAL_FRAMEWORK_PARAMETER_LAYOUT_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace pemcal {

struct ParameterBlock {
  std::string name;         ///< dotted name used in YAML (free: [...]) and results
  int offset = 0;           ///< first index in theta
  int rows = 1, cols = 1;   ///< shape for reports; values are stored row-major
  std::string unit;         ///< e.g. "m/s^2"
  std::string description;  ///< one line for `pemcal list` and docs/model.md
  bool free = false;
  /// Sets a noise covariance (BlockKind::kNoise): the optimizer may scale
  /// its step apart from the others' (Objective::StepGroups).
  bool noise = false;
  /// Per-entry override for a free block: entry i is estimated only when
  /// entry_free[i] (e.g. the lower triangle of a matrix held at 0 to fix a
  /// gauge). Empty: every entry follows `free`.
  std::vector<char> entry_free;
  int size() const { return rows * cols; }
  bool IsEntryFree(int i) const { return free && (entry_free.empty() || entry_free[i]); }
};

class ParameterLayout {
 public:
  /// Appends a block; `initial` has rows*cols entries, row-major.
  void Add(const std::string& name,
           int rows,
           int cols,
           const Eigen::VectorXd& initial,
           const std::string& unit,
           const std::string& description,
           bool free,
           bool noise = false);

  const std::vector<ParameterBlock>& blocks() const { return blocks_; }
  const ParameterBlock* Find(const std::string& name) const;
  /// Sets a block free or fixed; returns false for an unknown name.
  bool SetFree(const std::string& name, bool free);
  /// Restricts which entries of a block are estimated when it is free.
  bool SetEntryMask(const std::string& name, const std::vector<char>& entry_free);
  std::vector<std::string> Names() const;

  int size() const { return static_cast<int>(values_.size()); }
  int num_free() const;
  const Eigen::VectorXd& values() const { return values_; }
  void set_values(const Eigen::VectorXd& theta) { values_ = theta; }
  Eigen::VectorXd BlockValues(const std::string& name) const;

  /// Indices into theta of the free entries, in block order.
  std::vector<int> FreeIndices() const;
  /// theta with the free entries replaced by x.
  Eigen::VectorXd Expand(const Eigen::VectorXd& x) const;
  /// The free entries of theta (default: of the stored values).
  Eigen::VectorXd FreeValues() const { return FreeValues(values_); }
  Eigen::VectorXd FreeValues(const Eigen::VectorXd& theta) const;
  /// "accelerometer.bias[1]"-style name of each free entry.
  std::vector<std::string> FreeEntryNames() const;
  /// Per free entry: 1 when its block sets a noise covariance, else 0.
  std::vector<int> FreeEntryGroups() const;

 private:
  std::vector<ParameterBlock> blocks_;
  Eigen::VectorXd values_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_PARAMETER_LAYOUT_H_
