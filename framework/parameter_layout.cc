#include "framework/parameter_layout.h"

#include <cassert>

namespace pemcal {

void ParameterLayout::Add(const std::string& name,
                          int rows,
                          int cols,
                          const Eigen::VectorXd& initial,
                          const std::string& unit,
                          const std::string& description,
                          bool free,
                          bool noise) {
  assert(initial.size() == rows * cols);
  ParameterBlock b;
  b.name = name;
  b.offset = size();
  b.rows = rows;
  b.cols = cols;
  b.unit = unit;
  b.description = description;
  b.free = free;
  b.noise = noise;
  blocks_.push_back(b);
  Eigen::VectorXd v(values_.size() + initial.size());
  v << values_, initial;
  values_ = v;
}

const ParameterBlock* ParameterLayout::Find(const std::string& name) const {
  for (const auto& b : blocks_) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

bool ParameterLayout::SetFree(const std::string& name, bool free) {
  for (auto& b : blocks_) {
    if (b.name == name) {
      b.free = free;
      return true;
    }
  }
  return false;
}

bool ParameterLayout::SetEntryMask(const std::string& name, const std::vector<char>& entry_free) {
  for (auto& b : blocks_) {
    if (b.name == name) {
      assert(static_cast<int>(entry_free.size()) == b.size());
      b.entry_free = entry_free;
      return true;
    }
  }
  return false;
}

std::vector<std::string> ParameterLayout::Names() const {
  std::vector<std::string> out;
  for (const auto& b : blocks_) out.push_back(b.name);
  return out;
}

int ParameterLayout::num_free() const {
  int n = 0;
  for (const auto& b : blocks_) {
    for (int i = 0; i < b.size(); ++i) n += b.IsEntryFree(i);
  }
  return n;
}

Eigen::VectorXd ParameterLayout::BlockValues(const std::string& name) const {
  const ParameterBlock* b = Find(name);
  assert(b != nullptr);
  return values_.segment(b->offset, b->size());
}

std::vector<int> ParameterLayout::FreeIndices() const {
  std::vector<int> idx;
  for (const auto& b : blocks_) {
    for (int i = 0; i < b.size(); ++i) {
      if (b.IsEntryFree(i)) idx.push_back(b.offset + i);
    }
  }
  return idx;
}

Eigen::VectorXd ParameterLayout::Expand(const Eigen::VectorXd& x) const {
  Eigen::VectorXd theta = values_;
  const std::vector<int> idx = FreeIndices();
  assert(static_cast<int>(idx.size()) == x.size());
  for (std::size_t i = 0; i < idx.size(); ++i) theta[idx[i]] = x[i];
  return theta;
}

Eigen::VectorXd ParameterLayout::FreeValues(const Eigen::VectorXd& theta) const {
  const std::vector<int> idx = FreeIndices();
  Eigen::VectorXd x(idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i) x[i] = theta[idx[i]];
  return x;
}

std::vector<std::string> ParameterLayout::FreeEntryNames() const {
  std::vector<std::string> out;
  for (const auto& b : blocks_) {
    for (int i = 0; i < b.size(); ++i) {
      if (!b.IsEntryFree(i)) continue;
      out.push_back(b.cols > 1 ? b.name + "[" + std::to_string(i / b.cols) + "][" +
                                     std::to_string(i % b.cols) + "]"
                               : b.name + "[" + std::to_string(i) + "]");
    }
  }
  return out;
}

std::vector<int> ParameterLayout::FreeEntryGroups() const {
  std::vector<int> out;
  for (const auto& b : blocks_) {
    for (int i = 0; i < b.size(); ++i) {
      if (b.IsEntryFree(i)) out.push_back(b.noise ? 1 : 0);
    }
  }
  return out;
}

}  // namespace pemcal
