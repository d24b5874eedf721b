// Dual<N> (framework/dual.h): every operation's lanes against central
// differences and against ceres::Jet, the value part against the double
// operation bit for bit, and a whole filter pass on Dual against the pass on
// double and on ceres::Jet.
#include "framework/dual.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/prediction_error_cost.h"
#include "framework/sequence.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using D2 = Dual<2>;
using J2 = ceres::Jet<double, 2>;

// A binary function f(x, y) written once for double, Dual and Jet.
struct Case {
  std::string name;
  std::function<double(double, double)> f;
  std::function<D2(const D2&, const D2&)> fd;
  std::function<J2(const J2&, const J2&)> fj;
  double x, y;
};

#define PEMCAL_CASE(name, expr, x, y)                                                    \
  Case {                                                                                 \
    name,                                                                                \
        [](double a, [[maybe_unused]] double b) {                                        \
          using std::sqrt, std::exp, std::log, std::sin, std::cos, std::atan2, std::abs; \
          return expr;                                                                   \
        },                                                                               \
        [](const D2& a, [[maybe_unused]] const D2& b) { return expr; },                  \
        [](const J2& a, [[maybe_unused]] const J2& b) { return expr; }, x, y             \
  }

std::vector<Case> Cases() {
  return {
      PEMCAL_CASE("x + y", a + b, 0.7, -1.3),
      PEMCAL_CASE("x - y", a - b, 0.7, -1.3),
      PEMCAL_CASE("x * y", a * b, 0.7, -1.3),
      PEMCAL_CASE("x / y", a / b, 0.7, -1.3),
      PEMCAL_CASE("-x + 2.5", -a + 2.5, 0.7, -1.3),
      PEMCAL_CASE("2.5 - x * y", 2.5 - a * b, 0.7, -1.3),
      PEMCAL_CASE("3 / x + y / 3", 3.0 / a + b / 3.0, 0.7, -1.3),
      PEMCAL_CASE("3 * x - y * 3", 3.0 * a - b * 3.0, 0.7, -1.3),
      PEMCAL_CASE("sqrt(x * x + y * y)", sqrt(a * a + b * b), 0.7, -1.3),
      PEMCAL_CASE("exp(x) * log(-y)", exp(a) * log(-b), 0.7, -1.3),
      PEMCAL_CASE("sin(x) / cos(y)", sin(a) / cos(b), 0.7, -1.3),
      PEMCAL_CASE("atan2(y, x)", atan2(b, a), 0.7, -1.3),
      PEMCAL_CASE("atan2(x, y)", atan2(a, b), -0.7, -1.3),
      PEMCAL_CASE("abs(y) * x", abs(b) * a, 0.7, -1.3),
  };
}

// Compound assignments, checked the same way.
template <typename T>
T Compound(const T& a, const T& b) {
  T r = a;
  r += b;
  r *= a;
  r -= 0.5;
  r /= b;
  r *= 3.0;
  r += 1.0;
  r /= 2.0;
  r -= a;
  return r;
}

TEST(Dual, LanesMatchCentralDifferencesAndJet) {
  std::vector<Case> cases = Cases();
  cases.push_back(Case{"compound", Compound<double>, Compound<D2>, Compound<J2>, 0.7, -1.3});
  for (const Case& c : cases) {
    const D2 xd(c.x, 0), yd(c.y, 1);
    const D2 rd = c.fd(xd, yd);
    const J2 rj = c.fj(J2(c.x, 0), J2(c.y, 1));
    // The value is the double function's, bit for bit.
    EXPECT_EQ(rd.a, c.f(c.x, c.y)) << c.name;
    const double h = 1e-6;
    const double dx = (c.f(c.x + h, c.y) - c.f(c.x - h, c.y)) / (2 * h);
    const double dy = (c.f(c.x, c.y + h) - c.f(c.x, c.y - h)) / (2 * h);
    // Central differences: truncation h^2 |f'''| / 6 and rounding eps |f| / h,
    // both below 1e-8 for these functions at these points.
    EXPECT_NEAR(rd.v[0], dx, 1e-8 * (1 + std::abs(dx))) << c.name;
    EXPECT_NEAR(rd.v[1], dy, 1e-8 * (1 + std::abs(dy))) << c.name;
    // ceres::Jet: the same derivative up to rounding.
    EXPECT_NEAR(rd.v[0], rj.v[0], 1e-14 * (1 + std::abs(rj.v[0]))) << c.name;
    EXPECT_NEAR(rd.v[1], rj.v[1], 1e-14 * (1 + std::abs(rj.v[1]))) << c.name;
  }
}

