// Dual<N>: a forward-mode dual number with N derivative lanes, the scalar
// that AutoDiffObjective runs the filter on.
//
//   x = a + sum_j v_j eps_j,  eps_i eps_j = 0:
//   a is the value, v (N doubles) the derivatives of a with respect to the
//   seeded parameters. Same members and meaning as ceres::Jet<double, N>
//   (.a, .v), so the sinks and the scalar helpers read both.
//
// Why not ceres::Jet: Jet's arithmetic is written as Eigen expressions over
// its lanes. GCC inlines them only while the enclosing function is small, so
// in the filter's long functions every Jet operation beyond 16 lanes became an
// out-of-line Eigen assignment loop and the cost of a pass grew several times
// faster than the number of lanes (12.5 us per sample at 24 lanes against
// 1.9 us at 12, bench/cost_benchmark). Here every operation is a plain loop
// over the lanes, forced inline, which the compiler vectorises: the cost of
// a pass is a constant (the value part) plus a part linear in N.
//
// The value part of every operation is the double operation itself (a / b,
// not a * (1 / b)), so a pass on Dual computes the cost a pass on double
// computes, up to the grouping Eigen's vectorised double products choose.
#ifndef PEMCAL_FRAMEWORK_DUAL_H_
#define PEMCAL_FRAMEWORK_DUAL_H_

#include <Eigen/Core>
#include <cmath>
#include <limits>

#if defined(__GNUC__) || defined(__clang__)
#define PEMCAL_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define PEMCAL_ALWAYS_INLINE inline
#endif

namespace pemcal {

template <int N>
struct Dual {
  static_assert(N > 0, "a dual number needs at least one lane");
  using Lanes = Eigen::Matrix<double, N, 1>;

  double a;
  Lanes v;

  /// Uninitialised, like a double (unlike ceres::Jet, which zeroes itself):
  /// Eigen default-constructs every entry of a Dual matrix, and zeroing
  /// matrices that are written next cost 9 % of a pass. Write before reading.
  Dual() = default;
  /// Copies are plain lane loops (Eigen's own copy of the lanes is not
  /// inlined in long functions).
  PEMCAL_ALWAYS_INLINE Dual(const Dual& o) : a(o.a) {
    for (int i = 0; i < N; ++i) v[i] = o.v[i];
  }
  PEMCAL_ALWAYS_INLINE Dual& operator=(const Dual& o) {
    a = o.a;
    for (int i = 0; i < N; ++i) v[i] = o.v[i];
    return *this;
  }
  /// A constant: value x, all lanes zero.
  PEMCAL_ALWAYS_INLINE explicit Dual(double x) : a(x) { SetLanes(0.0); }
  /// The k-th variable at value x: lane k is 1, the others 0.
  PEMCAL_ALWAYS_INLINE Dual(double x, int k) : a(x) {
    SetLanes(0.0);
    v[k] = 1.0;
  }

  /// A Dual whose lanes the caller writes next (no zeroing).
  struct Uninitialized {};
  PEMCAL_ALWAYS_INLINE Dual(double x, Uninitialized) : a(x) {}

