// Automatic model selection: which parameter blocks a recording supports.
//
// Forward selection by likelihood-ratio tests (docs/theory.md section 5.7).
// The base model (the plan's base blocks) is fitted first; then each
// candidate, in the plan's order, is added to the model kept so far and
// fitted again, started from the kept estimate. The candidate is kept when
//   - its fit converged,
//   - its Fisher information at the estimate is identifiable
//     (framework/identifiability.h), and
//   - 2 (V_kept - V_candidate) > max(chi^2_dof(level), dof ln n),
// with dof the number of free entries it adds (a gauge that fixes other
// entries counts against it) and n the measurement samples of the base
// model's filter (plan.bic; without it the threshold is the quantile).
// V is the negative log-likelihood; the models are nested, so under the
// kept model the statistic is chi^2_dof and the quantile alone keeps a
// useless block with probability 1 - level (0.1 % at 0.999), at any n.
// Why the BIC penalty too: the statistic of the lever arm is somewhat
// anti-conservative (its slope errors are correlated, RMS z-score 1.19), so
// at 0.999 a spurious lever arm was kept in 1 of 100 clean poster-protocol
// logs and cost that run's b_a 13 % (the study's b_a RMSE 1.13x the plain
// model's); dof ln n (22.9 for 3 dof at 2,100 samples, against 16.3) keeps
// none, and keeps the 0.1 m lever arm in 100 of 100
// (tests/models/model_selection_study_test.cc). The penalty grows with the
// log, so a block must explain more of a longer one; real effects are far
// above it (docs/model.md, "Which blocks the recording supports").
// A candidate rejected early is not tried again after later ones are kept:
// the plan's order says what is tried first.
//
// Screening: each candidate is first evaluated once at its start (the kept
// estimate, the new block at its null value). When the data cannot determine
// it there, or the Gauss-Newton prediction of its statistic is below a
// quarter of the quantile, it is rejected without a fit: on a clean
// recording most candidates cost one pass instead of a minimisation.
//
// The statistic compares likelihoods at the same data weights: the robust
// losses and a calibrated motion mask refreeze weights per fit, so a plugin
// should not offer selection with them.
#ifndef PEMCAL_OPTIMIZERS_MODEL_SELECTION_H_
#define PEMCAL_OPTIMIZERS_MODEL_SELECTION_H_

#include <Eigen/Core>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "framework/model_plugin.h"
#include "optimizers/optimizer.h"

namespace pemcal {

struct SelectionStep {
  std::string candidate;
  std::vector<std::string> blocks;
  int dof = 0;                 ///< free entries added
  double cost = 0.0;           ///< V of the candidate's fit (NaN when it failed)
  double statistic = 0.0;      ///< 2 (V_kept - V_candidate)
  double chi2_quantile = 0.0;  ///< chi^2_dof(level)
  double bic_penalty = 0.0;    ///< dof ln n (0 without plan.bic)
  double threshold = 0.0;      ///< the larger of the two: kept above it
  bool converged = false;
  bool identifiable = false;
  bool kept = false;
  /// Decided at the start, without a fit (statistic: the predicted one).
  bool screened = false;
  std::string reason;  ///< why it was kept or not, one phrase
  int iterations = 0;
  std::vector<double> costs;  ///< Summary::CostHistory of its fit (empty when screened)
};

struct SelectionResult {
  std::vector<std::string> free;  ///< the selected model's blocks
  Eigen::VectorXd theta;          ///< full theta of its estimate (in its problem's layout)
  /// The selected model's problem and its estimate (free entries): the
  /// calibration continues from there.
  std::unique_ptr<CalibrationProblem> problem;
  Eigen::VectorXd x;
  double base_cost = 0.0;
  long samples = 0;                ///< n of the BIC penalty (0 without it)
  std::vector<double> base_costs;  ///< Summary::CostHistory of the base fit
  bool base_converged = false;
  std::vector<SelectionStep> steps;
  double wall_time_s = 0.0;
};

/// A problem with exactly these blocks free, started at the given full theta
/// of a related fit (nullptr: the configuration's own start), and its start
/// (full theta) in *start.
using SelectionProblemFactory = std::function<std::unique_ptr<CalibrationProblem>(
    const std::vector<std::string>& free, const Eigen::VectorXd* from, Eigen::VectorXd* start)>;

/// Runs the plan. `base_start`, when given, replaces the base problem's own
/// start (free entries; e.g. a warm start on the log's head). Throws Error
/// only through the factory; a base fit that does not converge ends the
/// selection with the base model (the caller's own fit reports it).
SelectionResult SelectModel(const SelectionPlan& plan,
                            const SelectionProblemFactory& factory,
                            Optimizer& optimizer,
                            DerivativeMethod derivatives,
                            int threads,
                            const Eigen::VectorXd* base_start,
                            std::ostream* log);

/// The table of a selection as printed on stderr.
std::string SelectionTable(const SelectionResult& result, double level);

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_MODEL_SELECTION_H_
