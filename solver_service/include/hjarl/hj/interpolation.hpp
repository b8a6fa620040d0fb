#pragma once
// Multilinear interpolation of a value function and of its spatial gradient at any state.
//
// The gradient is a grid of its own (central differences inside, one-sided at non-periodic edges,
// wrapped across periodic seams), interpolated like the value: it is continuous across cells,
// unlike the gradient of the multilinear value interpolant. Value and gradient are stored
// interleaved per node, so one query touches 2^N short runs of contiguous memory.
//
// States outside a non-periodic dimension's bounds are clamped onto the grid and reported
// (`in_bounds == false`) so callers can count them; periodic dimensions wrap.
// evaluate() allocates nothing and is safe to call from many threads at once.
#include <cstdint>
#include <memory>
#include <vector>

#include "hjarl/hj/grid.hpp"

namespace hjarl::hj {

struct InterpolatedValue {
  float value = 0.0f;
  float gradient[kMaxDims] = {};
  bool in_bounds = true;
};

enum class StateLocality { nearby, scattered };

class ValueInterpolator {
 public:
  ValueInterpolator() = default;
  ValueInterpolator(const Grid& grid, const std::vector<float>& values);

  const Grid& grid() const { return grid_; }
  int ndim() const { return grid_.ndim(); }

  // x has ndim() entries and must be finite (validate at the boundary: see check_state).
  InterpolatedValue evaluate(const double* x) const;
  float value(const double* x) const { return evaluate(x).value; }
  // Batch: states row-major (count x ndim), outputs value[count], gradient[count x ndim] and, when not null,
  // in_bounds[count] (1 or 0); returns the number of states that were outside the grid and clamped.
  // `scattered` states (far apart, as in a sweep over random states of a table larger than the cache) are located
  // and their table memory prefetched a few states ahead, so their cache misses overlap: 2.5-3x over `nearby` on
  // random states, but slower for states whose memory is already cached (rollouts, whose states move a fraction of
  // a cell per step, and sweeps over lattices).
  std::int64_t evaluate_batch(const double* states, std::int64_t count, float* value, float* gradient,
                              std::uint8_t* in_bounds = nullptr,
                              StateLocality locality = StateLocality::nearby) const;

  // Memory of the table (value and gradient per node).
  std::uint64_t bytes() const { return table_size_ * sizeof(float); }

 private:
  Grid grid_;
  // Node-major: value, dV/dx_0, ..., dV/dx_{N-1}. Immutable once built, so copies share it. Large tables
  // sit on transparent huge pages: random queries then miss the TLB far less often.
  std::shared_ptr<const float[]> table_;
  std::size_t table_size_ = 0;
};

// Spatial gradient grids by central differences (what the interpolator stores), one per dimension.
std::vector<std::vector<float>> gradient_grids(const Grid& grid, const std::vector<float>& values);

// Throws std::invalid_argument naming the problem if x does not have `ndim` finite entries.
void check_state(const std::vector<double>& x, int ndim);

}  // namespace hjarl::hj
