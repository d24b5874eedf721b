// The numeric-difference objective's Fisher information against the
// autodiff one on a cost whose innovations have several sizes (a 3-D term
// and a 1-D term per sample), and its refusal of a covariance that is not
// positive definite. The recording sink used to assume one size for every
// innovation of a pass: with a 1-D term among 3-D ones it read the numbers
// at the wrong places and returned a wrong matrix without complaint.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "framework/autodiff_objective.h"
#include "framework/dual.h"
#include "framework/error.h"
#include "framework/numeric_diff_objective.h"
#include "framework/small_linear_algebra.h"

namespace pemcal {
namespace {

template <typename T, int M>
bool Fill(const Vec<T, M>& e, const Mat<T, M, M>& S, Innovation<T, M>* inn) {
  using std::log;
  inn->e = e;
  inn->S = S;
  if (!CholeskyLower<T, M>(S, &inn->L)) return false;
  inn->whitened = SolveLower<T, M, 1>(inn->L, e);
  inn->mahalanobis2 = inn->whitened.squaredNorm();
  inn->log_det_S = T(0);
  for (int i = 0; i < M; ++i) inn->log_det_S += 2.0 * log(inn->L(i, i));
  return true;
}

// theta = (a, b, c): per sample k a 3-D term e = y_k - (a, a b, c) with
// S = diag(1 + b^2, 2, e^c) + 0.1, and a 1-D term e = z_k - a c with S = e^b.
// sign_of_S flips the 1-D variance to make S negative (refused).
struct MixedCost {
  // The size of the filter's innovations; the 1-D terms are of another size.
  static constexpr int kMeasurementDim = 3;
  double sign_of_S = 1.0;
  int NumParameters() const { return 3; }
  template <typename T, class Sink>
  bool Evaluate(const T* th, T* V, Sink& sink) const {
    using std::exp;
    *V = T(0);
    for (int k = 0; k < 20; ++k) {
      const double t = 0.1 * k;
      Vec<T, 3> e;
      e << T(std::sin(t)) - th[0], T(std::cos(t)) - th[0] * th[1], T(t) - th[2];
      Mat<T, 3, 3> S = Mat<T, 3, 3>::Constant(T(0.1));
      S(0, 0) += T(1) + th[1] * th[1];
      S(1, 1) += T(2);
      S(2, 2) += exp(th[2]);
      Innovation<T, 3> a;
      if (!Fill<T, 3>(e, S, &a)) return false;
      *V += T(0.5) * (a.mahalanobis2 + a.log_det_S);
      sink(k, a);
      Vec<T, 1> e1;
      e1 << T(0.5 * t) - th[0] * th[2];
      Mat<T, 1, 1> S1;
      S1 << T(sign_of_S) * exp(th[1]);
      Innovation<T, 1> b;
      if (!Fill<T, 1>(e1, S1, &b)) return false;
      *V += T(0.5) * (b.mahalanobis2 + b.log_det_S);
      sink.Auxiliary(k, b);
    }
    return true;
  }
  template <typename T>
  bool Evaluate(const T* th, T* V) const {
    NullSink sink;
    return Evaluate(th, V, sink);
  }
};

ParameterLayout Layout() {
  ParameterLayout layout;
  layout.Add("theta", 3, 1, Eigen::Vector3d(0.3, 0.7, -0.2), "", "test", true);
  return layout;
}

TEST(NumericFisherTest, MixedInnovationSizesMatchAutodiff) {
  auto cost = std::make_shared<const MixedCost>();
  const AutoDiffObjective<MixedCost> exact(cost, Layout());
  const NumericDiffObjective<MixedCost> numeric(cost, Layout());
  const Eigen::VectorXd x = Eigen::Vector3d(0.3, 0.7, -0.2);
  double v1, v2;
  Eigen::VectorXd g1, g2;
  Eigen::MatrixXd F1, F2;
  ASSERT_TRUE(exact.Evaluate(x, &v1, &g1, &F1));
  ASSERT_TRUE(numeric.Evaluate(x, &v2, &g2, &F2));
  EXPECT_NEAR(v1, v2, 1e-12 * std::abs(v1));
  // Forward differences with step 1e-5: first-order error ~1e-5 relative.
  EXPECT_LT((F1 - F2).norm(), 1e-4 * F1.norm()) << "autodiff\n" << F1 << "\nnumeric\n" << F2;
  EXPECT_LT((g1 - g2).norm(), 1e-6 * g1.norm());
}

TEST(NumericFisherTest, CovarianceNotPositiveDefiniteIsRefused) {
  auto cost = std::make_shared<MixedCost>();
  cost->sign_of_S = -1.0;
  const NumericDiffObjective<MixedCost> numeric(cost, Layout());
  double v;
  Eigen::MatrixXd F;
  EXPECT_FALSE(numeric.Evaluate(Eigen::Vector3d(0.3, 0.7, -0.2), &v, nullptr, &F));
}

// More free parameters than the widest Jet: refused when the objective is
// built, with the count in the message (it used to answer "outside the
// domain" at every point, which an optimizer reports as a numerical failure).
struct WideCost {
  static constexpr int kMeasurementDim = 1;
  int NumParameters() const { return kMaxAutoDiffParameters + 1; }
  template <typename T, class Sink>
  bool Evaluate(const T* th, T* V, Sink&) const {
    *V = T(0);
    for (int i = 0; i < NumParameters(); ++i) *V += th[i] * th[i];
    return true;
  }
};

TEST(AutoDiffObjectiveTest, TooManyFreeParametersAreRefused) {
  ParameterLayout layout;
  layout.Add("theta",
             kMaxAutoDiffParameters + 1,
             1,
             Eigen::VectorXd::Zero(kMaxAutoDiffParameters + 1),
             "",
             "test",
             true);
  try {
    AutoDiffObjective<WideCost> objective(std::make_shared<const WideCost>(), layout);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(
        std::string(e.what()).find(std::to_string(kMaxAutoDiffParameters + 1) + " free parameters"),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace pemcal
