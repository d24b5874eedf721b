// Backends loaded from their own shared objects (optimizers/backend_module.h).
// This test program does not link libpemcal_nlopt.so or libpemcal_ceres.so:
// the registry entries load them.
#include "optimizers/backend_module.h"

#include <gtest/gtest.h>

#include <string>

#include "framework/config.h"
#include "framework/error.h"
#include "optimizers/register_optimizers.h"

namespace pemcal {
namespace {

TEST(BackendModule, RegistryLoadsNloptAndCeresOnFirstUse) {
  OptimizerRegistry registry("optimizer");
  RegisterBuiltinOptimizers(&registry);
  const ConfigNode config = ConfigNode::LoadString(
      "nlopt: {name: nlopt, algorithm: LD_LBFGS}\nceres: {name: ceres}\n", "t.yaml");
  const auto nlopt = registry.Create("nlopt", config.Section("nlopt"));
  ASSERT_NE(nlopt, nullptr);
  EXPECT_EQ(nlopt->name(), "nlopt");
  const auto ceres = registry.Create("ceres", config.Section("ceres"));
  ASSERT_NE(ceres, nullptr);
  EXPECT_EQ(ceres->name(), "ceres");
  // The second use finds the loaded object.
  EXPECT_EQ(registry.Create("ceres", config.Section("ceres"))->name(), "ceres");
}

TEST(BackendModule, ABadSectionIsTheBackendsOwnError) {
  // The factory runs in the loaded object and throws through C++ frames only.
  OptimizerRegistry registry("optimizer");
  RegisterBuiltinOptimizers(&registry);
  const ConfigNode config =
      ConfigNode::LoadString("optimizer: {name: nlopt, algorithm: NO_SUCH}\n", "t.yaml");
  try {
    registry.Create("nlopt", config.Section("optimizer"));
    config.ThrowIfErrors();  // the options reader collects its problems first
    ADD_FAILURE() << "an unknown NLopt algorithm was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("NO_SUCH"), std::string::npos) << e.what();
  }
}

TEST(BackendModule, AMissingObjectNamesItAndWhereItWasLookedFor) {
  const ConfigNode config = ConfigNode::LoadString("{}", "t.yaml");
  try {
    MakeLoadedBackend("no_such_backend", config);
    ADD_FAILURE() << "a missing backend was loaded";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("libpemcal_no_such_backend.so"), std::string::npos) << what;
    EXPECT_NE(what.find("tried:"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace pemcal
