// The exit statuses of `pemcal calibrate` (README, "Exit status") and the
// line of the terminal summary that explains status 7.
//
// Precedence, for a run that gave a result (2 and 6 are thrown as Error,
// before any result exists):
//   4 / 5: the optimizer stopped before converging; there is no verdict of
//      identifiability or standard errors to qualify, so these come first,
//      as before status 7 existed;
//   7: converged, but the misfit gate (framework/model_fit.h) calls the fit
//      poor and it was not accepted (output.accept_poor_fit, or
//      --accept-poor-fit). It takes precedence over 3 and 0: when the model
//      does not describe the recording, the identifiability verdict and the
//      standard errors of that model mean little;
//   3: converged, some direction is not identifiable;
//   0: converged and identifiable.
#ifndef PEMCAL_APPS_PEMCAL_EXIT_STATUS_H_
#define PEMCAL_APPS_PEMCAL_EXIT_STATUS_H_

#include <string>

#include "optimizers/optimizer.h"

namespace pemcal {

struct CalibrationOutcome;

inline constexpr int kExitNotIdentifiable = 3;   ///< converged; some direction is weak
inline constexpr int kExitMaxIterations = 4;     ///< result written, not converged
inline constexpr int kExitStalled = 5;           ///< result written, not converged
inline constexpr int kExitNumericalFailure = 6;  ///< no result written
/// Converged, but the misfit gate calls the fit poor; result written.
inline constexpr int kExitPoorFit = 7;
/// `pemcal check`: the stored calibration does not hold for the new log
/// (apps/pemcal/check.h).
inline constexpr int kExitCalibrationRejected = 8;

/// The status of a result, by the precedence above.
int CalibrationExitStatus(TerminationType termination,
                          bool identifiable,
                          bool poor_fit,
                          bool poor_fit_accepted);
/// The same for an outcome of Calibrate (commands.h).
int CalibrationExitStatus(const CalibrationOutcome& outcome);

/// What stderr says of a poor fit (nothing when the fit is good): one line
/// with the gate's reason, what to try and how to accept it when that
/// makes the status 7; a warning when the fit was accepted or did not
/// converge (the status is then not 7).
std::string PoorFitText(bool converged,
                        bool accepted,
                        const std::string& reason,
                        const std::string& to_try);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_EXIT_STATUS_H_