  PEMCAL_ALWAYS_INLINE Dual& operator+=(const Dual& y) {
    a += y.a;
    for (int i = 0; i < N; ++i) v[i] += y.v[i];
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator-=(const Dual& y) {
    a -= y.a;
    for (int i = 0; i < N; ++i) v[i] -= y.v[i];
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator*=(const Dual& y) {
    // (a + v)(b + w) = ab + (a w + b v): read both values first.
    const double x = a, b = y.a;
    a = x * b;
    for (int i = 0; i < N; ++i) v[i] = x * y.v[i] + v[i] * b;
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator/=(const Dual& y) {
    const double q = a / y.a, inv = 1.0 / y.a;
    for (int i = 0; i < N; ++i) v[i] = (v[i] - q * y.v[i]) * inv;
    a = q;
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator+=(double s) {
    a += s;
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator-=(double s) {
    a -= s;
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator*=(double s) {
    a *= s;
    for (int i = 0; i < N; ++i) v[i] *= s;
    return *this;
  }
  PEMCAL_ALWAYS_INLINE Dual& operator/=(double s) {
    const double inv = 1.0 / s;
    a /= s;
    for (int i = 0; i < N; ++i) v[i] *= inv;
    return *this;
  }

 private:
  PEMCAL_ALWAYS_INLINE void SetLanes(double x) {
    for (int i = 0; i < N; ++i) v[i] = x;
  }
};

namespace dual_internal {
template <int N>
using U = typename Dual<N>::Uninitialized;
}  // namespace dual_internal

// --- arithmetic -------------------------------------------------------------

template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator+(const Dual<N>& x) {
  return x;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator-(const Dual<N>& x) {
  Dual<N> r(-x.a, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = -x.v[i];
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator+(const Dual<N>& x, const Dual<N>& y) {
  Dual<N> r(x.a + y.a, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = x.v[i] + y.v[i];
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator-(const Dual<N>& x, const Dual<N>& y) {
  Dual<N> r(x.a - y.a, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = x.v[i] - y.v[i];
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator*(const Dual<N>& x, const Dual<N>& y) {
  Dual<N> r(x.a * y.a, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = x.a * y.v[i] + x.v[i] * y.a;
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator/(const Dual<N>& x, const Dual<N>& y) {
  const double q = x.a / y.a, inv = 1.0 / y.a;
  Dual<N> r(q, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = (x.v[i] - q * y.v[i]) * inv;
  return r;
}

template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator+(const Dual<N>& x, double s) {
  Dual<N> r(x);
  r.a += s;
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator+(double s, const Dual<N>& x) {
  return x + s;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator-(const Dual<N>& x, double s) {
  Dual<N> r(x);
  r.a -= s;
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator-(double s, const Dual<N>& x) {
  Dual<N> r(s - x.a, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = -x.v[i];
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator*(const Dual<N>& x, double s) {
  Dual<N> r(x.a * s, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = x.v[i] * s;
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator*(double s, const Dual<N>& x) {
  Dual<N> r(s * x.a, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = s * x.v[i];
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator/(const Dual<N>& x, double s) {
  const double inv = 1.0 / s;
  Dual<N> r(x.a / s, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = x.v[i] * inv;
  return r;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> operator/(double s, const Dual<N>& y) {
  // d(s / y) = -(s / y) / y dy.
  const double q = s / y.a, f = -q / y.a;
  Dual<N> r(q, dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = f * y.v[i];
  return r;
}

// --- comparisons: on the value part, as for ceres::Jet ----------------------

#define PEMCAL_DUAL_COMPARISON(op)                                            \
  template <int N>                                                            \
  PEMCAL_ALWAYS_INLINE bool operator op(const Dual<N>& x, const Dual<N>& y) { \
    return x.a op y.a;                                                        \
  }                                                                           \
  template <int N>                                                            \
  PEMCAL_ALWAYS_INLINE bool operator op(const Dual<N>& x, double s) {         \
    return x.a op s;                                                          \
  }                                                                           \
  template <int N>                                                            \
  PEMCAL_ALWAYS_INLINE bool operator op(double s, const Dual<N>& y) {         \
    return s op y.a;                                                          \
  }
PEMCAL_DUAL_COMPARISON(<)
PEMCAL_DUAL_COMPARISON(<=)
PEMCAL_DUAL_COMPARISON(>)
PEMCAL_DUAL_COMPARISON(>=)
PEMCAL_DUAL_COMPARISON(==)
PEMCAL_DUAL_COMPARISON(!=)
#undef PEMCAL_DUAL_COMPARISON

// --- functions (found by argument-dependent lookup after `using std::f`) ----

namespace dual_internal {
/// f(x) with f(x.a) = value and f'(x.a) = slope: lanes scaled by the slope.
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> Chain(const Dual<N>& x, double value, double slope) {
  Dual<N> r(value, U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = slope * x.v[i];
  return r;
}
}  // namespace dual_internal

template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> sqrt(const Dual<N>& x) {
  const double s = std::sqrt(x.a);
  return dual_internal::Chain(x, s, 0.5 / s);
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> exp(const Dual<N>& x) {
  const double e = std::exp(x.a);
  return dual_internal::Chain(x, e, e);
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> log(const Dual<N>& x) {
  return dual_internal::Chain(x, std::log(x.a), 1.0 / x.a);
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> sin(const Dual<N>& x) {
  return dual_internal::Chain(x, std::sin(x.a), std::cos(x.a));
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> cos(const Dual<N>& x) {
  return dual_internal::Chain(x, std::cos(x.a), -std::sin(x.a));
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> abs(const Dual<N>& x) {
  return x.a < 0.0 ? -x : x;
}
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> fabs(const Dual<N>& x) {
  return abs(x);
}
/// atan2(y, x): d = (x dy - y dx) / (x^2 + y^2).
template <int N>
PEMCAL_ALWAYS_INLINE Dual<N> atan2(const Dual<N>& y, const Dual<N>& x) {
  const double inv = 1.0 / (x.a * x.a + y.a * y.a);
  const double cx = x.a * inv, cy = -y.a * inv;
  Dual<N> r(std::atan2(y.a, x.a), dual_internal::U<N>());
  for (int i = 0; i < N; ++i) r.v[i] = cx * y.v[i] + cy * x.v[i];
  return r;
}
/// Finite when the value and every lane are.
template <int N>
PEMCAL_ALWAYS_INLINE bool isfinite(const Dual<N>& x) {
  if (!std::isfinite(x.a)) return false;
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(x.v[i])) return false;
  }
  return true;
}

}  // namespace pemcal

namespace Eigen {

// Eigen's traits for a scalar type: a real, signed, non-integer number whose
// multiplication costs a few additions (Eigen uses the costs to decide how
// far to unroll fixed-size expressions).
template <int N>
struct NumTraits<pemcal::Dual<N>> {
  using Real = pemcal::Dual<N>;
  using NonInteger = pemcal::Dual<N>;
  using Nested = pemcal::Dual<N>;
  using Literal = pemcal::Dual<N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 3,
  };
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real dummy_precision() { return Real(1e-12); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(-std::numeric_limits<double>::max()); }
  static int digits10() { return NumTraits<double>::digits10(); }
};

// Dual (op) double -> Dual in Eigen expressions.
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<pemcal::Dual<N>, double, BinaryOp> {
  using ReturnType = pemcal::Dual<N>;
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, pemcal::Dual<N>, BinaryOp> {
  using ReturnType = pemcal::Dual<N>;
};

}  // namespace Eigen

#endif  // PEMCAL_FRAMEWORK_DUAL_H_