TEST(Dual, ComparisonsLookAtTheValueOnly) {
  const D2 a(1.0, 0), b(2.0, 1);
  EXPECT_TRUE(a < b && a <= b && b > a && b >= a && a != b && !(a == b));
  EXPECT_TRUE(a < 1.5 && 1.5 < b && a == 1.0 && 2.0 == b);
  D2 c(1.0, 1);  // same value, other lanes: equal
  EXPECT_TRUE(a == c);
  EXPECT_TRUE(isfinite(a));
  c.v[1] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(isfinite(c));  // a non-finite lane is caught
  EXPECT_FALSE(IsFiniteAll(c));
}

TEST(Dual, SquareRootAtZeroHasAnInfiniteLane) {
  // The mirror of the small-angle branches of framework/rotation.h: sqrt at 0
  // has no derivative, and IsFiniteAll sees it (it must not pass silently).
  const D2 r = sqrt(D2(0.0, 0));
  EXPECT_EQ(r.a, 0.0);
  EXPECT_FALSE(IsFiniteAll(r));
}

// One filter pass on the poster's protocol, free blocks as named.
double CostOn(const std::vector<std::string>& free, int which, Eigen::VectorXd* gradient) {
  const testing::SimulatedProblem p = testing::PosterProblem(free, 3);
  const accgyro::AccGyroSetup& setup = p.setup;
  const auto& cost = p.cost;
  // A point off the truth, so that every gradient entry is nonzero.
  Eigen::VectorXd x = setup.layout.FreeValues(p.theta_true);
  x.array() += 1e-3;
  const Eigen::VectorXd theta = setup.layout.Expand(x);
  const std::vector<int> free_idx = setup.layout.FreeIndices();
  if (which == 0) {  // double
    double V = 0.0;
    EXPECT_TRUE(cost->Evaluate(theta.data(), &V));
    return V;
  }
  constexpr int N = 24;
  EXPECT_LE(static_cast<int>(free_idx.size()), N);
  if (which == 1) {  // Dual
    std::vector<Dual<N>> th;
    for (int i = 0; i < theta.size(); ++i) th.emplace_back(theta[i]);
    for (std::size_t j = 0; j < free_idx.size(); ++j) th[free_idx[j]].v[j] = 1.0;
    Dual<N> V;
    EXPECT_TRUE(cost->Evaluate(th.data(), &V));
    *gradient = V.v.head(free_idx.size());
    return V.a;
  }
  std::vector<ceres::Jet<double, N>> th;  // ceres::Jet
  for (int i = 0; i < theta.size(); ++i) th.emplace_back(theta[i]);
  for (std::size_t j = 0; j < free_idx.size(); ++j) th[free_idx[j]].v[j] = 1.0;
  ceres::Jet<double, N> V;
  EXPECT_TRUE(cost->Evaluate(th.data(), &V));
  *gradient = V.v.head(free_idx.size());
  return V.a;
}

TEST(Dual, FilterPassAgreesWithDoubleAndJet) {
  const std::vector<std::string> d_ba = {"accelerometer.gain_misalignment", "accelerometer.bias"};
  std::vector<std::string> all = d_ba;
  for (const char* b : {"gyroscope.bias", "gyroscope.gain_misalignment"}) all.push_back(b);
  for (const auto& free : {d_ba, all}) {
    Eigen::VectorXd g_dual, g_jet, unused;
    const double v_double = CostOn(free, 0, &unused);
    const double v_dual = CostOn(free, 1, &g_dual);
    const double v_jet = CostOn(free, 2, &g_jet);
    // Same operations in the value part, up to the grouping Eigen's
    // vectorised double products may choose (and the differentiated branch
    // of GyroIntegration when the gyroscope blocks are free).
    EXPECT_NEAR(v_dual, v_double, 1e-13 * std::abs(v_double)) << free.size();
    // Jet divides as a * (1 / b): its value may differ by rounding.
    EXPECT_NEAR(v_jet, v_dual, 1e-12 * std::abs(v_dual));
    ASSERT_EQ(g_dual.size(), g_jet.size());
    EXPECT_LT((g_dual - g_jet).lpNorm<Eigen::Infinity>(), 1e-9 * g_jet.lpNorm<Eigen::Infinity>())
        << (g_dual - g_jet).transpose();
  }
}

}  // namespace
}  // namespace pemcal
