#include "hjarl/hj/interpolation.hpp"

#include "hjarl/hj/inline.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>
#include <stdexcept>
#include <string>

namespace hjarl::hj {

std::vector<std::vector<float>> gradient_grids(const Grid& grid, const std::vector<float>& values) {
  if (values.size() != static_cast<std::size_t>(grid.size()))
    throw std::invalid_argument("gradient_grids: " + std::to_string(values.size()) + " values for a grid of " +
                                std::to_string(grid.size()) + " nodes");
  const int nd = grid.ndim();
  std::vector<std::vector<float>> out(nd, std::vector<float>(values.size()));
  for (int d = 0; d < nd; ++d) {
    const int n = grid.points(d);
    const Index s = grid.stride(d);
    const bool wrap = grid.periodic(d);
    const double inv2 = 1.0 / (2.0 * grid.spacing(d)), inv1 = 1.0 / grid.spacing(d);
    auto& g = out[d];
#pragma omp parallel for schedule(static)
    for (Index k = 0; k < grid.size(); ++k) {
      const int i = static_cast<int>((k / s) % n);
      const Index down = i > 0 ? k - s : (wrap ? k + (n - 1) * s : k);
      const Index up = i < n - 1 ? k + s : (wrap ? k - (n - 1) * s : k);
      const double scale = (down == k || up == k) ? inv1 : inv2;
      g[k] = static_cast<float>((static_cast<double>(values[up]) - values[down]) * scale);
    }
  }
  return out;
}

namespace {

// 2 MiB-aligned memory, advised onto huge pages (best effort: without them it is ordinary memory).
std::shared_ptr<float[]> allocate_table(std::size_t count) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  const std::size_t bytes = (count * sizeof(float) + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, bytes);
  if (!p) throw std::bad_alloc();
  madvise(p, bytes, MADV_HUGEPAGE);
  return std::shared_ptr<float[]>(static_cast<float*>(p), [](float* q) { std::free(q); });
}

}  // namespace

ValueInterpolator::ValueInterpolator(const Grid& grid, const std::vector<float>& values) : grid_(grid) {
  const auto grads = gradient_grids(grid, values);
  const int nd = grid.ndim();
  table_size_ = values.size() * static_cast<std::size_t>(nd + 1);
  auto table = allocate_table(table_size_);
#pragma omp parallel for schedule(static)
  for (Index k = 0; k < grid.size(); ++k) {
    float* node = &table[static_cast<std::size_t>(k) * (nd + 1)];
    node[0] = values[k];
    for (int d = 0; d < nd; ++d) node[1 + d] = grads[d][k];
  }
  table_ = std::move(table);
}

namespace {

// The cell of x: per dimension the strides of its lower and upper node and the fraction between them.
template <int N>
struct Cell {
  Index lower[N], upper[N];
  float frac[N];
  bool in_bounds = true;

  Cell() = default;
  HJARL_INLINE Cell(const Grid& grid, const double* x) {
    for (int d = 0; d < N; ++d) {
      const int n = grid.points(d);
      double t = (x[d] - grid.lo(d)) / grid.spacing(d);
      if (grid.periodic(d)) {
        t -= n * std::floor(t / n);  // into [0, n)
        int i = static_cast<int>(t);
        if (i >= n) i = n - 1;  // t rounded up to n
        frac[d] = static_cast<float>(t - i);
        lower[d] = i * grid.stride(d);
        upper[d] = (i + 1 == n ? 0 : i + 1) * grid.stride(d);
      } else {
        if (t < 0.0) {
          t = 0.0;
          in_bounds = false;
        } else if (t > n - 1) {
          t = n - 1;
          in_bounds = false;
        }
        int i = static_cast<int>(t);
        if (i > n - 2) i = n - 2;
        frac[d] = static_cast<float>(t - i);
        lower[d] = i * grid.stride(d);
        upper[d] = (i + 1) * grid.stride(d);
      }
    }
  }
  // Node offset of corner `corner` (bit N-1-d set: upper in dimension d; the last dimension is bit 0).
  HJARL_INLINE Index node(int corner) const {
    Index k = 0;
    for (int d = 0; d < N; ++d) k += ((corner >> (N - 1 - d)) & 1) ? upper[d] : lower[d];
    return k;
  }
};

template <int N>
HJARL_INLINE InterpolatedValue interpolate(const float* table, const Cell<N>& cell) {
  InterpolatedValue out;
  out.in_bounds = cell.in_bounds;
  float acc[N + 1] = {};
  for (int corner = 0; corner < (1 << N); ++corner) {
    float w = 1.0f;
    for (int d = 0; d < N; ++d) w *= ((corner >> (N - 1 - d)) & 1) ? cell.frac[d] : 1.0f - cell.frac[d];
    const float* node = table + static_cast<std::size_t>(cell.node(corner)) * (N + 1);
    for (int q = 0; q <= N; ++q) acc[q] += w * node[q];
  }
  out.value = acc[0];
  for (int d = 0; d < N; ++d) out.gradient[d] = acc[1 + d];
  return out;
}

// GCC 12 deletes a loop of nothing but __builtin_prefetch as dead code (it has no side effects to keep it);
// a volatile asm statement stays.
HJARL_INLINE void prefetch_line(const float* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*reinterpret_cast<const char*>(p)));
#else
  __builtin_prefetch(p, 0, 3);
