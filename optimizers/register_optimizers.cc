#include "optimizers/register_optimizers.h"

#include <memory>

#include "optimizers/backend_module.h"
#include "optimizers/gauss_newton.h"

namespace pemcal {

// Gauss-Newton is part of the program; NLopt and Ceres are loaded from their
// own shared objects when chosen (optimizers/backend_module.h).
void RegisterBuiltinOptimizers(OptimizerRegistry* registry) {
  registry->Add(
      "gauss_newton",
      "Fisher-scoring Gauss-Newton with a trust region in standard-error units",
      [](const ConfigNode& section) {
        return std::make_unique<GaussNewtonOptimizer>(GaussNewtonOptions::FromConfig(section));
      });
  registry->Add("nlopt",
                "any NLopt algorithm by its NLopt name (algorithm: LD_LBFGS, LD_SLSQP, "
                "LN_BOBYQA, ...) on the exact cost and gradient",
                [](const ConfigNode& section) { return MakeLoadedBackend("nlopt", section); });
  registry->Add("ceres",
                "Ceres GradientProblemSolver (line_search_direction: LBFGS, BFGS, ...) on the "
                "exact cost and gradient",
                [](const ConfigNode& section) { return MakeLoadedBackend("ceres", section); });
}

}  // namespace pemcal
