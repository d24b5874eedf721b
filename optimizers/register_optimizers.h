// The built-in optimizer backends, by YAML name.
#ifndef PEMCAL_OPTIMIZERS_REGISTER_OPTIMIZERS_H_
#define PEMCAL_OPTIMIZERS_REGISTER_OPTIMIZERS_H_

#include "optimizers/optimizer.h"

namespace pemcal {

void RegisterBuiltinOptimizers(OptimizerRegistry* registry);

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_REGISTER_OPTIMIZERS_H_
