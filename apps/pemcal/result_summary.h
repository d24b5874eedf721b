// What a calibration found, in words and numbers, from its result file (the
// YAML as written, re-read): the short text `pemcal calibrate` ends with on
// stderr, and the data of the report's headline box (report_headline.cc).
// Both come from here so that the terminal and the report say the same.
//
// The summary holds:
//   - the calibrated blocks: every block of `parameters` that has standard
//     errors (or, when the fit gave none, every free block of
//     reproduce.free_blocks), then the biases and gains the fit held (shown
//     as held), with its values, standard errors and the unit
//     of the result's `units:` section ("" when the result has none: an
//     older file; never guessed);
//   - the verdicts: status, identifiability, model fit (with the gate's
//     rule, framework/model_fit.h) and the rest-norm RMS raw -> calibrated
//     (diagnostics.rest_norm, models/imu/rest_norm.h);
//   - the next commands with the actual paths, and what to change first
//     when the fit is not to be relied on (the result's advice keys).
// Reading never throws on a missing key: what is absent is left out.
#ifndef PEMCAL_APPS_PEMCAL_RESULT_SUMMARY_H_
#define PEMCAL_APPS_PEMCAL_RESULT_SUMMARY_H_

#include <string>
#include <vector>

#include "framework/config.h"

namespace pemcal {

struct SummaryBlock {
  std::string name;  ///< dotted, as in `parameters` ("accelerometer.bias")
  int rows = 1, cols = 1;
  std::vector<double> values;  ///< row-major
  std::vector<double> errors;  ///< row-major Fisher standard errors; empty: none
  std::string unit;            ///< as in `units:` ("1": dimensionless); "": not given
  /// Digits after the point both are shown with: two significant digits of
  /// the smallest positive standard error; -1: none (6 significant digits).
  int decimals = -1;
  /// Held at its start (no standard error): a bias or gain `apply` uses
  /// that the fit did not estimate, e.g. the gyroscope bias at its rest mean.
  bool held = false;
};

struct SummaryVerdict {
  std::string label;  ///< "status", "identifiable", "model fit", "rest norm"
  std::string text;
  bool ok = true;  ///< false: a reason not to rely on the estimate as it is
};

struct ResultSummary {
  std::vector<SummaryBlock> blocks;
  std::vector<SummaryVerdict> verdicts;
  /// Shell commands to run next, with the result's and the log's paths.
  std::vector<std::string> commands;
  /// What to record or change first (empty when every verdict is ok).
  std::vector<std::string> improve;
  int rests = 0;  ///< of the rest-norm figures; 0: not in the result
  double rest_norm_raw = 0.0, rest_norm_calibrated = 0.0;  ///< m/s^2
};

/// `result_path`: where the result is (for the commands); `report_path`:
/// the report written with it ("" when none was: the commands then include
/// `pemcal report`).
ResultSummary SummarizeResult(const ConfigNode& result,
                              const std::string& result_path,
                              const std::string& report_path);

/// The terminal text (under 25 lines for the bundled models' blocks).
std::string SummaryText(const ResultSummary& summary);

/// One row of a block, "[1.00361, 0.00123, -0.00456]" (a scalar without
/// brackets); errors: the standard errors' row instead of the values'.
std::string BlockRowText(const SummaryBlock& block, int row, bool errors);

/// The unit for people: "" when not given, "dimensionless" for "1".
std::string UnitText(const std::string& unit);

/// The model-fit verdict's explanation: the figures the gate reads, its
/// thresholds (framework/model_fit.h) and, with `with_bound`, the whiteness
/// bound of a white sequence and why the gate is not set there.
std::string ModelFitExplanation(const ConfigNode& result, bool with_bound);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_RESULT_SUMMARY_H_
