// The misfit gate's whiteness window: lags spanning 10-100 ms at any
// sampling rate (framework/model_fit.h WhitenessLags), and NisSink's
// autocorrelation over exactly the lags it is given (framework/nis_sink.h).
#include "framework/model_fit.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "framework/nis_sink.h"

namespace pemcal {
namespace {

TEST(WhitenessLags, SpanTenToOneHundredMillisecondsAtAnyRate) {
  auto check = [](double period, int lo, int hi, int step) {
    const LagWindow w = WhitenessLags(period);
    EXPECT_EQ(w.min_lag, lo) << period;
    EXPECT_EQ(w.max_lag, hi) << period;
    EXPECT_EQ(w.step, step) << period;
  };
  check(0.01, 1, 10, 1);         // 100 Hz: the lags of earlier versions
  check(1.0 / 102.4, 1, 10, 1);  // imucal's session
  check(1.0 / 285.7, 3, 29, 2);  // BROAD
  check(0.001, 10, 100, 10);     // 1 kHz: still ten lags
  check(0.05, 1, 2, 1);          // 20 Hz: at least one lag
  check(0.0, 1, 10, 1);          // unknown period
  check(-1.0, 1, 10, 1);
}

// Whitened innovations of an MA(q) sequence w_t = (e_t + e_{t-q}) / sqrt(2):
// autocorrelation 1/2 at lag q and 0 at every other lag.
Diagnostics MovingAverage(int q, int max_lag, int min_lag, int step) {
  NisSink<1> sink(0, max_lag, min_lag, step);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> e(20000 + q);
  for (double& v : e) v = normal(rng);
  for (int t = 0; t < 20000; ++t) {
    Innovation<double, 1> inn;
    inn.whitened[0] = (e[t + q] + e[t]) / std::sqrt(2.0);
    inn.mahalanobis2 = inn.whitened[0] * inn.whitened[0];
    sink(t, 0, inn);
  }
  return sink.Summary();
}

TEST(WhitenessLags, TheSinkSeesExactlyTheLagsOfItsWindow) {
  // 20,000 samples: an empirical autocorrelation has s.d. 0.007.
  const Diagnostics lag1 = MovingAverage(1, 10, 1, 1);
  EXPECT_NEAR(lag1.max_autocorrelation, 0.5, 0.03);
  EXPECT_EQ(lag1.min_lag, 1);
  // The same sequence through BROAD's window (lags 3, 5, ..., 29): white.
  const Diagnostics skipped = MovingAverage(1, 29, 3, 2);
  EXPECT_LT(skipped.max_autocorrelation, skipped.autocorrelation_bound);
  EXPECT_EQ(skipped.min_lag, 3);
  EXPECT_EQ(skipped.max_lag, 29);
  EXPECT_EQ(skipped.lag_step, 2);
  // Correlation at lag 5, inside that window, is found; at lag 4, between
  // its steps, it is not.
  EXPECT_NEAR(MovingAverage(5, 29, 3, 2).max_autocorrelation, 0.5, 0.03);
  EXPECT_LT(MovingAverage(4, 29, 3, 2).max_autocorrelation, 0.03);
}

}  // namespace
}  // namespace pemcal
