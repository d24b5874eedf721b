#include "apps/pemcal/result_yaml.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

namespace pemcal {

YamlTree::Node* YamlTree::Walk(const std::string& dotted) {
  std::stringstream ss(dotted);
  std::string part;
  Node* node = &root_;
  while (std::getline(ss, part, '.')) {
    Node* next = nullptr;
    for (auto& c : node->children) {
      if (c.key == part) next = &c;
    }
    if (!next) {
      node->children.push_back(Node{});
      next = &node->children.back();
      next->key = part;
    }
    node = next;
  }
  return node;
}

void YamlTree::Set(const std::string& dotted, const NamedValue& value) {
  Node* n = Walk(dotted);
  n->kind = Node::Kind::kValue;
  n->value = value;
}

void YamlTree::Set(const std::string& dotted, double value) {
  Set(dotted, NamedValue{dotted, 1, 1, Eigen::VectorXd::Constant(1, value)});
}

void YamlTree::Set(const std::string& dotted, const std::string& value) {
  Node* n = Walk(dotted);
  n->kind = Node::Kind::kString;
  n->text = value;
}

void YamlTree::SetBool(const std::string& dotted, bool value) {
  Node* n = Walk(dotted);
  n->kind = Node::Kind::kBool;
  n->flag = value;
}

void YamlTree::SetStrings(const std::string& dotted, const std::vector<std::string>& values) {
  Node* n = Walk(dotted);
  n->kind = Node::Kind::kStrings;
  n->texts = values;
}

void YamlTree::SetAll(const std::string& prefix, const std::vector<NamedValue>& values) {
  for (const auto& v : values) Set(prefix.empty() ? v.name : prefix + "." + v.name, v);
}

void YamlTree::SetMap(const std::string& dotted) { Walk(dotted); }

namespace {

void EmitDouble(YAML::Emitter& out, double v) {
  if (std::isnan(v)) {
    out << ".nan";
  } else if (std::isinf(v)) {
    out << (v > 0 ? ".inf" : "-.inf");
  } else {
    out << v;
  }
}

void EmitValue(YAML::Emitter& out, const NamedValue& v) {
  if (v.rows * v.cols == 1) {
    EmitDouble(out, v.values[0]);
    return;
  }
  out << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < v.rows; ++r) {
    if (v.cols == 1) {
      EmitDouble(out, v.values[r]);
      continue;
    }
    out << YAML::BeginSeq;
    for (int c = 0; c < v.cols; ++c) EmitDouble(out, v.values[r * v.cols + c]);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}

}  // namespace

void EmitNode(void* emitter, const YamlTree::Node& node) {
  YAML::Emitter& out = *static_cast<YAML::Emitter*>(emitter);
  using Kind = YamlTree::Node::Kind;
  switch (node.kind) {
    case Kind::kValue:
      EmitValue(out, node.value);
      return;
    case Kind::kString:
      out << YAML::DoubleQuoted << node.text;
      return;
    case Kind::kBool:
      out << node.flag;
      return;
    case Kind::kStrings:
      out << YAML::Flow << YAML::BeginSeq;
      for (const auto& t : node.texts) out << t;
      out << YAML::EndSeq;
      return;
    case Kind::kMap:
      break;
  }
  if (node.children.empty()) {
    out << YAML::Flow << YAML::BeginMap << YAML::EndMap;
    return;
  }
  out << YAML::BeginMap;
  for (const auto& c : node.children) {
    out << YAML::Key << c.key << YAML::Value;
    EmitNode(&out, c);
  }
  out << YAML::EndMap;
}

std::string YamlTree::Emit(const std::string& header_comment) const {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out.SetBoolFormat(YAML::TrueFalseBool);
  if (!header_comment.empty()) out << YAML::Comment(header_comment) << YAML::Newline;
  EmitNode(&out, root_);
  return std::string(out.c_str()) + "\n";
}

}  // namespace pemcal
