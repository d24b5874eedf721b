#include "models/register_models.h"

#include "models/accgyro/accgyro_plugin.h"

namespace pemcal {

void RegisterBuiltinModels(ModelRegistry* registry) {
  accgyro::RegisterAccGyro(registry);
}

}  // namespace pemcal
