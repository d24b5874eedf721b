// Heap accounting for the benchmark programs: the global operator new and
// delete of the binary that links alloc_counter.cc count every allocation
// and track the live and peak heap bytes, so that a benchmark can report how
// much memory one evaluation needs (and show it does not grow with the log).
#ifndef PEMCAL_BENCH_ALLOC_COUNTER_H_
#define PEMCAL_BENCH_ALLOC_COUNTER_H_

namespace pemcal {
namespace bench {

/// Heap use between Start() and Stop(): number of allocations and the peak
/// of the live heap above its level at Start() (bytes, as malloc reports
/// the block sizes).
struct HeapUse {
  long allocations = 0;
  long peak_bytes = 0;
};

class HeapMeter {
 public:
  void Start();
  HeapUse Stop() const;

 private:
  long allocations_at_start_ = 0;
  long live_at_start_ = 0;
};

}  // namespace bench
}  // namespace pemcal

#endif  // PEMCAL_BENCH_ALLOC_COUNTER_H_
