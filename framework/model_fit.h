// The misfit gate: does the fitted model describe the recording? Read from
// the filter's innovations at the estimate (Diagnostics, model_plugin.h).
//
// Each measurement model (channel) is assessed on its own innovations.
// A correct model gives a mean NIS near the measurement dimension m and
// whitened innovations that are white. Real sensors never quite are: their
// noise is coloured and quantised, and a hand moves the sensor a little
// while it "rests", so the gate is set well away from the ideal, at values
// measured on the bundled real logs and simulated misspecified logs
// (docs/model.md, "Does the model describe the log?"):
//   poor when the mean NIS exceeds kMisfitNisFactor * m, or when any
//   component of the whitened innovations keeps an autocorrelation above
//   kMisfitAutocorrelation at some lag between 10 and 100 ms (WhitenessLags:
//   lags 1..10 at 100 Hz). Lags in time, not samples: a hand-held log's
//   misfit is correlated over tens of milliseconds, so a fixed 1..10 samples
//   spans only 3.5-35 ms at 285 Hz and flagged BROAD's slow, well-fitted
//   trial 01 (mean NIS 3.03) as poor.
// A poor fit of a converged calibration makes `pemcal calibrate` exit 7
// (apps/pemcal/exit_status.h) unless accepted (output.accept_poor_fit);
// the result is written all the same, with diagnostics.model_fit, and
// stderr says why and what to try.
#ifndef PEMCAL_FRAMEWORK_MODEL_FIT_H_
#define PEMCAL_FRAMEWORK_MODEL_FIT_H_

#include <string>
#include <vector>

#include "framework/model_plugin.h"

namespace pemcal {

inline constexpr double kMisfitNisFactor = 3.0;
inline constexpr double kMisfitAutocorrelation = 0.5;
/// The lag window of the whiteness figure, in seconds.
inline constexpr double kWhitenessLagMinS = 0.01;
inline constexpr double kWhitenessLagMaxS = 0.1;

/// The lags (in samples) of a log sampled every `period` seconds that span
/// kWhitenessLagMinS..kWhitenessLagMaxS: from round(0.01 / period) (at
/// least 1) to round(0.1 / period) (at least that) in steps of
/// max(1, (max - min) / 9), so that about ten lags are computed at any rate
/// (each is a pass over the innovations); 1..10 in steps of 1 at 100 Hz and
/// when the period is unknown (<= 0).
struct LagWindow {
  int min_lag = 1, max_lag = 10, step = 1;
};
LagWindow WhitenessLags(double period);

struct ModelFit {
  bool poor = false;
  std::string reason;  ///< empty when not poor
};

ModelFit AssessModelFit(const Diagnostics& d);
/// Every measurement model's (channel 0 first): poor when any is; with more
/// than one, each reason is prefixed by its channel's name.
ModelFit AssessModelFit(const std::vector<Diagnostics>& channels);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_MODEL_FIT_H_