#endif
}

// The corners come in pairs along the last dimension, adjacent in memory (2 (N + 1) floats, at most two cache
// lines) except across a periodic seam, which then goes without: the first float of the pair and its last.
template <int N>
HJARL_INLINE void prefetch_cell(const float* table, const Cell<N>& cell) {
  for (int pair = 0; pair < (1 << N); pair += 2) {
    prefetch_line(table + static_cast<std::size_t>(cell.node(pair)) * (N + 1));
    prefetch_line(table + static_cast<std::size_t>(cell.node(pair + 1)) * (N + 1) + N);
  }
}

// How many states ahead a batch locates and prefetches: a random 4D query waits on about 12 cache lines from
// DRAM, and one query alone cannot keep more of them in flight; four queries' worth overlap.
constexpr int kPrefetchAhead = 4;

template <int N>
HJARL_INLINE std::int64_t store(const InterpolatedValue& r, std::int64_t i, float* value, float* gradient,
                                std::uint8_t* in_bounds) {
  value[i] = r.value;
  for (int d = 0; d < N; ++d) gradient[i * N + d] = r.gradient[d];
  if (in_bounds) in_bounds[i] = r.in_bounds ? 1 : 0;
  return r.in_bounds ? 0 : 1;
}

template <int N>
std::int64_t evaluate_batch_n(const Grid& grid, const float* table, const double* states, std::int64_t count,
                              float* value, float* gradient, std::uint8_t* in_bounds, StateLocality locality) {
  std::int64_t clamped = 0;
  if (locality == StateLocality::nearby) {
    for (std::int64_t i = 0; i < count; ++i)
      clamped += store<N>(interpolate(table, Cell<N>(grid, states + i * N)), i, value, gradient, in_bounds);
    return clamped;
  }
  Cell<N> ahead[kPrefetchAhead];
  for (std::int64_t i = 0; i < std::min<std::int64_t>(kPrefetchAhead, count); ++i) {
    ahead[i] = Cell<N>(grid, states + i * N);
    prefetch_cell(table, ahead[i]);
  }
  for (std::int64_t i = 0; i < count; ++i) {
    Cell<N>& slot = ahead[i % kPrefetchAhead];
    const auto r = interpolate(table, slot);
    if (i + kPrefetchAhead < count) {
      slot = Cell<N>(grid, states + (i + kPrefetchAhead) * N);
      prefetch_cell(table, slot);
    }
    clamped += store<N>(r, i, value, gradient, in_bounds);
  }
  return clamped;
}

}  // namespace

InterpolatedValue ValueInterpolator::evaluate(const double* x) const {
  const float* table = table_.get();
  switch (grid_.ndim()) {
    case 1: return interpolate(table, Cell<1>(grid_, x));
    case 2: return interpolate(table, Cell<2>(grid_, x));
    case 3: return interpolate(table, Cell<3>(grid_, x));
    case 4: return interpolate(table, Cell<4>(grid_, x));
    case 5: return interpolate(table, Cell<5>(grid_, x));
    case 6: return interpolate(table, Cell<6>(grid_, x));
  }
  throw std::logic_error("ValueInterpolator: empty interpolator");
}

std::int64_t ValueInterpolator::evaluate_batch(const double* states, std::int64_t count, float* value,
                                               float* gradient, std::uint8_t* in_bounds,
                                               StateLocality locality) const {
  const float* table = table_.get();
  switch (grid_.ndim()) {
    case 1: return evaluate_batch_n<1>(grid_, table, states, count, value, gradient, in_bounds, locality);
    case 2: return evaluate_batch_n<2>(grid_, table, states, count, value, gradient, in_bounds, locality);
    case 3: return evaluate_batch_n<3>(grid_, table, states, count, value, gradient, in_bounds, locality);
    case 4: return evaluate_batch_n<4>(grid_, table, states, count, value, gradient, in_bounds, locality);
    case 5: return evaluate_batch_n<5>(grid_, table, states, count, value, gradient, in_bounds, locality);
    case 6: return evaluate_batch_n<6>(grid_, table, states, count, value, gradient, in_bounds, locality);
  }
  throw std::logic_error("ValueInterpolator: empty interpolator");
}

void check_state(const std::vector<double>& x, int ndim) {
  if (static_cast<int>(x.size()) != ndim)
    throw std::invalid_argument("state has " + std::to_string(x.size()) + " entries, the value function has " +
                                std::to_string(ndim) + " dimensions");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]))
      throw std::invalid_argument("state entry " + std::to_string(i) + " is not finite (" + std::to_string(x[i]) + ")");
}

}  // namespace hjarl::hj
