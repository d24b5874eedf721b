// Runs a sink on a second thread, fed in time order by the filter's thread.
//
// At 21 free parameters the Fisher sink (whitening the lanes of e and S and
// folding them into the Gram sum) costs about as much as the filter pass that
// produces the innovations. PipelinedSink copies each innovation into a chunk
// and hands full chunks to a worker thread, which passes them, in order, to
// the inner sink; the filter's thread goes on filtering meanwhile.
//
// Results do not depend on the thread count, bit for bit: the inner sink
// receives exactly the calls it would receive without the pipeline, in the
// same order and with the same values (copies), and does the same arithmetic.
// Innovations of another type (other measurement sizes) and auxiliary terms
// (framework/prediction_error_cost.h: they follow the filter's innovations)
// first wait until the worker has passed on everything queued, then go to
// the inner sink directly, which keeps the order.
//
// Library rules: nothing here throws out of the worker thread (the inner
// sinks do not throw; a failure to start the thread falls back to calling the
// inner sink directly, with the same results).
#ifndef PEMCAL_FRAMEWORK_PIPELINED_SINK_H_
#define PEMCAL_FRAMEWORK_PIPELINED_SINK_H_

#include <array>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "framework/ekf.h"

namespace pemcal {

template <class Inner, typename T, int M>
class PipelinedSink {
 public:
  /// threaded = false: a plain forwarder (the one-thread case).
  PipelinedSink(Inner* inner, bool threaded) : inner_(inner) {
    if (!threaded) return;
    for (Chunk& c : ring_) c.items.resize(kChunkSize);
    try {
      worker_ = std::thread([this] { Work(); });
      threaded_ = true;
    } catch (...) {
      threaded_ = false;  // no thread to be had: call the inner sink directly
    }
  }
  PipelinedSink(const PipelinedSink&) = delete;
  PipelinedSink& operator=(const PipelinedSink&) = delete;

  /// Waits for the queued innovations and stops the worker.
  ~PipelinedSink() {
    if (!threaded_) return;
    Drain();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    ready_.notify_all();
    worker_.join();
  }

  void operator()(int k, const Innovation<T, M>& inn) {
    if (!threaded_) {
      (*inner_)(k, inn);
      return;
    }
    Chunk& c = ring_[fill_ % kRing];
    c.items[c.size].k = k;
    c.items[c.size].innovation = inn;
    if (++c.size == kChunkSize) Publish();
  }
  template <typename U, int M2>
  void operator()(int k, const Innovation<U, M2>& inn) {
    Drain();
    (*inner_)(k, inn);
  }
  template <typename U, int M2>
  void Auxiliary(int k, const Innovation<U, M2>& inn) {
    Drain();
    inner_->Auxiliary(k, inn);
  }

  /// Held-run deviation terms (framework/held_runs.h), when the inner sink
  /// takes them: passed on in order, like the auxiliary terms.
  template <typename U, int M2, class I = Inner>
  auto HeldScatter(int k, int count, const Innovation<U, M2>& noise)
      -> decltype(std::declval<I&>().HeldScatter(k, count, noise), void()) {
    Drain();
    inner_->HeldScatter(k, count, noise);
  }

  /// Returns when the inner sink has received every innovation passed so far.
  void Drain() {
    if (!threaded_) return;
    if (ring_[fill_ % kRing].size > 0) Publish();
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return consumed_ == published_; });
  }

 private:
  static constexpr int kChunkSize = 16;  // innovations handed over at a time
  static constexpr int kRing = 4;        // chunks in flight at most

  struct Item {
    int k;
    Innovation<T, M> innovation;
  };
  struct Chunk {
    std::vector<Item> items;
    int size = 0;
  };

  // Hands the chunk being filled to the worker; waits for a free chunk.
  void Publish() {
    std::unique_lock<std::mutex> lock(mutex_);
    ++published_;
    ++fill_;
    ready_.notify_one();
    done_.wait(lock, [this] { return published_ - consumed_ < kRing; });
    ring_[fill_ % kRing].size = 0;
  }

  void Work() {
    long next = 0;  // chunks consumed by this thread
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [&] { return stop_ || published_ > next; });
        if (published_ == next) return;  // stop_ with nothing left
      }
      // The chunk is the worker's until consumed_ moves past it: the
      // producer writes only chunks the worker has finished.
      const Chunk& c = ring_[next % kRing];
      for (int i = 0; i < c.size; ++i) (*inner_)(c.items[i].k, c.items[i].innovation);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        consumed_ = ++next;
      }
      done_.notify_all();
    }
  }

  Inner* inner_;
  bool threaded_ = false;
  std::array<Chunk, kRing> ring_;
  long fill_ = 0;  // index of the chunk being filled (producer only)
  std::mutex mutex_;
  std::condition_variable ready_, done_;
  long published_ = 0, consumed_ = 0;  // guarded by mutex_
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_PIPELINED_SINK_H_
