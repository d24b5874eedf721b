// Name -> factory maps, so that YAML names pick the model and the optimizer.
// Registration is explicit (RegisterBuiltinModels / RegisterBuiltinOptimizers,
// called by the application and the tests): no static initialisers, which a
// static library's linker would drop, and the list of plugins stays visible.
#ifndef PEMCAL_FRAMEWORK_REGISTRY_H_
#define PEMCAL_FRAMEWORK_REGISTRY_H_

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "framework/error.h"

namespace pemcal {

template <class Product, class... Args>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Product>(Args...)>;

  /// kind: what the products are called in messages ("model", "optimizer").
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  void Add(const std::string& name, const std::string& description, Factory factory) {
    entries_[name] = Entry{description, std::move(factory)};
  }
  bool Has(const std::string& name) const { return entries_.count(name) > 0; }

  /// Throws Error "unknown <kind> 'x'; expected one of: a, b" for an unknown name.
  std::unique_ptr<Product> Create(const std::string& name, Args... args) const {
    auto it = entries_.find(name);
    if (it == entries_.end()) throw Error(UnknownMessage(name));
    return it->second.factory(std::forward<Args>(args)...);
  }

  std::string UnknownMessage(const std::string& name) const {
    std::string names;
    for (const auto& [n, e] : entries_) names += (names.empty() ? "" : ", ") + n;
    return "unknown " + kind_ + " '" + name + "'; expected one of: " + names;
  }

  std::vector<std::string> Names() const {
    std::vector<std::string> out;
    for (const auto& [n, e] : entries_) out.push_back(n);
    return out;
  }
  std::string Description(const std::string& name) const {
    auto it = entries_.find(name);
    return it == entries_.end() ? "" : it->second.description;
  }

 private:
  struct Entry {
    std::string description;
    Factory factory;
  };
  std::string kind_;
  std::map<std::string, Entry> entries_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_REGISTRY_H_
