#include "optimizers/backend_module.h"

#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <map>
#include <mutex>
#include <vector>

#include "framework/error.h"

#ifndef PEMCAL_BACKEND_BUILD_DIR
#define PEMCAL_BACKEND_BUILD_DIR ""
#endif

namespace pemcal {
namespace {

// The running program's folder ("" when /proc is not there).
std::string ProgramFolder() {
  std::vector<char> buffer(PATH_MAX + 1, '\0');
  const ssize_t n = readlink("/proc/self/exe", buffer.data(), PATH_MAX);
  if (n <= 0) return "";
  const std::string path(buffer.data(), static_cast<std::size_t>(n));
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

// The folder of the object this code was linked into: the program, or the
// Python module (python/), which is not the running program.
std::string ThisObjectFolder() {
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&ProgramFolder), &info) == 0 || !info.dli_fname) return "";
  const std::string path = info.dli_fname;
  const std::size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

const BackendEntry* Load(const std::string& name) {
  const std::string file = "libpemcal_" + name + ".so";
  const std::string symbol = "pemcal_backend_" + name;
  std::vector<std::string> candidates = {file};
  const std::string folder = ProgramFolder();
  if (!folder.empty()) {
    candidates.push_back(folder + "/" + file);
    candidates.push_back(folder + "/../lib/pemcal/" + file);
  }
  // An installed Python module: PREFIX/lib/python3/dist-packages/pemcal/.
  const std::string object = ThisObjectFolder();
  if (!object.empty() && object != folder) {
    candidates.push_back(object + "/../../../pemcal/" + file);
  }
  if (std::string(PEMCAL_BACKEND_BUILD_DIR) != "") {
    candidates.push_back(std::string(PEMCAL_BACKEND_BUILD_DIR) + "/" + file);
  }
  std::string tried;
  for (const std::string& c : candidates) {
    void* handle = dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      tried += "\n  " + c + ": " + (why ? why : "not loadable");
      continue;
    }
    using EntryFunction = const BackendEntry* (*)();
    void* address = dlsym(handle, symbol.c_str());
    if (!address) {
      tried += "\n  " + c + ": no symbol " + symbol;
      continue;
    }
    const BackendEntry* entry = reinterpret_cast<EntryFunction>(address)();
    if (!entry || entry->abi_version != kBackendAbiVersion || !entry->make) {
      tried += "\n  " + c + ": built for another version of pemcal (rebuild it)";
      continue;
    }
    return entry;  // the object stays loaded for the rest of the process
  }
  throw Error("optimizer '" + name + "': cannot load its backend " + file + "; tried:" + tried +
              "\n(build it with the project: cmake --build build)");
}

}  // namespace

std::unique_ptr<Optimizer> MakeLoadedBackend(const std::string& name, const ConfigNode& section) {
  static std::mutex mutex;
  static std::map<std::string, const BackendEntry*> loaded;
  const BackendEntry* entry = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = loaded.find(name);
    if (it == loaded.end()) it = loaded.emplace(name, Load(name)).first;
    entry = it->second;
  }
  return entry->make(section);
}

}  // namespace pemcal
