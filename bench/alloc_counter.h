// Heap accounting for the benchmark programs: the global operator new and
// delete of the binary that links alloc_counter.cc count the C++ allocations
// (every new, including those of std containers and Eigen's dynamic
// matrices) and track the live and peak heap bytes, so that a benchmark can
// report how much memory one evaluation needs (and show it does not grow
// with the log). Direct calls of malloc/calloc/realloc (C libraries such as
// yaml-cpp's or NLopt's internals) are not seen; pemcal's own code allocates
// only through new. For the whole process's peak memory, see
// scripts/time_process.sh (maximum resident set size).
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
