// The dual-number passes of the magnetometer cost at lane widths 6, 12 and 16
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES), beside the class
// instantiation in magnetometer_plugin.cc.
#include "models/magnetometer/magnetometer_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagCost, 6, )
PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagCost, 12, )
PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagCost, 16, )
