#include "models/register_models.h"

#include "models/accgyro/accgyro_plugin.h"
#include "models/magnetometer/magnetometer_plugin.h"

namespace pemcal {

void RegisterBuiltinModels(ModelRegistry* registry) {
  accgyro::RegisterAccGyro(registry);
  magnetometer::RegisterMagnetometer(registry);
}

}  // namespace pemcal
