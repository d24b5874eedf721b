// The dual-number passes of the accgyro cost at lane widths 16 and 24
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES): one translation
// unit per pair of widths, so that they compile in parallel.
#include "models/accgyro/accgyro_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroCost, 16, )
PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroCost, 24, )
