#include "framework/lockstep_gram.h"

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <memory>
#include <thread>

#include "framework/dual.h"  // PEMCAL_ALWAYS_INLINE
#include "framework/simd.h"

namespace pemcal {

LanePlan PlanLanes(int num_parameters, int threads) {
  return PlanLanes(num_parameters, threads, simd::MaxLanesPerPass());
}

LanePlan PlanLanes(int num_parameters, int threads, int max_lanes) {
  const int n = std::max(1, num_parameters);
  const int widest = max_lanes >= 36 ? 36 : 16;
  int chunks = (n + widest - 1) / widest;
  // With t threads, a multiple of t passes of at least `fewest_lanes` lanes
  // each, so that every thread has a pass of its own; below that a pass is
  // mostly its value part, which every pass repeats, and a second thread
  // does not pay (bench/cost_benchmark, BM_GradientFisherTwoThreads, per
  // 10^4 samples). SSE2: 12 parameters, one pass of 12 lanes 13.8 ms, two
  // of 6 on two threads 9.4 ms. AVX2: 12 parameters one pass 9.4 ms, two of
  // 6 9.3-14.0 ms; 15 one pass 11.6-12.7 ms, two of 7-8 10.5 ms; 21 one pass
  // 17.5 ms, two 12.0 ms; 33 one pass 25.7 ms, two 19.8-20.9 ms.
  const int fewest_lanes = widest == 36 ? 7 : 6;
  const int t = std::min(std::max(1, threads), n / fewest_lanes);
  if (t >= 2) chunks = (chunks + t - 1) / t * t;
  const int per = (n + chunks - 1) / chunks;
  LanePlan plan;
  plan.width = per <= 6 ? 6 : per <= 12 ? 12 : per <= 16 ? 16 : per <= 24 ? 24 : 36;
  const int base = n / chunks, extra = n % chunks;
  int at = 0;
  for (int c = 0; c < chunks; ++c) {
    const int count = base + (c < extra ? 1 : 0);
    plan.first.push_back(at);
    plan.count.push_back(num_parameters <= 0 ? 0 : count);
    at += count;
  }
  return plan;
}

LockstepGram::LockstepGram(int num_parameters, int workers, int threads)
    : p_(num_parameters),
      workers_(std::max(1, workers)),
      buffers_(kBuffers,
               std::vector<double>(static_cast<size_t>(kWindowRows) * std::max(0, num_parameters))),
      sum_(static_cast<size_t>(std::max(0, num_parameters)) * std::max(0, num_parameters), 0.0),
      free_permits_(std::max(1, threads)),
      closed_(kBuffers, 0),
      rows_(kBuffers, 0) {}

LockstepGram::Writer::Writer(LockstepGram* gram, int first, int count)
    : gram_(gram), first_(first), count_(count) {}

double* LockstepGram::Writer::Next(int rows) {
  if (!dead_ && row_ + rows > kWindowRows && !gram_->CloseWindow(this, false)) dead_ = true;
  if (dead_ || rows > kWindowRows) {
    dead_ = true;
    // Laid out as a window (rows of p entries), so that callers index it alike.
    scratch_.resize(static_cast<size_t>(std::max(rows, kWindowRows)) * std::max(1, gram_->p_));
    return scratch_.data();
  }
  double* at = gram_->buffers_[window_ % kBuffers].data() +
               static_cast<std::ptrdiff_t>(row_) * gram_->p_ + first_;
  row_ += rows;
  return at;
}

void LockstepGram::Acquire(std::unique_lock<std::mutex>& lock, Writer* writer) {
  changed_.wait(lock, [&] { return aborted_ || free_permits_ > 0; });
  if (aborted_) return;
  --free_permits_;
  writer->holding_ = true;
}

void LockstepGram::Release(Writer* writer) {
  if (!writer->holding_) return;
  writer->holding_ = false;
  ++free_permits_;
  changed_.notify_all();
}

void LockstepGram::Abort() {
  std::lock_guard<std::mutex> lock(mutex_);
  aborted_ = true;
  changed_.notify_all();
}

bool LockstepGram::CloseWindow(Writer* writer, bool last) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (aborted_) return false;
  const int window = writer->window_;
  const int b = window % kBuffers;
  if (closed_[b] == 0) {
    rows_[b] = writer->row_;
  } else if (rows_[b] != writer->row_) {
    // The passes did not produce the same events: nothing sound to fold.
    aborted_ = true;
    changed_.notify_all();
    return false;
  }
  if (++closed_[b] == workers_) {
    // The last worker to close a window folds it, after the windows before it.
    changed_.wait(lock, [&] { return aborted_ || folded_ == window; });
    if (aborted_) return false;
    lock.unlock();
    Fold(b, rows_[b]);
    lock.lock();
    closed_[b] = 0;
    ++folded_;
    changed_.notify_all();
  }
  if (last) {
    Release(writer);
    return true;
  }
  ++writer->window_;
  writer->row_ = 0;
  // The buffer of the next window is free once the window it held is
  // folded. A worker keeps its permit while it can go on (fewer hand-overs:
  // each costs a context switch) and gives it to the others while it waits.
  auto buffer_free = [&] { return aborted_ || folded_ > writer->window_ - kBuffers; };
  if (!buffer_free()) {
    Release(writer);
    changed_.wait(lock, buffer_free);
    Acquire(lock, writer);
  }
  return !aborted_;
}

