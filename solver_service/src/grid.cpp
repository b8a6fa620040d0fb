#include "hjarl/hj/grid.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hjarl::hj {

Grid::Grid(const GridSpec& spec) {
  const auto n = spec.points.size();
  if (n < 1 || n > static_cast<std::size_t>(kMaxDims))
    throw std::invalid_argument("grid: expected 1 to 6 dimensions, got " + std::to_string(n));
  if (spec.lo.size() != n || spec.hi.size() != n)
    throw std::invalid_argument("grid: lo, hi and points must have the same length (got " +
                                std::to_string(spec.lo.size()) + ", " + std::to_string(spec.hi.size()) +
                                ", " + std::to_string(n) + ")");
  if (!spec.periodic.empty() && spec.periodic.size() != n)
    throw std::invalid_argument("grid: periodic must be empty or have one flag per dimension");
  ndim_ = static_cast<int>(n);
  size_ = 1;
  for (int d = 0; d < ndim_; ++d) {
    lo_[d] = spec.lo[d];
    hi_[d] = spec.hi[d];
    points_[d] = spec.points[d];
    periodic_[d] = spec.periodic.empty() ? false : bool(spec.periodic[d]);
    const std::string dim = "grid: dimension " + std::to_string(d) + ": ";
    if (!std::isfinite(lo_[d]) || !std::isfinite(hi_[d]) || !(hi_[d] > lo_[d]))
      throw std::invalid_argument(dim + "bounds must be finite with lo < hi");
    if (points_[d] < 2) throw std::invalid_argument(dim + "needs at least 2 points");
    spacing_[d] = (hi_[d] - lo_[d]) / (periodic_[d] ? points_[d] : points_[d] - 1);
    if (size_ > (Index{1} << 40) / points_[d]) throw std::invalid_argument("grid: more than 2^40 nodes");
    size_ *= points_[d];
  }
  Index s = 1;
  for (int d = ndim_ - 1; d >= 0; --d) {
    stride_[d] = s;
    s *= points_[d];
  }
}

GridSpec Grid::spec() const {
  GridSpec s;
  for (int d = 0; d < ndim_; ++d) {
    s.lo.push_back(lo_[d]);
    s.hi.push_back(hi_[d]);
    s.points.push_back(points_[d]);
    s.periodic.push_back(periodic_[d]);
  }
  return s;
}

std::string Grid::describe() const {
  std::ostringstream o;
  for (int d = 0; d < ndim_; ++d) o << (d ? "x" : "") << points_[d];
  o << " over ";
  for (int d = 0; d < ndim_; ++d)
    o << (d ? "x" : "") << "[" << lo_[d] << "," << hi_[d] << (periodic_[d] ? ")" : "]");
  return o.str();
}

bool Grid::operator==(const Grid& o) const {
  if (ndim_ != o.ndim_) return false;
  for (int d = 0; d < ndim_; ++d)
    if (lo_[d] != o.lo_[d] || hi_[d] != o.hi_[d] || points_[d] != o.points_[d] || periodic_[d] != o.periodic_[d])
      return false;
  return true;
}

}  // namespace hjarl::hj
