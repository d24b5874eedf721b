#include "apps/pemcal/exit_status.h"

#include "apps/pemcal/commands.h"

namespace pemcal {

int CalibrationExitStatus(TerminationType termination,
                          bool identifiable,
                          bool poor_fit,
                          bool poor_fit_accepted) {
  switch (termination) {
    case TerminationType::kConverged:
      if (poor_fit && !poor_fit_accepted) return kExitPoorFit;
      return identifiable ? 0 : kExitNotIdentifiable;
    case TerminationType::kMaxIterations:
      return kExitMaxIterations;
    case TerminationType::kStalled:
      return kExitStalled;
    case TerminationType::kNumericalFailure:
    case TerminationType::kInvalidOptions:
      break;
  }
  return kExitNumericalFailure;
}

int CalibrationExitStatus(const CalibrationOutcome& out) {
  return CalibrationExitStatus(out.summary.termination,
                               out.identifiability.identifiable,
                               out.model_fit.poor,
                               out.poor_fit_accepted);
}

std::string PoorFitText(bool converged,
                        bool accepted,
                        const std::string& reason,
                        const std::string& to_try) {
  if (converged && !accepted) {
    return "the fit is poor (exit status 7): the model does not describe this log: " + reason +
           ". To try: " + to_try +
           ". To accept the estimate as it is: output.accept_poor_fit: true or "
           "--accept-poor-fit.\n";
  }
  return std::string("warning: the model does not describe this log well") +
         (accepted ? " (accepted: output.accept_poor_fit or --accept-poor-fit)" : "") + ": " +
         reason + ".\n  The estimate is the model's best fit, but it and its standard errors " +
         "may be off. To try: " + to_try + ".\n";
}

}  // namespace pemcal
