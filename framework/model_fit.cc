#include "framework/model_fit.h"

#include <sstream>

namespace pemcal {

ModelFit AssessModelFit(const Diagnostics& d) {
  ModelFit fit;
  if (d.samples == 0 || d.measurement_dim == 0) return fit;
  std::ostringstream ss;
  ss.precision(3);
  if (d.mean_nis > kMisfitNisFactor * d.measurement_dim) {
    ss << "the mean NIS is " << d.mean_nis << ", " << d.mean_nis / d.measurement_dim
       << " times the " << d.measurement_dim << " a model that describes the log gives";
  }
  if (d.max_autocorrelation > kMisfitAutocorrelation) {
    if (!ss.str().empty()) ss << "; ";
    ss << "the whitened innovations are far from white (autocorrelation " << d.max_autocorrelation
       << " at a lag of 1-10 samples; above " << kMisfitAutocorrelation << " counts as poor)";
  }
  fit.reason = ss.str();
  fit.poor = !fit.reason.empty();
  return fit;
}

ModelFit AssessModelFit(const std::vector<Diagnostics>& channels) {
  if (channels.size() == 1) return AssessModelFit(channels.front());
  ModelFit fit;
  for (const Diagnostics& d : channels) {
    const ModelFit one = AssessModelFit(d);
    if (!one.poor) continue;
    fit.poor = true;
    fit.reason += (fit.reason.empty() ? "" : "; ") + d.channel + ": " + one.reason;
  }
  return fit;
}

}  // namespace pemcal
