#include "framework/ekf.h"

#include "framework/config.h"

namespace pemcal {

EkfOptions ParseEkfOptions(const ConfigNode& ekf) {
  EkfOptions o;
  o.covariance_update =
      ekf.GetChoice("covariance_update", "symmetrized", {"symmetrized", "joseph"}) == "joseph"
          ? CovarianceUpdate::kJoseph
          : CovarianceUpdate::kSymmetrized;
  return o;
}

}  // namespace pemcal
