// A small ordered tree for writing result YAML files with yaml-cpp's
// emitter: keys keep their insertion order, matrices are written as lists of
// rows in flow style, and doubles keep 12 significant digits.
#ifndef PEMCAL_APPS_PEMCAL_RESULT_YAML_H_
#define PEMCAL_APPS_PEMCAL_RESULT_YAML_H_

#include <string>
#include <utility>
#include <vector>

#include "framework/model_plugin.h"

namespace pemcal {

class YamlTree {
 public:
  /// Sets a scalar or a shaped value at a dotted path ("a.b.c").
  void Set(const std::string& dotted, const NamedValue& value);
  void Set(const std::string& dotted, double value);
  void Set(const std::string& dotted, const std::string& value);
  void SetBool(const std::string& dotted, bool value);
  void SetStrings(const std::string& dotted, const std::vector<std::string>& values);
  /// Adds every value under `prefix` ("" for the top level).
  void SetAll(const std::string& prefix, const std::vector<NamedValue>& values);
  /// An empty map at dotted (so that it is written as {} when nothing is added).
  void SetMap(const std::string& dotted);
  std::string Emit(const std::string& header_comment) const;

 private:
  struct Node {
    std::string key;
    enum class Kind { kMap, kValue, kString, kBool, kStrings } kind = Kind::kMap;
    NamedValue value;
    std::string text;
    std::vector<std::string> texts;
    bool flag = false;
    std::vector<Node> children;
  };
  Node* Walk(const std::string& dotted);
  Node root_;
  friend void EmitNode(void* emitter, const Node& node);
};

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_RESULT_YAML_H_
