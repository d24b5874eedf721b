// Reading a result file's values for people (the report, the summary):
// numbers, text and dotted paths of the YAML tree as the result writer
// (result_yaml.h) lays them out, without the ConfigNode bookkeeping.
// Nothing here throws but Numbers (Error naming `where`).
#ifndef PEMCAL_APPS_PEMCAL_RESULT_NODES_H_
#define PEMCAL_APPS_PEMCAL_RESULT_NODES_H_

#include <yaml-cpp/yaml.h>

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "framework/config.h"

namespace pemcal {
namespace result_nodes {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// v with `precision` significant digits ("nan" for NaN).
std::string Fmt(double v, int precision = 6);
/// Every number of a scalar, a list or a list of lists, row by row; throws
/// Error naming `where` when an item is not a number.
std::vector<double> Numbers(const YAML::Node& node, const std::string& where);
/// A value as text: "1.0036", "[0.1, 0.097, 0.34]", or a matrix one row per line.
std::string ValueText(const YAML::Node& node);
/// The node at a dotted path below `node` (undefined when absent).
YAML::Node Find(const YAML::Node& node, const std::vector<std::string>& parts, std::size_t i = 0);
/// "a.b.c" -> {"a", "b", "c"}.
std::vector<std::string> Split(const std::string& dotted);
/// The leaves (scalars and lists) below a map, with their dotted names.
void Leaves(const YAML::Node& node,
            const std::string& prefix,
            std::vector<std::pair<std::string, YAML::Node>>* out);
/// A top-level key of the result (undefined when absent).
YAML::Node Root(const ConfigNode& result, const std::string& key);
/// The scalar at a dotted path of the result as a number (NaN when absent
/// or not a number).
double NumberAt(const ConfigNode& result, const std::string& dotted);
/// The scalar at a dotted path as text ("" when absent or not a scalar).
std::string TextAt(const ConfigNode& result, const std::string& dotted);

}  // namespace result_nodes
}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_RESULT_NODES_H_
