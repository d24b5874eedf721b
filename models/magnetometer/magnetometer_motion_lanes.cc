// The dual-number passes of the magnetometer cost with body-motion states
// (magnetometer_motion_filter.h) at lane widths 6, 12 and 16
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES), beside the class
// instantiation in magnetometer_motion.cc.
#include "models/magnetometer/magnetometer_motion_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagMotionCost, 6, )
PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagMotionCost, 12, )
PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagMotionCost, 16, )
