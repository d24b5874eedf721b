// The dual-number passes of the accgyro cost with body-motion states
// (accgyro_motion_filter.h) at lane widths 24 and 36, run only where the AVX2
// twins are (framework/simd.h).
#include "models/accgyro/accgyro_motion_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroMotionCost, 24, )
PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroMotionCost, 36, )
