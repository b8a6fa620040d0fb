#include "hjarl/hj/interpolation.hpp"

#include <sys/mman.h>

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

template <int N>
InterpolatedValue ValueInterpolator::evaluate_n(const double* x) const {
  InterpolatedValue out;
  Index lower[N], upper[N];
  float frac[N];
  for (int d = 0; d < N; ++d) {
    const int n = grid_.points(d);
    double t = (x[d] - grid_.lo(d)) / grid_.spacing(d);
    if (grid_.periodic(d)) {
      t -= n * std::floor(t / n);  // into [0, n)
      int i = static_cast<int>(t);
      if (i >= n) i = n - 1;  // t rounded up to n
      frac[d] = static_cast<float>(t - i);
      lower[d] = i * grid_.stride(d);
      upper[d] = (i + 1 == n ? 0 : i + 1) * grid_.stride(d);
    } else {
      if (t < 0.0) {
        t = 0.0;
        out.in_bounds = false;
      } else if (t > n - 1) {
        t = n - 1;
        out.in_bounds = false;
      }
      int i = static_cast<int>(t);
      if (i > n - 2) i = n - 2;
      frac[d] = static_cast<float>(t - i);
      lower[d] = i * grid_.stride(d);
      upper[d] = (i + 1) * grid_.stride(d);
    }
  }
  float acc[N + 1] = {};
  for (int corner = 0; corner < (1 << N); ++corner) {
    Index k = 0;
    float w = 1.0f;
    for (int d = 0; d < N; ++d) {
      const bool hi = (corner >> (N - 1 - d)) & 1;
      k += hi ? upper[d] : lower[d];
      w *= hi ? frac[d] : 1.0f - frac[d];
    }
    const float* node = &table_[static_cast<std::size_t>(k) * (N + 1)];
    for (int q = 0; q <= N; ++q) acc[q] += w * node[q];
  }
  out.value = acc[0];
  for (int d = 0; d < N; ++d) out.gradient[d] = acc[1 + d];
  return out;
}

InterpolatedValue ValueInterpolator::evaluate(const double* x) const {
  switch (grid_.ndim()) {
    case 1: return evaluate_n<1>(x);
    case 2: return evaluate_n<2>(x);
    case 3: return evaluate_n<3>(x);
    case 4: return evaluate_n<4>(x);
    case 5: return evaluate_n<5>(x);
    case 6: return evaluate_n<6>(x);
  }
  throw std::logic_error("ValueInterpolator: empty interpolator");
}

std::int64_t ValueInterpolator::evaluate_batch(const double* states, std::int64_t count, float* value,
                                               float* gradient) const {
  const int nd = grid_.ndim();
  std::int64_t clamped = 0;
  for (std::int64_t i = 0; i < count; ++i) {
    const auto r = evaluate(states + i * nd);
    value[i] = r.value;
    for (int d = 0; d < nd; ++d) gradient[i * nd + d] = r.gradient[d];
    clamped += !r.in_bounds;
  }
  return clamped;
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
