#include "apps/pemcal/result_nodes.h"

#include <cmath>
#include <cstdio>

#include "framework/error.h"

namespace pemcal {
namespace result_nodes {

std::string Fmt(double v, int precision) {
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::vector<double> Numbers(const YAML::Node& node, const std::string& where) {
  std::vector<double> out;
  try {
    if (node.IsScalar()) {
      out.push_back(node.as<double>());
    } else if (node.IsSequence()) {
      for (const auto& item : node) {
        const std::vector<double> inner = Numbers(item, where);
        out.insert(out.end(), inner.begin(), inner.end());
      }
    }
  } catch (const YAML::Exception&) {
    throw Error(where + ": expected numbers");
  }
  return out;
}

std::string ValueText(const YAML::Node& node) {
  if (node.IsScalar()) {
    try {
      return Fmt(node.as<double>());
    } catch (const YAML::Exception&) {
      return node.Scalar();
    }
  }
  if (!node.IsSequence()) return "";
  std::string out;
  const bool matrix = node.size() > 0 && node[0].IsSequence();
  std::size_t i = 0;
  for (const auto& item : node) {
    if (matrix) {
      out += (i++ ? "\n" : "") + ValueText(item);
    } else {
      out += (i++ ? ", " : "[") + ValueText(item);
    }
  }
  return matrix ? out : out + (node.size() ? "]" : "[]");
}

// By recursion: assigning one YAML::Node to another would write into the tree.
YAML::Node Find(const YAML::Node& node, const std::vector<std::string>& parts, std::size_t i) {
  if (i == parts.size()) return node;
  if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node child = node[parts[i]];
  if (!child.IsDefined() || child.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
  return Find(child, parts, i + 1);
}

std::vector<std::string> Split(const std::string& dotted) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    parts.push_back(
        dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

void Leaves(const YAML::Node& node,
            const std::string& prefix,
            std::vector<std::pair<std::string, YAML::Node>>* out) {
  if (!node.IsMap()) {
    out->push_back({prefix, node});
    return;
  }
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    Leaves(kv.second, prefix.empty() ? key : prefix + "." + key, out);
  }
}

YAML::Node Root(const ConfigNode& result, const std::string& key) {
  return result.Has(key) ? result.Raw(key) : YAML::Node(YAML::NodeType::Undefined);
}

namespace {

YAML::Node At(const ConfigNode& result, const std::string& dotted) {
  const std::vector<std::string> parts = Split(dotted);
  const YAML::Node top = Root(result, parts.front());
  return Find(top, parts, 1);
}

}  // namespace

double NumberAt(const ConfigNode& result, const std::string& dotted) {
  const YAML::Node n = At(result, dotted);
  if (!n.IsDefined() || !n.IsScalar()) return kNaN;
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    return kNaN;
  }
}

std::string TextAt(const ConfigNode& result, const std::string& dotted) {
  const YAML::Node n = At(result, dotted);
  return n.IsDefined() && n.IsScalar() ? n.Scalar() : std::string();
}

}  // namespace result_nodes
}  // namespace pemcal
