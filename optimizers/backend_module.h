// Optimizer backends in shared objects of their own, loaded when chosen.
//
// The NLopt and Ceres backends (and the libraries they pull in: Ceres' chain
// is SuiteSparse, METIS, LAPACK, gfortran, glog, ...) live in
// libpemcal_nlopt.so and libpemcal_ceres.so, which the pemcal program does
// not link: `pemcal --help`, `pemcal list` and every Gauss-Newton run start
// without loading them. The registry entries "nlopt" and "ceres"
// (register_optimizers.cc) load their object on first use and call its
// factory; the object is kept loaded for the rest of the process.
//
// A backend object exports one C-linkage function per backend,
//   extern "C" const pemcal::BackendEntry* pemcal_backend_<name>() noexcept;
// that returns a static table. The factory is C++ and is called from C++
// (it may throw Error for a bad section, like any registry factory); the
// C-linkage function itself cannot throw.
//
// Where an object is looked for, in order: already loaded or on the dynamic
// linker's path (a program or test that links it; LD_LIBRARY_PATH); the
// folder of the running program (build/, where build/pemcal is); that
// folder's ../lib/pemcal; the build folder the library was compiled for.
#ifndef PEMCAL_OPTIMIZERS_BACKEND_MODULE_H_
#define PEMCAL_OPTIMIZERS_BACKEND_MODULE_H_

#include <memory>
#include <string>

#include "optimizers/optimizer.h"

namespace pemcal {

/// Bumped whenever BackendEntry or the Optimizer interface changes, so that a
/// stale object is refused with a message instead of misbehaving.
inline constexpr int kBackendAbiVersion = 1;

struct BackendEntry {
  int abi_version;
  std::unique_ptr<Optimizer> (*make)(const ConfigNode& section);
};

/// The backend `name` ("nlopt", "ceres") made from its YAML section; loads
/// libpemcal_<name>.so on first use. Throws Error naming the object, the
/// places searched and the loader's message when it cannot be loaded.
std::unique_ptr<Optimizer> MakeLoadedBackend(const std::string& name, const ConfigNode& section);

}  // namespace pemcal

#if defined(__GNUC__) || defined(__clang__)
#define PEMCAL_BACKEND_EXPORT extern "C" __attribute__((visibility("default")))
#else
#define PEMCAL_BACKEND_EXPORT extern "C"
#endif

#endif  // PEMCAL_OPTIMIZERS_BACKEND_MODULE_H_
