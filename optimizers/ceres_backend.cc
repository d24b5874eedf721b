// The entry of libpemcal_ceres.so (optimizers/backend_module.h).
#include <memory>

#include "optimizers/backend_module.h"
#include "optimizers/ceres_optimizer.h"

namespace {
std::unique_ptr<pemcal::Optimizer> MakeCeres(const pemcal::ConfigNode& section) {
  return std::make_unique<pemcal::CeresOptimizer>(pemcal::CeresOptions::FromConfig(section));
}
}  // namespace

PEMCAL_BACKEND_EXPORT const pemcal::BackendEntry* pemcal_backend_ceres() noexcept {
  static const pemcal::BackendEntry entry{pemcal::kBackendAbiVersion, &MakeCeres};
  return &entry;
}