namespace {

// C += B^T B on the entries (j, i >= j) of C (p x p, row-major), B rows x p
// row-major. Every entry takes the rows one at a time, in order (four rows
// per sweep, added in sequence), so the result is the same for any blocking
// and any vector width; the loops along i vectorise.
PEMCAL_ALWAYS_INLINE void FoldRows(const double* __restrict B,
                                   int rows,
                                   int p,
                                   double* __restrict C) {
  int r = 0;
  for (; r + 4 <= rows; r += 4) {
    const double* b0 = B + static_cast<std::ptrdiff_t>(r) * p;
    const double* b1 = b0 + p;
    const double* b2 = b1 + p;
    const double* b3 = b2 + p;
    for (int j = 0; j < p; ++j) {
      const double c0 = b0[j], c1 = b1[j], c2 = b2[j], c3 = b3[j];
      double* Cj = C + static_cast<std::ptrdiff_t>(j) * p;
      for (int i = j; i < p; ++i) {
        Cj[i] = (((Cj[i] + b0[i] * c0) + b1[i] * c1) + b2[i] * c2) + b3[i] * c3;
      }
    }
  }
  for (; r < rows; ++r) {
    const double* b0 = B + static_cast<std::ptrdiff_t>(r) * p;
    for (int j = 0; j < p; ++j) {
      const double c0 = b0[j];
      double* Cj = C + static_cast<std::ptrdiff_t>(j) * p;
      for (int i = j; i < p; ++i) Cj[i] = Cj[i] + b0[i] * c0;
    }
  }
}

void FoldRowsBaseline(const double* B, int rows, int p, double* C) { FoldRows(B, rows, p, C); }
#if PEMCAL_HAVE_AVX2_TWIN
__attribute__((target("avx2"))) void FoldRowsAvx2(const double* B, int rows, int p, double* C) {
  FoldRows(B, rows, p, C);
}
#endif

}  // namespace

void LockstepGram::Fold(int buffer, int rows) {
  if (rows == 0 || p_ == 0) return;
#if PEMCAL_HAVE_AVX2_TWIN
  if (simd::Avx2Enabled()) return FoldRowsAvx2(buffers_[buffer].data(), rows, p_, sum_.data());
#endif
  FoldRowsBaseline(buffers_[buffer].data(), rows, p_, sum_.data());
}

bool LockstepGram::Run(const std::vector<int>& first,
                       const std::vector<int>& count,
                       const std::function<bool(int, Writer*)>& body) {
  std::vector<std::unique_ptr<Writer>> writers;
  for (int c = 0; c < workers_; ++c) {
    writers.emplace_back(new Writer(this, first.at(c), count.at(c)));
  }
  std::vector<std::exception_ptr> errors(workers_);
  std::vector<char> ok(workers_, 0);
  auto work = [&](int c) {
    Writer* w = writers[c].get();
    try {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        Acquire(lock, w);
      }
      bool good = body(c, w) && !w->dead_;
      if (good) {
        good = CloseWindow(w, true);
      } else {
        Abort();
      }
      ok[c] = good;
    } catch (...) {
      errors[c] = std::current_exception();
      Abort();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    Release(w);
  };
  std::vector<std::thread> threads;
  try {
    for (int c = 1; c < workers_; ++c) threads.emplace_back(work, c);
  } catch (...) {
    // No thread for a worker: the others would wait for it forever.
    Abort();
    for (std::thread& t : threads) t.join();
    throw;
  }
  work(0);
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return !aborted_ && std::all_of(ok.begin(), ok.end(), [](char g) { return g != 0; });
}

Eigen::MatrixXd LockstepGram::Sum() const {
  Eigen::MatrixXd full(p_, p_);
  for (int j = 0; j < p_; ++j) {
    for (int i = j; i < p_; ++i) full(i, j) = full(j, i) = sum_[static_cast<size_t>(j) * p_ + i];
  }
  return full;
}

}  // namespace pemcal
