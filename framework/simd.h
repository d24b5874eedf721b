// Which vector instructions the dual-number passes run on.
//
// The hot functions of a pass (the EKF's time and measurement updates, with
// every call inlined into them: framework/ekf.h) are compiled twice: for the
// baseline x86-64 (SSE2, two lanes per instruction) and, on x86, a twin for
// AVX2 (four lanes per instruction), chosen at run time from the CPU. The
// twin uses AVX2 without FMA, so that its arithmetic is the baseline's
// operation for operation: a pass computes the same bits on either
// (tests/framework/simd_test.cc).
//
// Why it pays: the derivative lanes of a Dual<N> are N doubles on which
// every operation is a loop; with AVX2 the loops take half the instructions,
// and the code of a 36-lane update is no larger than that of a 16-lane one
// with SSE2 (code size, not arithmetic, is what limited the width of a pass:
// framework/lockstep_gram.h). So with AVX2 a pass carries up to 36 lanes,
// and one pass does what took three.
#ifndef PEMCAL_FRAMEWORK_SIMD_H_
#define PEMCAL_FRAMEWORK_SIMD_H_

#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
/// 1 where the AVX2 twins are compiled.
#define PEMCAL_HAVE_AVX2_TWIN 1
/// Inlines every call into the function it marks and compiles it for AVX2.
#define PEMCAL_FLATTEN_AVX2 __attribute__((flatten, target("avx2")))
#else
#define PEMCAL_HAVE_AVX2_TWIN 0
#define PEMCAL_FLATTEN_AVX2
#endif

namespace pemcal {
namespace simd {

/// The CPU runs AVX2 and the twins are compiled (detected once).
bool Avx2Available();
/// The AVX2 twins are used: available and not switched off.
bool Avx2Enabled();
/// Switches the AVX2 twins off (false) or back on (true, where available);
/// returns Avx2Enabled(). For tests and benchmarks that compare the two:
/// call it between evaluations, not during one.
bool SetAvx2Enabled(bool on);

/// Most derivative lanes one pass carries: 36 with the AVX2 twins, 16
/// without (framework/lockstep_gram.h, PlanLanes).
int MaxLanesPerPass();

}  // namespace simd
}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SIMD_H_
