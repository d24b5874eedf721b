#include "framework/availability.h"

namespace pemcal {

std::vector<char> FreshSamples(const std::vector<Eigen::Vector3d>& column,
                               const AvailabilityOptions& options) {
  std::vector<char> fresh(column.size(), 0);
  const Eigen::Vector3d* last = nullptr;
  for (std::size_t k = 0; k < column.size(); ++k) {
    const Eigen::Vector3d& y = column[k];
    if (!y.allFinite()) continue;
    if (options.repeats_are_held && last && y == *last) continue;
    fresh[k] = 1;
    last = &y;
  }
  return fresh;
}

}  // namespace pemcal
