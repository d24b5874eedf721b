// The sum of G^T G over a sequence of small row blocks G (K x N each), as the
// Fisher-information and score sinks accumulate it once per sample.
//
// The rows of several blocks are buffered and folded into the lower triangle
// of the N x N sum by column dot products (the sum is symmetric, so half the
// products of a full G^T G): at these sizes (N x Rows) Eigen's general matrix
// kernel spends more on packing than on the arithmetic, and one small product
// per block costs more still. Unused rows of a partial
// buffer are zeroed before it is folded in. O(1) memory.
#ifndef PEMCAL_FRAMEWORK_BUFFERED_GRAM_H_
#define PEMCAL_FRAMEWORK_BUFFERED_GRAM_H_

#include <Eigen/Core>

namespace pemcal {

template <int N, int Rows>
class BufferedGram {
 public:
  BufferedGram() { sum_.setZero(); }

  /// The next K rows of the buffer, to be filled by the caller (the buffer is
  /// folded in first when they do not fit).
  template <int K>
  auto NextRows() {
    static_assert(K <= Rows, "block too large for the row buffer");
    if (used_ + K > Rows) Flush();
    const int at = used_;
    used_ += K;
    return buffer_.template middleRows<K>(at);
  }

  /// sum G^T G over every block so far (buffered rows included).
  const Eigen::Matrix<double, N, N>& sum() const {
    Flush();
    sum_.template triangularView<Eigen::StrictlyUpper>() = sum_.transpose();
    return sum_;
  }
 private:
  void Flush() const {
    if (used_ == 0) return;
    if (used_ < Rows) buffer_.bottomRows(Rows - used_).setZero();
    // The lower triangle only (mirrored in sum()): entry (i, j) is the dot
    // product of buffer columns i and j, contiguous in memory.
    for (int j = 0; j < N; ++j) {
      for (int i = j; i < N; ++i) sum_(i, j) += buffer_.col(i).dot(buffer_.col(j));
    }
    used_ = 0;
  }

  // Buffered rows are part of the sum: sum() folds them in first.
  mutable Eigen::Matrix<double, N, N> sum_;
  mutable Eigen::Matrix<double, Rows, N> buffer_;
  mutable int used_ = 0;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_BUFFERED_GRAM_H_
