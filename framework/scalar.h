// Helpers that let the same code run on double, on pemcal::Dual<N>
// (framework/dual.h, the scalar of the automatic differentiation) and on
// ceres::Jet<double, N> (kept for tests that check the two agree).
//
// Everything on the path from the parameters theta to the likelihood is
// templated on the scalar T. Comparisons and branches look at the value part
// only (a Jet compares by its scalar part), so every branch must be correct
// for the derivative lanes as well; IsFiniteAll() checks both.
#ifndef PEMCAL_FRAMEWORK_SCALAR_H_
#define PEMCAL_FRAMEWORK_SCALAR_H_

#include <ceres/jet.h>

#include <cmath>

#include "framework/dual.h"

namespace pemcal {

/// The value part of a scalar: the number itself for double, .a for a Jet.
inline double ValueOf(double x) { return x; }
template <typename T, int N>
double ValueOf(const ceres::Jet<T, N>& x) {
  return x.a;
}
template <int N>
double ValueOf(const Dual<N>& x) {
  return x.a;
}

/// True when the value and, for a Jet, every derivative lane are finite.
inline bool IsFiniteAll(double x) { return std::isfinite(x); }
template <typename T, int N>
bool IsFiniteAll(const ceres::Jet<T, N>& x) {
  if (!std::isfinite(x.a)) return false;
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(x.v[i])) return false;
  }
  return true;
}
template <int N>
bool IsFiniteAll(const Dual<N>& x) {
  return isfinite(x);
}

/// Number of derivative lanes of a scalar type (0 for double).
template <typename T>
struct JetTraits {
  static constexpr int kLanes = 0;
};
template <typename T, int N>
struct JetTraits<ceres::Jet<T, N>> {
  static constexpr int kLanes = N;
};
template <int N>
struct JetTraits<Dual<N>> {
  static constexpr int kLanes = N;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SCALAR_H_
