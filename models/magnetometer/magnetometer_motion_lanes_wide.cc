// The dual-number passes of the magnetometer cost with body-motion states
// (magnetometer_motion_filter.h) at lane widths 24 and 36, run only where the
// AVX2 twins are (framework/simd.h).
#include "models/magnetometer/magnetometer_motion_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagMotionCost, 24, )
PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagMotionCost, 36, )
