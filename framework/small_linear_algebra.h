// Small fixed-size linear algebra written out so that it runs unchanged on
// double and on the dual scalars (no pivoting branches, no LAPACK).
#ifndef PEMCAL_FRAMEWORK_SMALL_LINEAR_ALGEBRA_H_
#define PEMCAL_FRAMEWORK_SMALL_LINEAR_ALGEBRA_H_

#include <cmath>

#include "framework/eigen_types.h"
#include "framework/scalar.h"

namespace pemcal {

/// True when x does not depend on the differentiated parameters: always for
/// double, and for a Jet when every derivative lane is exactly zero. Lets
/// code take a cheaper double path for inputs that happen to be constant.
inline bool LanesAllZero(double /*x*/) { return true; }
template <typename T, int N>
bool LanesAllZero(const ceres::Jet<T, N>& x) {
  for (int i = 0; i < N; ++i) {
    if (x.v[i] != T(0)) return false;
  }
  return true;
}
template <int N>
bool LanesAllZero(const Dual<N>& x) {
  for (int i = 0; i < N; ++i) {
    if (x.v[i] != 0.0) return false;
  }
  return true;
}
template <typename Derived>
bool LanesAllZero(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      if (!LanesAllZero(m(r, c))) return false;
    }
  }
  return true;
}

/// The value parts of a fixed-size matrix of scalars.
template <typename T, int R, int C>
Mat<double, R, C> ValuesOf(const Mat<T, R, C>& m) {
  Mat<double, R, C> v;
  for (int c = 0; c < C; ++c) {
    for (int r = 0; r < R; ++r) v(r, c) = ValueOf(m(r, c));
  }
  return v;
}

/// a0 b0 + (a1 b1 + a2 b2) for any indexable a, b: the grouping of Eigen's
/// unrolled three-term products, so that hand-written products give the
/// values Eigen's would.
template <class A, class B>
auto Dot3(const A& a, const B& b) {
  return a[0] * b[0] + (a[1] * b[1] + a[2] * b[2]);
}

/// a x b for 3-vectors of any scalar, written out (Eigen's cross() wants
/// one scalar type on both sides).
template <typename T>
Vec3<T> Cross3(const Vec3<T>& a, const Vec3<T>& b) {
  return Vec3<T>(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

/// [v]x A for a 3x3 A: v crossed with every column.
template <typename T>
Mat3<T> SkewTimes(const Vec3<T>& v, const Mat3<T>& A) {
  Mat3<T> out;
  for (int j = 0; j < 3; ++j) {
    const Vec3<T> c = A.col(j);
    out.col(j) = Cross3(v, c);
  }
  return out;
}

/// Cholesky factor L (lower triangular, S = L L^T) of a symmetric M x M
/// matrix. Returns false when S is not numerically positive definite; only
/// the lower triangle of S is read.
template <typename T, int M>
bool CholeskyLower(const Mat<T, M, M>& S, Mat<T, M, M>* L) {
  using std::sqrt;
  L->setZero();
  for (int j = 0; j < M; ++j) {
    T d = S(j, j);
    for (int k = 0; k < j; ++k) d -= (*L)(j, k) * (*L)(j, k);
    if (!(ValueOf(d) > 0.0)) return false;
    const T ljj = sqrt(d);
    (*L)(j, j) = ljj;
    for (int i = j + 1; i < M; ++i) {
      T s = S(i, j);
      for (int k = 0; k < j; ++k) s -= (*L)(i, k) * (*L)(j, k);
      (*L)(i, j) = s / ljj;
    }
  }
  return true;
}

/// Solves L x = b for lower-triangular L (forward substitution).
template <typename T, int M, int C>
Mat<T, M, C> SolveLower(const Mat<T, M, M>& L, const Mat<T, M, C>& b) {
  Mat<T, M, C> x;
  for (int c = 0; c < C; ++c) {
    for (int i = 0; i < M; ++i) {
      T s = b(i, c);
      for (int k = 0; k < i; ++k) s -= L(i, k) * x(k, c);
      x(i, c) = s / L(i, i);
    }
  }
  return x;
}

/// Solves L^T x = b for lower-triangular L (back substitution).
template <typename T, int M, int C>
Mat<T, M, C> SolveLowerTransposed(const Mat<T, M, M>& L, const Mat<T, M, C>& b) {
  Mat<T, M, C> x;
  for (int c = 0; c < C; ++c) {
    for (int i = M - 1; i >= 0; --i) {
      T s = b(i, c);
      for (int k = i + 1; k < M; ++k) s -= L(k, i) * x(k, c);
      x(i, c) = s / L(i, i);
    }
  }
  return x;
}

/// Inverse of a 3x3 matrix by cofactors; returns false when singular.
template <typename T>
bool Inverse3(const Mat3<T>& A, Mat3<T>* inv) {
  Mat3<T> c;
  c(0, 0) = A(1, 1) * A(2, 2) - A(1, 2) * A(2, 1);
  c(0, 1) = A(0, 2) * A(2, 1) - A(0, 1) * A(2, 2);
  c(0, 2) = A(0, 1) * A(1, 2) - A(0, 2) * A(1, 1);
  c(1, 0) = A(1, 2) * A(2, 0) - A(1, 0) * A(2, 2);
  c(1, 1) = A(0, 0) * A(2, 2) - A(0, 2) * A(2, 0);
  c(1, 2) = A(0, 2) * A(1, 0) - A(0, 0) * A(1, 2);
  c(2, 0) = A(1, 0) * A(2, 1) - A(1, 1) * A(2, 0);
  c(2, 1) = A(0, 1) * A(2, 0) - A(0, 0) * A(2, 1);
  c(2, 2) = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
  const T det = A(0, 0) * c(0, 0) + A(0, 1) * c(1, 0) + A(0, 2) * c(2, 0);
  using std::abs;
  if (!(abs(ValueOf(det)) > 1e-300)) return false;
  *inv = c / det;
  return true;
}

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SMALL_LINEAR_ALGEBRA_H_
