#include "optimizers/register_optimizers.h"

#include <memory>

#include "optimizers/gauss_newton.h"

namespace pemcal {

void RegisterBuiltinOptimizers(OptimizerRegistry* registry) {
  registry->Add("gauss_newton",
                "Fisher-scoring Gauss-Newton with Armijo/Wolfe line search and Levenberg damping",
                [](const ConfigNode& section) {
                  return std::make_unique<GaussNewtonOptimizer>(
                      GaussNewtonOptions::FromConfig(section));
                });
}

}  // namespace pemcal
