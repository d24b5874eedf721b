// The dual-number passes of the accgyro cost at lane width 24
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES), run only where the
// AVX2 twins are (framework/simd.h): a translation unit of its own, so that it
// compiles beside the other widths.
#include "models/accgyro/accgyro_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroCost, 24, )
