#include "framework/ekf.h"

#include "framework/config.h"

namespace pemcal {

EkfOptions ParseEkfOptions(const ConfigNode& ekf) {
  EkfOptions o;
  o.covariance_update =
      ekf.GetChoice("covariance_update", "symmetrized", {"symmetrized", "joseph"}) == "joseph"
          ? CovarianceUpdate::kJoseph
          : CovarianceUpdate::kSymmetrized;
  o.rest_batching = ekf.GetBool("rest_batching", o.rest_batching);
  o.rest_batching_prefix = ekf.GetInt("rest_batching_prefix", o.rest_batching_prefix, 1, 1000000);
  return o;
}

}  // namespace pemcal
