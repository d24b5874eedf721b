// The entry of libpemcal_nlopt.so (optimizers/backend_module.h).
#include <memory>

#include "optimizers/backend_module.h"
#include "optimizers/nlopt_optimizer.h"

namespace {
std::unique_ptr<pemcal::Optimizer> MakeNlopt(const pemcal::ConfigNode& section) {
  return std::make_unique<pemcal::NloptOptimizer>(pemcal::NloptOptions::FromConfig(section));
}
}  // namespace

PEMCAL_BACKEND_EXPORT const pemcal::BackendEntry* pemcal_backend_nlopt() noexcept {
  static const pemcal::BackendEntry entry{pemcal::kBackendAbiVersion, &MakeNlopt};
  return &entry;
}
