#include "framework/block_table.h"

namespace pemcal {

int BlockTable::TotalSize() const {
  int size = 0;
  for (const BlockSpec& b : specs_) size += b.rows * b.cols;
  return size;
}

const BlockSpec* BlockTable::Find(const std::string& name) const {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (name == specs_[i].name) return &specs_[i];
  }
  return nullptr;
}

std::string BlockTable::NameList() const {
  std::string out;
  for (std::size_t i = 0; i < specs_.size(); ++i)
    out += (i ? ", " : "") + std::string(specs_[i].name);
  return out;
}

std::vector<std::string> BlockTable::ListText() const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    const BlockSpec& b = specs_[i];
    std::string shape = std::to_string(b.rows);
    if (b.cols > 1) shape += "x" + std::to_string(b.cols);
    if (b.unit[0] != '\0') shape += std::string(", ") + b.unit;
    out.push_back(std::string(b.name) + " (" + shape + ") " + b.description);
  }
  return out;
}

ParameterLayout BlockTable::Layout(const Eigen::VectorXd& theta0,
                                   const std::vector<std::string>& free) const {
  ParameterLayout layout;
  int offset = 0;
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    const BlockSpec& b = specs_[i];
    const int n = b.rows * b.cols;
    bool is_free = false;
    for (const std::string& f : free) is_free = is_free || f == b.name;
    layout.Add(b.name,
               b.rows,
               b.cols,
               theta0.segment(offset, n),
               b.unit,
               b.description,
               is_free,
               b.kind == BlockKind::kNoise);
    offset += n;
  }
  return layout;
}

}  // namespace pemcal
