// The dual-number passes of the magnetometer cost at lane widths 24 and 36
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES), run only where the
// AVX2 twins are (framework/simd.h): a translation unit of its own, so that it
// compiles beside the narrower widths.
#include "models/magnetometer/magnetometer_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagCost, 24, )
PEMCAL_AUTODIFF_LANES(pemcal::magnetometer::MagCost, 36, )
