// The dual-number passes of the accgyro cost at lane width 16
// (framework/autodiff_objective.h, PEMCAL_AUTODIFF_LANES): a translation
// unit of its own, so that it compiles beside the narrower widths.
#include "models/accgyro/accgyro_filter.h"

PEMCAL_AUTODIFF_LANES(pemcal::accgyro::AccGyroCost, 16, )
