// A model's parameter vector theta, described once: an ordered table of
// named blocks. The offsets the templated model code reads, the
// ParameterLayout the optimizers see, the names `model.free` accepts and
// the `pemcal list` text all come from the one table, so that a new block
// is one line of it.
//
// A plugin writes (at namespace scope, in a header its model code includes)
//   inline constexpr const char* kBlockBias = "accelerometer.bias";
//   inline constexpr BlockSpec kMyBlocks[] = {
//       {kBlockGain, 3, 3, "", "(free by default) D in y = D x + b"},
//       {kBlockBias, 3, 1, "m/s^2", "(free by default) b"}};
//   inline constexpr int kBiasOffset = BlockOffset(kMyBlocks, kBlockBias);
//   inline constexpr int kNumParameters = TotalSize(kMyBlocks);
// BlockOffset of a name not in the table does not compile (a constant
// expression cannot throw). Values are stored row-major, as in
// ParameterLayout; BlockMatrix / BlockVector read them as fixed-size Eigen
// objects of any scalar.
#ifndef PEMCAL_FRAMEWORK_BLOCK_TABLE_H_
#define PEMCAL_FRAMEWORK_BLOCK_TABLE_H_

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "framework/error.h"
#include "framework/parameter_layout.h"

namespace pemcal {

/// What a block's parameters are, for the optimizer's step
/// (ParameterBlock::noise, Objective::StepGroups).
enum class BlockKind {
  kModel,  ///< sets the measurement or process model (gains, biases, offsets)
  kNoise,  ///< sets a noise covariance (log s.d., Cholesky factor entries)
};

struct BlockSpec {
  const char* name;         ///< dotted name: YAML (model.free) and results
  int rows, cols;           ///< shape; entries row-major in theta
  const char* unit;         ///< of every entry ("" when dimensionless)
  const char* description;  ///< for `pemcal list`: default, role, equation
  BlockKind kind = BlockKind::kModel;
};

namespace internal {
constexpr bool SameName(const char* a, const char* b) {
  while (*a != '\0' && *a == *b) {
    ++a;
    ++b;
  }
  return *a == *b;
}
}  // namespace internal

/// Offset in theta of the block `name` (a compile-time error when absent).
template <std::size_t N>
constexpr int BlockOffset(const BlockSpec (&table)[N], const char* name) {
  int offset = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (internal::SameName(table[i].name, name)) return offset;
    offset += table[i].rows * table[i].cols;
  }
  throw Error("no such parameter block");  // never reached in a constant expression
}

/// Size of theta.
template <std::size_t N>
constexpr int TotalSize(const BlockSpec (&table)[N]) {
  int size = 0;
  for (std::size_t i = 0; i < N; ++i) size += table[i].rows * table[i].cols;
  return size;
}

/// The R x C block at theta + offset (row-major) as a fixed-size matrix.
template <int R, int C, typename T>
Eigen::Matrix<T, R, C> BlockMatrix(const T* theta, int offset) {
  Eigen::Matrix<T, R, C> m;
  for (int r = 0; r < R; ++r) {
    for (int c = 0; c < C; ++c) m(r, c) = theta[offset + C * r + c];
  }
  return m;
}
template <int N, typename T>
Eigen::Matrix<T, N, 1> BlockVector(const T* theta, int offset) {
  return BlockMatrix<N, 1>(theta, offset);
}
/// Writes a fixed-size matrix into theta + offset (row-major).
template <class Derived>
void SetBlock(Eigen::VectorXd* theta, int offset, const Eigen::MatrixBase<Derived>& m) {
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) (*theta)[offset + m.cols() * r + c] = m(r, c);
  }
}

/// A run-time copy of a table (or of several, one after the other): what
/// the plugin's parsing, layout and listing code needs.
class BlockTable {
 public:
  template <std::size_t N>
  BlockTable(const BlockSpec (&table)[N]) : specs_(table, table + N) {}  // NOLINT
  /// `first`'s blocks, then `second`'s: the theta of a model that extends
  /// another (its offsets are TotalSize(first) + BlockOffset(second, name)).
  template <std::size_t N, std::size_t M>
  BlockTable(const BlockSpec (&first)[N], const BlockSpec (&second)[M]) : specs_(first, first + N) {
    specs_.insert(specs_.end(), second, second + M);
  }

  int size() const { return static_cast<int>(specs_.size()); }
  /// Size of theta.
  int TotalSize() const;
  const BlockSpec& operator[](int i) const { return specs_[i]; }
  /// The block called `name`, or nullptr.
  const BlockSpec* Find(const std::string& name) const;
  /// "a, b, c": every block name, for error messages.
  std::string NameList() const;
  /// One line per block for `pemcal list`: "name (RxC, unit) description".
  std::vector<std::string> ListText() const;
  /// The layout of theta0 (size TotalSize) with exactly the blocks named in
  /// `free` free; unknown names are ignored (the parser has reported them).
  ParameterLayout Layout(const Eigen::VectorXd& theta0, const std::vector<std::string>& free) const;

 private:
  std::vector<BlockSpec> specs_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_BLOCK_TABLE_H_
