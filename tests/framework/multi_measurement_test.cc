// Several measurement models in one filter step (framework/
// prediction_error_cost.h, Channels): a linear model with a 2-D sensor at
// every sample and a 1-D sensor at a third of the rate with gaps, against a
// textbook Kalman filter that stacks the available measurements of each
// sample into one joint update. For independent noises the sequential
// likelihood and the joint one are the same number (the chain rule), so the
// two agree to rounding; with the second sensor never available the
// channel form is the single-model form bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/availability.h"
#include "framework/nis_sink.h"
#include "framework/prediction_error_cost.h"
#include "framework/prediction_error_problem.h"
#include "tests/framework/constant_velocity_toy.h"

namespace pemcal {
namespace {

using testing::CvProcess;
constexpr double kQ = testing::kToyQ;

// theta = (g, b, c, log r_a, log r_v, log r_b): y_a = (g p + b, v) + e_a,
// e_a ~ N(0, diag(r_a^2, r_v^2)); y_b = p + c v + e_b, e_b ~ N(0, r_b^2).
constexpr int kParams = 6;
constexpr double kDt = 0.01;
const double kTruth[kParams] = {1.05, 0.2, 0.3, std::log(0.05), std::log(0.1), std::log(0.02)};

// x = (p, v), constant velocity (tests/framework/constant_velocity_toy.h); sensor A.
template <typename T>
using SensorA = testing::PositionVelocitySensor<T>;
template <typename T>
struct SensorB {
  static constexpr int kMeasDim = 1;
  T c;
  Vec<T, 1> Predict(const Vec<T, 2>& x, Mat<T, 1, 2>* H) const {
    *H << T(1), c;
    return Vec<T, 1>(x[0] + c * x[1]);
  }
};

template <typename T>
struct ToySystem {
  CvProcess<T> process;
  SensorA<T> measurement;  // the single-model form's model
  SensorB<T> sensor_b;
  Mat<T, 2, 2> R_a;
  Mat<T, 1, 1> R_b;
};

struct ToyData {
  std::vector<Eigen::Vector2d> y_a;
  std::vector<double> y_b;  // NaN: a gap; only every third sample is read
};

bool BAvailable(const ToyData& d, int k) { return k % 3 == 0 && !std::isnan(d.y_b[k]); }

// Common to both forms of the definition.
struct ToyBase {
  std::shared_ptr<const ToyData> data;
  EkfOptions ekf;
  int NumParameters() const { return kParams; }
  int NumParts() const { return 1; }
  SampleRange Part(int) const { return {0, static_cast<int>(data->y_a.size())}; }
  const EkfOptions& ekf_options() const { return ekf; }
  Vec<double, 1> Input(int) const { return Vec<double, 1>::Zero(); }
  double Period(int) const { return kDt; }
  template <typename T>
  ToySystem<T> MakeSystem(const T* theta) const {
    using std::exp;
    ToySystem<T> s;
    s.measurement = {theta[0], theta[1]};
    s.sensor_b = {theta[2]};
    s.R_a << exp(T(2) * theta[3]), T(0), T(0), exp(T(2) * theta[4]);
    s.R_b << exp(T(2) * theta[5]);
    return s;
  }
  template <typename T>
  bool InitialState(int, const ToySystem<T>&, Vec<T, 2>* x0, Mat<T, 2, 2>* P0) const {
    x0->setZero();
    *P0 = Mat<T, 2, 2>::Identity();
    return true;
  }
  template <typename T, class Sink>
  bool AuxiliaryCost(const ToySystem<T>&, T*, Sink&) const {
    return true;
  }
};

// Sensor A only, in the single-model form.
struct SingleToy : ToyBase {
  Eigen::Vector2d Measurement(int k) const { return data->y_a[k]; }
  template <typename T>
  Mat<T, 2, 2> MeasurementNoise(const ToySystem<T>& s, int) const {
    return s.R_a;
  }
};

// Both sensors as channels; b_never: sensor B is never available.
struct ChannelToy : ToyBase {
  bool b_never = false;
  template <typename T>
  struct ChannelA {
    static constexpr int kMeasDim = 2;
    const ChannelToy* def;
    const ToySystem<T>* s;
    bool Available(int) const { return true; }
    Eigen::Vector2d Measurement(int k) const { return def->data->y_a[k]; }
    const SensorA<T>& ModelAt(int, Vec<T, 2>*) const { return s->measurement; }
    Mat<T, 2, 2> Noise(int) const { return s->R_a; }
  };
  template <typename T>
  struct ChannelB {
    static constexpr int kMeasDim = 1;
    const ChannelToy* def;
    const ToySystem<T>* s;
    bool Available(int k) const { return !def->b_never && BAvailable(*def->data, k); }
    Vec<double, 1> Measurement(int k) const { return Vec<double, 1>(def->data->y_b[k]); }
    const SensorB<T>& ModelAt(int, Vec<T, 1>*) const { return s->sensor_b; }
    Mat<T, 1, 1> Noise(int) const { return s->R_b; }
  };
  template <typename T>
  std::tuple<ChannelA<T>, ChannelB<T>> Channels(const ToySystem<T>& s) const {
    return {ChannelA<T>{this, &s}, ChannelB<T>{this, &s}};
  }
};

// A log of n samples from the model at kTruth, with gaps in sensor B.
std::shared_ptr<ToyData> Simulate(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  auto data = std::make_shared<ToyData>();
  Eigen::Vector2d x(normal(rng), normal(rng));  // x0 ~ N(0, I), as the filter assumes
  const Eigen::Matrix2d Q = (Eigen::Matrix2d() << kQ * kDt * kDt * kDt / 3,
                             kQ * kDt * kDt / 2,
                             kQ * kDt * kDt / 2,
                             kQ * kDt)
                                .finished();
  const Eigen::Matrix2d LQ = Q.llt().matrixL();
  for (int k = 0; k < n; ++k) {
    data->y_a.emplace_back(kTruth[0] * x[0] + kTruth[1] + std::exp(kTruth[3]) * normal(rng),
                           x[1] + std::exp(kTruth[4]) * normal(rng));
    const double yb = x[0] + kTruth[2] * x[1] + std::exp(kTruth[5]) * normal(rng);
    data->y_b.push_back(k % 50 < 10 ? std::numeric_limits<double>::quiet_NaN() : yb);
    x = Eigen::Vector2d(x[0] + x[1] * kDt, x[1]) + LQ * Eigen::Vector2d(normal(rng), normal(rng));
  }
  return data;
}

// The textbook filter: at each sample one joint update with the stacked
// available measurements, H, R block diagonal.
double StackedKalmanCost(const ToyData& d, const double* th) {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity();
  double cost = 0.0;
  const int n = static_cast<int>(d.y_a.size());
  for (int k = 0; k < n; ++k) {
    const bool b = BAvailable(d, k);
    const int m = b ? 3 : 2;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, 2), R = Eigen::MatrixXd::Zero(m, m);
    Eigen::VectorXd y(m), y_hat(m);
    H(0, 0) = th[0];
    H(1, 1) = 1.0;
    y[0] = d.y_a[k][0];
    y[1] = d.y_a[k][1];
    y_hat[0] = th[0] * x[0] + th[1];
    y_hat[1] = x[1];
    R(0, 0) = std::exp(2 * th[3]);
    R(1, 1) = std::exp(2 * th[4]);
    if (b) {
      H.row(2) << 1, th[2];
      y[2] = d.y_b[k];
      y_hat[2] = x[0] + th[2] * x[1];
      R(2, 2) = std::exp(2 * th[5]);
    }
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    const Eigen::VectorXd e = y - y_hat;
    const Eigen::MatrixXd L = llt.matrixL();
    cost += 0.5 * (e.dot(llt.solve(e)) + 2.0 * L.diagonal().array().log().sum());
    const Eigen::MatrixXd K = P * H.transpose() * llt.solve(Eigen::MatrixXd::Identity(m, m));
    x += K * e;
    P = (Eigen::Matrix2d::Identity() - K * H) * P;
    P = 0.5 * (P + P.transpose()).eval();
    if (k + 1 < n) {
      Eigen::Matrix2d F;
      F << 1, kDt, 0, 1;
      const Eigen::Matrix2d Q = (Eigen::Matrix2d() << kQ * kDt * kDt * kDt / 3,
                                 kQ * kDt * kDt / 2,
                                 kQ * kDt * kDt / 2,
                                 kQ * kDt)
                                    .finished();
      x = F * x;
      P = F * P * F.transpose() + Q;
    }
  }
  return cost;
}

ChannelToy MakeChannelToy(std::shared_ptr<const ToyData> data) {
  ChannelToy def;
  def.data = std::move(data);
  return def;
}

TEST(MultiMeasurement, SequentialChannelsEqualTheStackedJointUpdate) {
  const auto data = Simulate(600, 1);
  const PredictionErrorCost<ChannelToy> cost(std::make_shared<ChannelToy>(MakeChannelToy(data)));
  static_assert(PredictionErrorCost<ChannelToy>::kNumChannels == 2);
  static_assert(PredictionErrorCost<ChannelToy>::kMeasurementDim == 2);
  // At the truth and away from it (another gain, bias, noise).
  const double away[kParams] = {0.9, -0.1, 0.5, std::log(0.08), std::log(0.2), std::log(0.05)};
  for (const double* th : {kTruth, away}) {
    double v = 0.0;
    ASSERT_TRUE(cost.Evaluate(th, &v));
    const double reference = StackedKalmanCost(*data, th);
    // Rounding only: the two orders of operations differ, the numbers are
    // O(1e3); 1e-9 relative is some 1e6 units of rounding.
    EXPECT_NEAR(v, reference, 1e-9 * std::abs(reference));
  }
}

TEST(MultiMeasurement, AnAbsentChannelLeavesTheSingleModelCostBitForBit) {
  const auto data = Simulate(400, 2);
  SingleToy single;
  single.data = data;
  ChannelToy channels = MakeChannelToy(data);
  channels.b_never = true;
  const PredictionErrorCost<SingleToy> a(std::make_shared<SingleToy>(single));
  const PredictionErrorCost<ChannelToy> b(std::make_shared<ChannelToy>(channels));
  double va = 0.0, vb = 0.0;
  ASSERT_TRUE(a.Evaluate(kTruth, &va));
  ASSERT_TRUE(b.Evaluate(kTruth, &vb));
  EXPECT_EQ(va, vb);
  // And with sensor B, the cost differs (it is not ignored).
  const PredictionErrorCost<ChannelToy> c(std::make_shared<ChannelToy>(MakeChannelToy(data)));
  double vc = 0.0;
  ASSERT_TRUE(c.Evaluate(kTruth, &vc));
  EXPECT_NE(vc, va);
}

// Records (k, channel, dimension) of every innovation.
struct RecordingSink {
  std::vector<std::tuple<int, int, int>> seen;
  template <typename T, int M>
  void operator()(int k, int j, const Innovation<T, M>&) {
    seen.emplace_back(k, j, M);
  }
  template <typename T, int M>
  void Auxiliary(int, const Innovation<T, M>&) {}
};

TEST(MultiMeasurement, SinksSeeEachChannelWhereItIsAvailableInOrder) {
  const auto data = Simulate(300, 3);
  const PredictionErrorCost<ChannelToy> cost(std::make_shared<ChannelToy>(MakeChannelToy(data)));
  RecordingSink sink;
  double v;
  ASSERT_TRUE(cost.Evaluate(kTruth, &v, sink));
  std::vector<std::tuple<int, int, int>> expected;
  for (int k = 0; k < 300; ++k) {
    expected.emplace_back(k, 0, 2);
    if (BAvailable(*data, k)) expected.emplace_back(k, 1, 1);
  }
  EXPECT_EQ(sink.seen, expected);
}

TEST(MultiMeasurement, GradientMatchesCentralDifferences) {
  const auto data = Simulate(500, 4);
  auto cost = std::make_shared<PredictionErrorCost<ChannelToy>>(
      std::make_shared<ChannelToy>(MakeChannelToy(data)));
  ParameterLayout layout;
  const double away[kParams] = {0.97, 0.25, 0.27, std::log(0.06), std::log(0.09), std::log(0.03)};
  layout.Add("theta", kParams, 1, Eigen::Map<const Eigen::VectorXd>(away, kParams), "", "", true);
  const AutoDiffObjective<PredictionErrorCost<ChannelToy>> objective(cost, layout);
  const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(away, kParams);
  double v;
  Eigen::VectorXd g;
  ASSERT_TRUE(objective.Evaluate(x, &v, &g, nullptr));
  for (int i = 0; i < kParams; ++i) {
    // h = 1e-5: truncation O(h^2 V''') ~ 1e-7, rounding O(eps V / h) ~ 1e-8
    // against gradients of O(10-1000).
    const double h = 1e-5;
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    double vp, vm;
    ASSERT_TRUE(cost->Evaluate(xp.data(), &vp));
    ASSERT_TRUE(cost->Evaluate(xm.data(), &vm));
    const double fd = (vp - vm) / (2 * h);
    EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "parameter " << i;
  }
}

TEST(MultiMeasurement, NisPerChannelIsChiSquareAtTheTruth) {
  // A linear Gaussian model filtered at its true parameters: each channel's
  // NIS is chi-square with its own dimension. Mean of n such values: m with
  // s.d. sqrt(2 m / n); 4 s.d. bounds.
  const auto data = Simulate(6000, 5);
  const PredictionErrorCost<ChannelToy> cost(std::make_shared<ChannelToy>(MakeChannelToy(data)));
  NisSink<2> nis_a(0);
  NisSink<1> nis_b(1);
  double v;
  ASSERT_TRUE(cost.Evaluate(kTruth, &v, nis_a));
  ASSERT_TRUE(cost.Evaluate(kTruth, &v, nis_b));
  const Diagnostics a = nis_a.Summary(), b = nis_b.Summary();
  EXPECT_EQ(a.samples, 6000);
  long expected_b = 0;
  for (int k = 0; k < 6000; ++k) expected_b += BAvailable(*data, k);
  EXPECT_EQ(b.samples, expected_b);
  EXPECT_EQ(a.measurement_dim, 2);
  EXPECT_EQ(b.measurement_dim, 1);
  EXPECT_NEAR(a.mean_nis, 2.0, 4.0 * std::sqrt(4.0 / a.samples));
  EXPECT_NEAR(b.mean_nis, 1.0, 4.0 * std::sqrt(2.0 / b.samples));
  EXPECT_LT(a.max_autocorrelation, 5.0 * a.autocorrelation_bound / 3.0);
  EXPECT_LT(b.max_autocorrelation, 5.0 * b.autocorrelation_bound / 3.0);
  // A wrong sensor B model (c = 0 instead of 0.3) shows in B's NIS.
  double wrong[kParams];
  std::copy(kTruth, kTruth + kParams, wrong);
  wrong[2] = 0.0;
  NisSink<2> wrong_a(0);
  NisSink<1> wrong_b(1);
  ASSERT_TRUE(cost.Evaluate(wrong, &v, wrong_a));
  ASSERT_TRUE(cost.Evaluate(wrong, &v, wrong_b));
  EXPECT_GT(wrong_b.Summary().mean_nis, 1.0 + 10.0 * std::sqrt(2.0 / b.samples));
}

// The shared problem base over the two-channel definition: both objectives
// agree, the diagnostics are channel 0's, the report lists every block.
TEST(MultiMeasurement, PredictionErrorProblemServesAnyDefinition) {
  const auto data = Simulate(2000, 6);
  ParameterLayout layout;
  layout.Add("sensor_a", 2, 1, Eigen::Vector2d(kTruth[0], kTruth[1]), "", "", true);
  layout.Add("sensor_b", 1, 1, Eigen::VectorXd::Constant(1, kTruth[2]), "", "", true);
  layout.Add("noise", 3, 1, Eigen::Vector3d(kTruth[3], kTruth[4], kTruth[5]), "", "", false);
  const PredictionErrorProblem<ChannelToy> problem(
      std::make_shared<ChannelToy>(MakeChannelToy(data)), layout);
  const Eigen::VectorXd x = layout.FreeValues() + Eigen::Vector3d(0.01, -0.02, 0.03);
  double va, vn;
  Eigen::VectorXd ga, gn;
  ASSERT_TRUE(problem.MakeObjective(DerivativeMethod::kAutoDiff)->Evaluate(x, &va, &ga, nullptr));
  ASSERT_TRUE(problem.MakeObjective(DerivativeMethod::kNumeric)->Evaluate(x, &vn, &gn, nullptr));
  EXPECT_EQ(va, vn);
  // Central differences against the exact gradient: 1e-4 relative (the
  // numeric objective's own step error).
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(gn[i], ga[i], 1e-4 * std::max(1.0, std::abs(ga[i])));
  const Diagnostics d = problem.Diagnose(layout.values());
  EXPECT_EQ(d.measurement_dim, 2);
  EXPECT_EQ(d.samples, 2000);
  const std::vector<NamedValue> report = problem.Report(layout.values());
  ASSERT_EQ(report.size(), 3u);
  EXPECT_EQ(report[2].name, "noise");
  EXPECT_EQ(report[2].values, Eigen::Vector3d(kTruth[3], kTruth[4], kTruth[5]));
}

TEST(Availability, NanIsMissingAndHeldRepeatsOnlyWhenAsked) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Eigen::Vector3d> column = {
      {1, 2, 3}, {1, 2, 3}, {1, 2, nan}, {1, 2, 3}, {1, 2, 3.5}, {1, 2, 3.5}, {1, 2, 3}};
  EXPECT_EQ(FreshSamples(column), (std::vector<char>{1, 1, 0, 1, 1, 1, 1}));
  AvailabilityOptions held;
  held.repeats_are_held = true;
  // A repeat counts against the last fresh sample, across a gap.
  EXPECT_EQ(FreshSamples(column, held), (std::vector<char>{1, 0, 0, 0, 1, 0, 1}));
}

}  // namespace
}  // namespace pemcal
