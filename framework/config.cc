#include "framework/config.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "framework/error.h"

namespace pemcal {

struct ConfigNode::Context {
  std::string source;
  std::vector<std::string> errors;
  // Every map that code opened, by path, and the keys code asked for in it.
  std::map<std::string, YAML::Node> opened;
  std::map<std::string, std::set<std::string>> known;
};

namespace {

std::string MarkOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return "";
  return std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

std::string Join(const std::set<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

ConfigNode::ConfigNode(YAML::Node node, std::string path, std::shared_ptr<Context> context)
    : node_(std::move(node)), path_(std::move(path)), context_(std::move(context)) {
  if (node_.IsMap()) context_->opened.emplace(path_, node_);
}

ConfigNode ConfigNode::LoadFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(path + ": is a folder; expected a YAML configuration file");
  }
  errno = 0;
  std::ifstream in(path);
  if (!in) {
    const int e = errno;
    throw Error(path + ": cannot open the configuration file for reading" +
                (e != 0 ? " (" + std::string(std::strerror(e)) + ")" : std::string()));
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadString(ss.str(), path);
}

ConfigNode ConfigNode::LoadString(const std::string& text, const std::string& source) {
  auto context = std::make_shared<Context>();
  context->source = source;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) {
    throw Error(source + (root.IsDefined() && !root.IsNull() ? ":" + MarkOf(root) : "") +
                (root.IsNull() ? ": the file is empty or has no keys" : ": not a map of keys") +
                "; expected a YAML map of sections at the top level (data, model, optimizer, "
                "output)");
  }
  return ConfigNode(root, "", context);
}

const std::string& ConfigNode::source() const { return context_->source; }

std::string ConfigNode::ChildPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string ConfigNode::Where(const std::string& key) const {
  YAML::Node n = key.empty() ? node_ : Lookup(key);
  std::string where = context_->source;
  const std::string mark = MarkOf(n.IsDefined() ? n : node_);
  if (!mark.empty()) where += ":" + mark;
  const std::string p = key.empty() ? path_ : ChildPath(key);
  if (!p.empty()) where += ": key '" + p + "'";
  return where;
}

YAML::Node ConfigNode::Lookup(const std::string& key) const {
  if (!node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  return node_[key];
}

void ConfigNode::Accept(const std::string& key) const { context_->known[path_].insert(key); }

bool ConfigNode::Has(const std::string& key) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  return n.IsDefined() && !n.IsNull();
}

void ConfigNode::AddError(const std::string& key, const std::string& what) const {
  context_->errors.push_back(Where(key) + ": " + what);
}

ConfigNode ConfigNode::Section(const std::string& key) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (n.IsDefined() && !n.IsNull() && !n.IsMap()) {
    AddError(key, "expected a map of keys");
    return ConfigNode(YAML::Node(YAML::NodeType::Undefined), ChildPath(key), context_);
  }
  return ConfigNode(
      n.IsDefined() ? n : YAML::Node(YAML::NodeType::Undefined), ChildPath(key), context_);
}

YAML::Node ConfigNode::Raw(const std::string& key) const {
  Accept(key);
  return Lookup(key);
}

std::vector<ConfigNode> ConfigNode::List(const std::string& key) const {
  Accept(key);
  std::vector<ConfigNode> out;
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) {
    AddError(key, "expected a list");
    return out;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    out.push_back(ConfigNode(n[i], ChildPath(key) + "[" + std::to_string(i) + "]", context_));
  }
  return out;
}

double ConfigNode::GetDouble(const std::string& key,
                             double fallback,
                             double min,
                             double max) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  double v = fallback;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    AddError(key, "expected a number");
    return fallback;
  }
  if (!std::isfinite(v) || v < min || v > max) {
    std::ostringstream ss;
    ss << "value " << v << " is out of range; expected a number in [" << min << ", " << max << "]";
    AddError(key, ss.str());
    return fallback;
  }
  return v;
}

int ConfigNode::GetInt(const std::string& key, int fallback, int min, int max) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  long long v = fallback;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    AddError(key, "expected a whole number");
    return fallback;
  }
  if (v < min || v > max) {
    AddError(key,
             "value " + std::to_string(v) + " is out of range; expected a whole number in [" +
                 std::to_string(min) + ", " + std::to_string(max) + "]");
    return fallback;
  }
  return static_cast<int>(v);
}

