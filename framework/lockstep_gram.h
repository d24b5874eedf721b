// The sum of G_t^T G_t over a pass (the Fisher information, the score outer
// product) when the derivative lanes of G_t come from several passes at once.
//
// Why: a dual-number pass costs a constant (its value part) plus a part
// linear in its lanes only while its flattened code stays compact: up to 16
// lanes with SSE2, 36 with AVX2 (framework/simd.h, bench/cost_benchmark);
// wider passes cost several times more per lane. So p free parameters are
// split into chunks of at most that many lanes, one pass (a worker) per
// chunk, and the passes run side by side. Each worker writes the columns of its own parameters
// into the rows of a shared window; when every worker has closed a window
// its rows are folded into the sum (sum += B^T B) and the buffer is reused.
// The Fisher information needs every cross product of the lanes of the same
// sample, which is why the passes cannot simply run one after the other.
//
// Determinism: a lane of a dual number is computed by the same operations
// whatever the width of the number and whatever else runs beside it, the
// windows are folded in order, each by the same code, so the sum is the same
// bits for any split of the lanes and any thread count (test:
// tests/framework/lockstep_gram_test.cc).
//
// Threads: `threads` workers compute at once (a worker holds a permit while
// it computes and gives it back at the end of each window); with one thread
// the workers take turns window by window. Every worker's events must be the
// same sequence (same rows per event): the passes are one filter run with
// different derivative lanes. A window closed with a different row count, a
// failed pass or an exception in a worker aborts the whole evaluation.
//
// Memory: kBuffers windows of kWindowRows rows x p columns (about 0.8 MB at
// 33 parameters), whatever the length of the log; the sum is p x p.
#ifndef PEMCAL_FRAMEWORK_LOCKSTEP_GRAM_H_
#define PEMCAL_FRAMEWORK_LOCKSTEP_GRAM_H_

#include <Eigen/Core>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

namespace pemcal {

/// How p free parameters are split into the lanes of several passes:
/// `chunks` passes of `width` lanes (width in {6, 12, 16, 24, 36}), chunk c
/// carries parameters [first[c], first[c] + count[c]).
struct LanePlan {
  int width = 0;
  std::vector<int> first, count;
  int chunks() const { return static_cast<int>(first.size()); }
};

/// The split used for p parameters with `threads` threads: the fewest chunks
/// of at most max_lanes lanes (16, or 36 where the AVX2 twins run:
/// simd::MaxLanesPerPass), rounded up to a multiple of
/// t = min(threads, p / f) when t >= 2 (f = 6 lanes with 16, 7 with 36), so
/// that every thread has as many passes as the others. Parameters are
/// spread evenly; the width is the smallest of {6, 12, 16, 24, 36} that
/// holds a chunk.
LanePlan PlanLanes(int num_parameters, int threads, int max_lanes);
/// The same with max_lanes = simd::MaxLanesPerPass().
LanePlan PlanLanes(int num_parameters, int threads);

class LockstepGram {
 public:
  /// Rows of one window: with 9 rows per 3-axis sample, about 110 samples.
  static constexpr int kWindowRows = 1024;
  static constexpr int kBuffers = 3;

  LockstepGram(int num_parameters, int workers, int threads);
  LockstepGram(const LockstepGram&) = delete;
  LockstepGram& operator=(const LockstepGram&) = delete;

  /// One worker's columns [first, first + count) of the windows.
  class Writer {
   public:
    /// The next `rows` rows of this worker's columns, row-major: entry
    /// (r, j) at [r * stride() + j], j < count(); to be filled completely by
    /// the caller.
    /// Closes the current window first when they do not fit (which may wait
    /// for the other workers). After an abort, a scratch block.
    double* Next(int rows);
    int count() const { return count_; }
    int stride() const { return gram_->p_; }

   private:
    friend class LockstepGram;
    Writer(LockstepGram* gram, int first, int count);
    LockstepGram* gram_;
    int first_, count_;
    int window_ = 0, row_ = 0;
    bool holding_ = false;  // holds a permit (guarded by the gram's mutex)
    bool dead_ = false;     // aborted: rows go to scratch_
    std::vector<double> scratch_;
  };

  /// Runs body(worker, writer) for every worker, worker 0 in the calling
  /// thread and the others in threads of their own, and waits for them. The
  /// first exception thrown by a body is rethrown here after every worker
  /// has stopped. Returns false when a body returned false or the windows
  /// disagreed. `first`/`count`: the columns of each worker.
  bool Run(const std::vector<int>& first,
           const std::vector<int>& count,
           const std::function<bool(int worker, Writer* writer)>& body);

  /// The lower triangle mirrored: sum_t G_t^T G_t (p x p). After Run.
  Eigen::MatrixXd Sum() const;

 private:
  void Acquire(std::unique_lock<std::mutex>& lock, Writer* writer);
  void Release(Writer* writer);  // with the mutex held
  // Closes writer's current window with its row count; waits for the next
  // window's buffer unless `last`. Returns false after an abort.
  bool CloseWindow(Writer* writer, bool last);
  void Abort();
  void Fold(int buffer, int rows);

  int p_, workers_;
  friend class Writer;
  std::vector<std::vector<double>> buffers_;  // kWindowRows x p each, row-major
  std::vector<double> sum_;                   // p x p, row-major: entries (j, i >= j) of row j
  std::mutex mutex_;
  std::condition_variable changed_;
  int free_permits_;
  int folded_ = 0;                  // windows folded so far (in order)
  std::vector<int> closed_, rows_;  // per buffer: workers done with it, its rows
  bool aborted_ = false;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_LOCKSTEP_GRAM_H_
