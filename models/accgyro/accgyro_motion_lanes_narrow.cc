// The dual-number passes of the accgyro cost with body-motion states
// (accgyro_motion_filter.h) at lane widths 6, 12 and 16
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES).
#include "models/accgyro/accgyro_motion_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroMotionCost, 6, )
PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroMotionCost, 12, )
PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroMotionCost, 16, )
