// Path-aware, all-errors-at-once access to a YAML configuration.
//
// Every lookup goes through a ConfigNode that knows its dotted key path
// ("model.gravity") and its line and column in the file. Problems (wrong
// type, out of range, missing required key) are collected, not thrown, so
// that one run reports all of them; Finish() then adds every key that no code
// asked for ("unknown key ... expected one of ...") and throws one
// pemcal::Error listing them all.
//
// Usage: auto cfg = ConfigNode::LoadFile(path); read every section;
// cfg.Finish(); only then start work.
#ifndef PEMCAL_FRAMEWORK_CONFIG_H_
#define PEMCAL_FRAMEWORK_CONFIG_H_

#include <yaml-cpp/yaml.h>

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "framework/eigen_types.h"

namespace pemcal {

class ConfigNode {
 public:
  /// Parses a YAML file; throws Error naming the file, line and column on a
  /// syntax error or when the file cannot be read.
  static ConfigNode LoadFile(const std::string& path);
  /// Parses YAML text (for tests); `source` names it in messages.
  static ConfigNode LoadString(const std::string& text, const std::string& source);

  bool Has(const std::string& key) const;
  /// A child map (or an empty node if absent). Marks the key as known.
  ConfigNode Section(const std::string& key) const;

  double GetDouble(const std::string& key, double fallback, double min, double max) const;
  int GetInt(const std::string& key, int fallback, int min, int max) const;
  bool GetBool(const std::string& key, bool fallback) const;
  std::string GetString(const std::string& key, const std::string& fallback) const;
  /// A string that must be one of `allowed`; otherwise an error listing them.
  std::string GetChoice(const std::string& key,
                        const std::string& fallback,
                        const std::vector<std::string>& allowed) const;
  std::vector<std::string> GetStringList(const std::string& key) const;
  Eigen::VectorXd GetVector(const std::string& key,
                            const Eigen::VectorXd& fallback,
                            int expected_size) const;
  Eigen::Matrix3d GetMatrix3(const std::string& key, const Eigen::Matrix3d& fallback) const;
  /// The raw node of a key (marks the key known); for list-of-map values.
  YAML::Node Raw(const std::string& key) const;
  /// Every element of a list-valued key, each as a ConfigNode with path key[i].
  std::vector<ConfigNode> List(const std::string& key) const;

  /// Marks a key as known without reading it (e.g. keys another part reads).
  void Accept(const std::string& key) const;
  /// Records a problem at this node (or at its key) in the shared error list.
  void AddError(const std::string& key, const std::string& what) const;

  const std::string& path() const { return path_; }
  const std::string& source() const;
  /// "file:line:column: key 'a.b'" for messages.
  std::string Where(const std::string& key) const;
  bool IsDefined() const { return node_.IsDefined() && !node_.IsNull(); }

  /// Reports unknown keys and throws one Error with every collected problem.
  void Finish() const;
  /// Throws one Error with the collected problems, without the unknown-key
  /// check (for reading files that carry more than the reader needs).
  void ThrowIfErrors() const;

 private:
  struct Context;
  ConfigNode(YAML::Node node, std::string path, std::shared_ptr<Context> context);
  std::string ChildPath(const std::string& key) const;
  YAML::Node Lookup(const std::string& key) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<Context> context_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_CONFIG_H_
