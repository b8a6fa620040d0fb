#pragma once
// A dense Cartesian grid of 1 to 6 dimensions, row-major (the last dimension is contiguous).
//
// Node i of dimension d sits at lo[d] + i * spacing[d]. For a non-periodic dimension the n[d]
// nodes span [lo, hi] inclusively (spacing = (hi - lo) / (n - 1)); for a periodic dimension
// the n[d] nodes cover [lo, hi) and hi is the image of lo (spacing = (hi - lo) / n), which is the
// convention of hj_reachability and helperOC.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hjarl::hj {

inline constexpr int kMaxDims = 6;

using Index = std::int64_t;

struct GridSpec {
  std::vector<double> lo;
  std::vector<double> hi;
  std::vector<int> points;
  std::vector<bool> periodic;  // empty means "none periodic"
};

class Grid {
 public:
  Grid() = default;
  // Throws std::invalid_argument naming the offending dimension on a bad spec.
  explicit Grid(const GridSpec& spec);

  int ndim() const { return ndim_; }
  Index size() const { return size_; }
  double lo(int d) const { return lo_[d]; }
  double hi(int d) const { return hi_[d]; }
  int points(int d) const { return points_[d]; }
  bool periodic(int d) const { return periodic_[d]; }
  double spacing(int d) const { return spacing_[d]; }
  Index stride(int d) const { return stride_[d]; }
  double coordinate(int d, int i) const { return lo_[d] + i * spacing_[d]; }
  // Period of a periodic dimension (hi - lo).
  double period(int d) const { return hi_[d] - lo_[d]; }

  GridSpec spec() const;
  std::vector<int> shape() const { return {points_.begin(), points_.begin() + ndim_}; }

  // Flat index of a multi-index (no bounds checks: inner loops use it).
  Index flat(const int* multi) const {
    Index k = 0;
    for (int d = 0; d < ndim_; ++d) k += multi[d] * stride_[d];
    return k;
  }
  void unflatten(Index k, int* multi) const {
    for (int d = 0; d < ndim_; ++d) {
      multi[d] = static_cast<int>(k / stride_[d]);
      k -= multi[d] * stride_[d];
    }
  }
  // State at a node.
  void state(Index k, double* x) const {
    int m[kMaxDims];
    unflatten(k, m);
    for (int d = 0; d < ndim_; ++d) x[d] = coordinate(d, m[d]);
  }

  // Bytes of one float32 value array on this grid.
  std::uint64_t bytes_per_array() const { return static_cast<std::uint64_t>(size_) * sizeof(float); }

  // Human-readable description, e.g. "45x45x45x45 over [-1,1]x[-1,1]x[-1,1]x[-1,1]".
  std::string describe() const;

  bool operator==(const Grid& other) const;

 private:
  int ndim_ = 0;
  Index size_ = 0;
  std::array<double, kMaxDims> lo_{}, hi_{}, spacing_{};
  std::array<int, kMaxDims> points_{};
  std::array<bool, kMaxDims> periodic_{};
  std::array<Index, kMaxDims> stride_{};
};

// Values on a grid: contiguous float32, row-major, size grid.size().
struct GridValues {
  Grid grid;
  std::vector<float> values;
};

// Fills a grid with f(x) evaluated at every node (x has grid.ndim() entries).
template <class F>
std::vector<float> sample(const Grid& grid, F&& f) {
  std::vector<float> out(static_cast<std::size_t>(grid.size()));
  std::array<double, kMaxDims> x{};
#pragma omp parallel for firstprivate(x) schedule(static)
  for (Index k = 0; k < grid.size(); ++k) {
    grid.state(k, x.data());
    out[static_cast<std::size_t>(k)] = static_cast<float>(f(x.data()));
  }
  return out;
}

}  // namespace hjarl::hj
