#include "framework/model_fit.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pemcal {

LagWindow WhitenessLags(double period) {
  LagWindow w;
  if (!(period > 0.0) || !std::isfinite(period)) return w;
  // Clamped so that a nonsense period (a log of 1 ns steps) stays an int.
  const double lo = std::clamp(std::round(kWhitenessLagMinS / period), 1.0, 1e6);
  const double hi = std::clamp(std::round(kWhitenessLagMaxS / period), lo, 1e7);
  w.min_lag = static_cast<int>(lo);
  w.max_lag = static_cast<int>(hi);
  w.step = std::max(1, (w.max_lag - w.min_lag) / 9);
  return w;
}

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
       << " at a lag of " << d.min_lag << "-" << d.max_lag << " samples, "
       << 1000.0 * kWhitenessLagMinS << "-" << 1000.0 * kWhitenessLagMaxS << " ms; above "
       << kMisfitAutocorrelation << " counts as poor)";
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
