// Held runs (framework/held_runs.h): samples over which the state is held,
// entered through their mean and scatter. For a linear-Gaussian model the
// batched likelihood is the sequential one as a function of the parameters
// (a factorisation of the same density), so the cost and its gradient agree
// to rounding; the Fisher information agrees exactly for a parameter that
// moves only the mean (the gains do not depend on it) and in expectation for
// the others. A counting sink shows that the runs really were batched.
#include "framework/held_runs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/config.h"
#include "framework/error.h"
#include "framework/numeric_diff_objective.h"
#include "framework/prediction_error_cost.h"
#include "tests/framework/constant_velocity_toy.h"

namespace pemcal {
namespace {

using testing::CvProcess;

// theta = (g, b, log r_p, log r_v): y = (g p + b, v) + e, e ~ N(0, diag(r_p^2, r_v^2)).
constexpr int kParams = 4;
constexpr double kDt = 0.01;
const double kTruth[kParams] = {1.05, 0.2, std::log(0.05), std::log(0.1)};

// x = (p, v), constant velocity held at dt = 0 (tests/framework/constant_velocity_toy.h).
template <typename T>
using Sensor = testing::PositionVelocitySensor<T>;

template <typename T>
struct ToySystem {
  CvProcess<T> process;
  Sensor<T> measurement;
  Mat<T, 2, 2> R;
};

struct ToyData {
  std::vector<Eigen::Vector2d> y;
  std::vector<char> held;  ///< held[k]: the step k -> k+1 holds the state
};

// Moving stretches of 50 samples between held runs of `run` samples.
ToyData Simulate(int runs, int run, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  ToyData d;
  Eigen::Vector2d x(0.3, 0.0);
  auto measure = [&] {
    d.y.emplace_back(kTruth[0] * x[0] + kTruth[1] + std::exp(kTruth[2]) * n01(rng),
                     x[1] + std::exp(kTruth[3]) * n01(rng));
  };
  for (int r = 0; r < runs; ++r) {
    for (int i = 0; i < 50; ++i) {  // moving, ending at rest (v = 0)
      measure();
      d.held.push_back(0);
      x[1] = (i < 25 ? 0.4 : -0.4) * (r % 2 ? -1.0 : 1.0);
      x[0] += x[1] * kDt;
    }
    x[1] = 0.0;
    for (int i = 0; i < run; ++i) {
      measure();
      d.held.push_back(i + 1 < run ? 1 : 0);
    }
  }
  return d;
}

struct ToyDefinition {
  std::shared_ptr<const ToyData> data;
  EkfOptions ekf;
  int NumParameters() const { return kParams; }
  int NumParts() const { return 1; }
  SampleRange Part(int) const { return {0, static_cast<int>(data->y.size())}; }
  const EkfOptions& ekf_options() const { return ekf; }
  Vec<double, 1> Input(int) const { return Vec<double, 1>::Zero(); }
  double Period(int k) const { return data->held[k] ? 0.0 : kDt; }
  Eigen::Vector2d Measurement(int k) const { return data->y[k]; }
  int HeldRunEnd(int k) const {
    int e = k + 1;
    while (e < static_cast<int>(data->y.size()) && data->held[e - 1]) ++e;
    return e;
  }
  template <typename T>
  ToySystem<T> MakeSystem(const T* theta) const {
    using std::exp;
    ToySystem<T> s;
    s.measurement = {theta[0], theta[1]};
    s.R << exp(T(2) * theta[2]), T(0), T(0), exp(T(2) * theta[3]);
    return s;
  }
  template <typename T>
  bool InitialState(int, const ToySystem<T>&, Vec<T, 2>* x0, Mat<T, 2, 2>* P0) const {
    x0->setZero();
    *P0 = Mat<T, 2, 2>::Identity();
    return true;
  }
  template <typename T>
  Mat<T, 2, 2> MeasurementNoise(const ToySystem<T>& s, int) const {
    return s.R;
  }
  template <typename T, class Sink>
  bool AuxiliaryCost(const ToySystem<T>&, T*, Sink&) const {
    return true;
  }
};
using ToyCost = PredictionErrorCost<ToyDefinition>;

std::shared_ptr<ToyCost> MakeCost(std::shared_ptr<const ToyData> data,
                                  bool batched,
                                  int prefix = 8) {
  auto def = std::make_shared<ToyDefinition>();
  def->data = std::move(data);
  def->ekf.rest_batching = batched;
  def->ekf.rest_batching_prefix = prefix;
  return std::make_shared<ToyCost>(def);
}

// Counts what a (cost-only) pass hands to its sink.
struct CountingSink {
  int innovations = 0, batches = 0, batched_samples = 0;
  template <typename T, int M>
  void operator()(int, const Innovation<T, M>&) {
    ++innovations;
  }
  template <typename T, int M>
  void Auxiliary(int, const Innovation<T, M>&) {}
  template <typename T, int M>
  void HeldScatter(int, int count, const Innovation<T, M>& noise) {
    ++batches;
    batched_samples += count + 1;
    EXPECT_EQ(noise.e.squaredNorm(), 0.0);
  }
};

Eigen::VectorXd Truth() { return Eigen::Map<const Eigen::VectorXd>(kTruth, kParams); }

ParameterLayout AllFree() {
  ParameterLayout layout;
  layout.Add("theta", kParams, 1, Truth(), "", "", true);
  return layout;
}

TEST(HeldRuns, LinearModelBatchedCostAndGradientAreTheSequentialOnes) {
  // Runs of 150 samples (batched after the prefix of 8) and one of 9 (too
  // short for a batch of 2 after the prefix: updated one by one).
  ToyData d = Simulate(6, 150, 3);
  const ToyData tail = Simulate(1, 9, 4);
  d.y.insert(d.y.end(), tail.y.begin(), tail.y.end());
  d.held.insert(d.held.end(), tail.held.begin(), tail.held.end());
  auto data = std::make_shared<const ToyData>(d);
  const auto batched = MakeCost(data, true), sequential = MakeCost(data, false);

  CountingSink counted;
  double V_batched = 0.0, V_sequential = 0.0;
  ASSERT_TRUE(batched->Evaluate(Truth().data(), &V_batched, counted));
  EXPECT_EQ(counted.batches, 6);  // every long run, not the short one
  EXPECT_EQ(counted.batched_samples, 6 * (150 - 8));
  EXPECT_EQ(counted.innovations, static_cast<int>(d.y.size()) - 6 * (150 - 8) + 6);
  CountingSink every;
  ASSERT_TRUE(sequential->Evaluate(Truth().data(), &V_sequential, every));
  EXPECT_EQ(every.batches, 0);
  EXPECT_EQ(every.innovations, static_cast<int>(d.y.size()));

  // Rounding: the cost is a sum of about 10^3 terms of order 1 to 10 each,
  // formed in another order; 1e-10 relative is far above the rounding and far
  // below any missing term (the (m/2) log n alone is 5 per run).
  EXPECT_NEAR(V_batched, V_sequential, 1e-10 * std::abs(V_sequential));

  // Away from the truth too, where the noise scale differs from the scatter.
  Eigen::VectorXd x = Truth();
  x += Eigen::Vector4d(0.1, -0.05, 0.3, -0.2);
  AutoDiffObjective<ToyCost> ad_batched(batched, AllFree()), ad_sequential(sequential, AllFree());
  double Vb, Vs;
  Eigen::VectorXd gb, gs;
  Eigen::MatrixXd Ib, Is;
  ASSERT_TRUE(ad_batched.Evaluate(x, &Vb, &gb, &Ib));
  ASSERT_TRUE(ad_sequential.Evaluate(x, &Vs, &gs, &Is));
  EXPECT_NEAR(Vb, Vs, 1e-10 * std::abs(Vs));
  for (int i = 0; i < kParams; ++i) {
    // Gradient entries of order 10^2 to 10^4; the same rounding argument.
    EXPECT_NEAR(gb[i], gs[i], 1e-8 * (1.0 + std::abs(gs[i]))) << "parameter " << i;
  }
  // b moves only the mean, so its Fisher information is the same number
  // either way (de/db does not depend on the data).
  EXPECT_NEAR(Ib(1, 1), Is(1, 1), 1e-9 * Is(1, 1));
  // The others agree in expectation; on one log, within a few per cent.
  for (int i = 0; i < kParams; ++i) {
    EXPECT_NEAR(Ib(i, i), Is(i, i), 0.05 * Is(i, i)) << "parameter " << i;
  }
}

TEST(HeldRuns, BatchedStateIsTheSequentialState) {
  // One held run at the end: the state after it, updated sample by sample
  // or as a batch, is the same (the linear update is a factorisation).
  const auto data = std::make_shared<const ToyData>(Simulate(1, 400, 11));
  const auto def = std::make_shared<ToyDefinition>();
  def->data = data;
  const ToySystem<double> s = def->MakeSystem(kTruth);
  ErrorStateEkf<CvProcess<double>> one_by_one(s.process, def->ekf), batch(s.process, def->ekf);
  one_by_one.Reset(Vec<double, 2>::Zero(), Mat<double, 2, 2>::Identity());
  batch.Reset(Vec<double, 2>::Zero(), Mat<double, 2, 2>::Identity());
  const int n = static_cast<int>(data->y.size());
  Innovation<double, 2> inn;
  for (int k = 0; k < n; ++k) {
    ASSERT_TRUE(one_by_one.Update(s.measurement, data->y[k], s.R, &inn));
    if (k < 50) {
      ASSERT_TRUE(batch.Update(s.measurement, data->y[k], s.R, &inn));
    }
    if (k + 1 < n) one_by_one.Predict(Vec<double, 1>::Zero(), def->Period(k));
    if (k < 50) batch.Predict(Vec<double, 1>::Zero(), def->Period(k));
  }
  const SampleMoments<2> m = MomentsOf<2>(50, n, [&](int k) { return data->y[k]; });
  ASSERT_EQ(m.count, 400);
  ASSERT_TRUE(batch.Update(s.measurement, m.mean, Mat<double, 2, 2>(s.R / m.count), &inn));
  EXPECT_LT((batch.state() - one_by_one.state()).norm(), 1e-12);
  EXPECT_LT((batch.covariance() - one_by_one.covariance()).norm(),
            1e-12 * one_by_one.covariance().norm());
}

TEST(HeldRuns, FiniteDifferenceFisherWeighsTheScatterByItsCount) {
  // The numeric objective records each run's deviation terms once with their
  // count as weight (RecordingSink); its Fisher information must match the
  // dual-number one of the same batched cost.
  const auto data = std::make_shared<const ToyData>(Simulate(4, 200, 5));
  const auto cost = MakeCost(data, true);
  AutoDiffObjective<ToyCost> ad(cost, AllFree());
  NumericDiffObjective<ToyCost> nd(cost, AllFree());
  Eigen::VectorXd x = Truth();
  double V;
  Eigen::VectorXd g;
  Eigen::MatrixXd I_ad, I_nd;
  ASSERT_TRUE(ad.Evaluate(x, &V, &g, &I_ad));
  ASSERT_TRUE(nd.Evaluate(x, &V, &g, &I_nd));
  // Forward differences with h = 1e-5 relative: errors of order 1e-5 of each
  // entry's scale; the scatter terms, if counted once instead of n - 1
  // times, would take the noise parameters' information down by 100x.
  for (int i = 0; i < kParams; ++i) {
    for (int j = 0; j < kParams; ++j) {
      EXPECT_NEAR(I_nd(i, j), I_ad(i, j), 1e-4 * std::sqrt(I_ad(i, i) * I_ad(j, j)))
          << i << "," << j;
    }
  }
}

TEST(HeldRuns, ScatterTermIsTheSumOfTheDeviationTerms) {
  // 1/2 tr(R^-1 C) + (n - 1)/2 log det R + (m/2) log n against the n
  // per-sample terms minus the mean's term, at a full (non-diagonal) R.
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Eigen::Vector3d> y(37);
  for (auto& v : y) v = Eigen::Vector3d(n01(rng), 2.0 + n01(rng), -1.0 + 0.5 * n01(rng));
  Eigen::Matrix3d R;
  R << 1.5, 0.3, -0.2, 0.3, 0.8, 0.1, -0.2, 0.1, 0.6;
  const Eigen::Vector3d mu(0.1, 1.9, -0.8);
  const SampleMoments<3> m = MomentsOf<3>(0, 37, [&](int k) { return y[k]; });
  double scatter = 0.0;
  Innovation<double, 3> noise;
  ASSERT_TRUE((AddScatterTerm<double, 3>(m, R, &scatter, &noise)));
  const Eigen::Matrix3d Ri = R.inverse();
  double per_sample = 0.0;
  for (const auto& v : y) {
    per_sample += 0.5 * ((v - mu).dot(Ri * (v - mu)) + std::log(R.determinant()));
  }
  const Eigen::Vector3d e = m.mean - mu;
  const double mean_term = 0.5 * (e.dot(37.0 * Ri * e) + std::log((R / 37.0).determinant()));
  EXPECT_NEAR(mean_term + scatter, per_sample, 1e-12 * std::abs(per_sample));
  EXPECT_NEAR(noise.log_det_S, std::log(R.determinant()), 1e-12);
}

TEST(HeldRuns, ConfigKeys) {
  const ConfigNode on =
      ConfigNode::LoadString("ekf: {rest_batching: false, rest_batching_prefix: 5}", "t.yaml");
  const EkfOptions o = ParseEkfOptions(on.Section("ekf"));
  EXPECT_FALSE(o.rest_batching);
  EXPECT_EQ(o.rest_batching_prefix, 5);
  EXPECT_TRUE(EkfOptions().rest_batching);
  for (const char* bad : {"ekf: {rest_batching: perhaps}", "ekf: {rest_batching_prefix: 0}"}) {
    const ConfigNode c = ConfigNode::LoadString(bad, "t.yaml");
    try {
      ParseEkfOptions(c.Section("ekf"));
      c.Finish();
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("ekf.rest_batching"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace pemcal
