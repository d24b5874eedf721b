// The built-in model plugins. Adding a model: its folder under models/ and
// one line in register_models.cc.
#ifndef PEMCAL_MODELS_REGISTER_MODELS_H_
#define PEMCAL_MODELS_REGISTER_MODELS_H_

#include "framework/model_plugin.h"

namespace pemcal {

void RegisterBuiltinModels(ModelRegistry* registry);

}  // namespace pemcal

#endif  // PEMCAL_MODELS_REGISTER_MODELS_H_