bool ConfigNode::GetBool(const std::string& key, bool fallback) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    AddError(key, "expected true or false");
    return fallback;
  }
}

std::string ConfigNode::GetString(const std::string& key, const std::string& fallback) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  if (!n.IsScalar()) {
    AddError(key, "expected a string");
    return fallback;
  }
  return n.Scalar();
}

std::string ConfigNode::GetChoice(const std::string& key,
                                  const std::string& fallback,
                                  const std::vector<std::string>& allowed) const {
  const std::string v = GetString(key, fallback);
  for (const auto& a : allowed) {
    if (a == v) return v;
  }
  std::set<std::string> names(allowed.begin(), allowed.end());
  AddError(key, "unknown value '" + v + "'; expected one of: " + Join(names));
  return fallback;
}

std::vector<std::string> ConfigNode::GetStringList(const std::string& key) const {
  Accept(key);
  std::vector<std::string> out;
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return out;
  if (n.IsScalar()) return {n.Scalar()};
  if (!n.IsSequence()) {
    AddError(key, "expected a list of names");
    return out;
  }
  for (const auto& item : n) {
    if (!item.IsScalar()) {
      AddError(key, "expected a list of names");
      return {};
    }
    out.push_back(item.Scalar());
  }
  return out;
}

Eigen::VectorXd ConfigNode::GetVector(const std::string& key,
                                      const Eigen::VectorXd& fallback,
                                      int expected_size) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  const std::string what = "expected a list of " + std::to_string(expected_size) + " numbers";
  if (!n.IsSequence() || static_cast<int>(n.size()) != expected_size) {
    AddError(key, what);
    return fallback;
  }
  Eigen::VectorXd v(expected_size);
  try {
    for (int i = 0; i < expected_size; ++i) v[i] = n[i].as<double>();
  } catch (const YAML::Exception&) {
    AddError(key, what);
    return fallback;
  }
  if (!v.allFinite()) {
    AddError(key, what + " (finite)");
    return fallback;
  }
  return v;
}

Eigen::Matrix3d ConfigNode::GetMatrix3(const std::string& key,
                                       const Eigen::Matrix3d& fallback) const {
  Accept(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  const std::string what = "expected a 3x3 matrix as three rows of three numbers";
  if (!n.IsSequence() || n.size() != 3) {
    AddError(key, what);
    return fallback;
  }
  Eigen::Matrix3d m;
  try {
    for (int r = 0; r < 3; ++r) {
      if (!n[r].IsSequence() || n[r].size() != 3) throw YAML::Exception(n.Mark(), "shape");
      for (int c = 0; c < 3; ++c) m(r, c) = n[r][c].as<double>();
    }
  } catch (const YAML::Exception&) {
    AddError(key, what);
    return fallback;
  }
  if (!m.allFinite()) {
    AddError(key, what + " (finite)");
    return fallback;
  }
  return m;
}

namespace {
void ThrowProblems(const std::vector<std::string>& problems) {
  if (problems.empty()) return;
  std::string all = problems.size() == 1
                        ? "invalid configuration:\n"
                        : std::to_string(problems.size()) + " problems in the configuration:\n";
  for (const auto& p : problems) all += "  " + p + "\n";
  all.pop_back();
  throw Error(all);
}
}  // namespace

void ConfigNode::ThrowIfErrors() const { ThrowProblems(context_->errors); }

void ConfigNode::Finish() const {
  std::vector<std::string> problems = context_->errors;
  for (const auto& [path, node] : context_->opened) {
    const std::set<std::string>& known = context_->known[path];
    std::map<std::string, std::string> first_seen;  // key -> its first line:column
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      const std::string mark = MarkOf(it->first);
      const auto [first, inserted] = first_seen.emplace(key, mark);
      if (!inserted) {
        // YAML readers keep one of the two values; which one is not what the
        // user should have to know.
        problems.push_back(context_->source + (mark.empty() ? "" : ":" + mark) +
                           ": duplicated key '" + (path.empty() ? key : path + "." + key) +
                           "' (first at " + first->second + ")");
        continue;
      }
      if (known.count(key)) continue;
      std::string msg = context_->source;
      if (!mark.empty()) msg += ":" + mark;
      msg += ": unknown key '" + (path.empty() ? key : path + "." + key) + "'";
      msg += known.empty() ? "; this section takes no keys" : "; expected one of: " + Join(known);
      problems.push_back(msg);
    }
  }
  ThrowProblems(problems);
}

}  // namespace pemcal
