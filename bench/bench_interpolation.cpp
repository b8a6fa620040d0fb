// Value + gradient queries of ValueInterpolator: the rollout workers' hot path, one state at a time (evaluate) and
// in batches (evaluate_batch, nearby or scattered: prefetching).
//   build/bin/bench_interpolation [--benchmark_filter=...]   (BM_MemoryLatency: the memory behind random queries)
// Random states: every query misses the cache (the worst case). Trajectory: states move a fraction of
// a cell per query, as a rollout does at 200 Hz (the common case).
#include <benchmark/benchmark.h>

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <random>
#include <vector>

#include "hjarl/hj/interpolation.hpp"

namespace {

using namespace hjarl::hj;

Grid cube_grid(int dims, int points) {
  GridSpec spec;
  for (int d = 0; d < dims; ++d) {
    spec.lo.push_back(-1.0);
    spec.hi.push_back(1.0);
    spec.points.push_back(points);
  }
  return Grid(spec);
}

const ValueInterpolator& interpolator(int dims, int points) {
  static std::vector<std::pair<std::pair<int, int>, ValueInterpolator>> cache;
  for (auto& [key, interp] : cache)
    if (key == std::make_pair(dims, points)) return interp;
  const Grid grid = cube_grid(dims, points);
  const auto values = sample(grid, [&](const double* x) {
    double s = 0;
    for (int d = 0; d < dims; ++d) s += std::sin(2.0 * x[d] + d);
    return s;
  });
  cache.emplace_back(std::make_pair(dims, points), ValueInterpolator(grid, values));
  return cache.back().second;
}

std::vector<double> states(int dims, int count, bool trajectory) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), step(-0.002, 0.002);
  std::vector<double> out(static_cast<std::size_t>(count) * dims);
  for (int i = 0; i < count; ++i)
    for (int d = 0; d < dims; ++d) {
      double& x = out[static_cast<std::size_t>(i) * dims + d];
      x = (trajectory && i > 0) ? std::clamp(out[static_cast<std::size_t>(i - 1) * dims + d] + step(rng), -1.0, 1.0)
                                : u(rng);
    }
  return out;
}

void BM_ValueAndGradient(benchmark::State& state) {
  const int dims = static_cast<int>(state.range(0)), points = static_cast<int>(state.range(1));
  const bool trajectory = state.range(2) != 0;
  const auto& interp = interpolator(dims, points);
  constexpr int kCount = 1 << 16;
  const auto xs = states(dims, kCount, trajectory);
  int i = 0;
  for (auto _ : state) {
    const auto r = interp.evaluate(&xs[static_cast<std::size_t>(i) * dims]);
    benchmark::DoNotOptimize(r);
    i = (i + 1) & (kCount - 1);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(trajectory ? "trajectory" : "random") + ", table " +
                 std::to_string(interp.bytes() >> 20) + " MiB");
}

// The same states answered in batches of 256 (evaluate_batch), {dims, points, trajectory?, scattered?}: with
// StateLocality::scattered the batch prefetches the table memory a few states ahead.
void BM_ValueAndGradientBatch(benchmark::State& state) {
  const int dims = static_cast<int>(state.range(0)), points = static_cast<int>(state.range(1));
  const bool trajectory = state.range(2) != 0, scattered = state.range(3) != 0;
  const auto& interp = interpolator(dims, points);
  constexpr int kCount = 1 << 16, kBatch = 256;
  const auto xs = states(dims, kCount, trajectory);
  std::vector<float> value(kBatch), gradient(static_cast<std::size_t>(kBatch) * dims);
  const auto locality = scattered ? StateLocality::scattered : StateLocality::nearby;
  int i = 0;
  for (auto _ : state) {
    interp.evaluate_batch(&xs[static_cast<std::size_t>(i) * dims], kBatch, value.data(), gradient.data(), nullptr,
                          locality);
    benchmark::DoNotOptimize(value.data());
    benchmark::ClobberMemory();
    i = (i + kBatch) & (kCount - 1);
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.SetLabel(std::string(trajectory ? "trajectory" : "random") + (scattered ? ", scattered" : ", nearby") +
                 ", table " + std::to_string(interp.bytes() >> 20) + " MiB");
}

// The machine's memory latency by table size: a chase of dependent loads through a random cycle over one
// 64-byte line per entry, on 2 MiB-aligned memory advised onto huge pages like the interpolation tables. It tells
// how much of a random-state query is the memory's, not the interpolation's.
void BM_MemoryLatency(benchmark::State& state) {
  const std::size_t bytes = static_cast<std::size_t>(state.range(0)) << 20, lines = bytes / 64;
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  auto* memory = static_cast<std::size_t*>(std::aligned_alloc(kHugePage, (bytes + kHugePage - 1) / kHugePage * kHugePage));
  madvise(memory, bytes, MADV_HUGEPAGE);
  std::vector<std::size_t> order(lines);
  for (std::size_t i = 0; i < lines; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937_64(11));
  for (std::size_t i = 0; i < lines; ++i) memory[order[i] * 8] = order[(i + 1) % lines];
  std::size_t at = order[0];
  for (auto _ : state) {
    at = memory[at * 8];
    benchmark::DoNotOptimize(at);
  }
  std::free(memory);
  state.SetLabel(std::to_string(state.range(0)) + " MiB");
}

}  // namespace

BENCHMARK(BM_MemoryLatency)->Arg(1)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(128);

// {dims, points per dim, trajectory?}: the SIG 1v1 (45^4), SIG 1v0 (100^2), Dubins 1v0 (~100^3), quadrotor (15^6).
BENCHMARK(BM_ValueAndGradient)
    ->Args({4, 45, 0})
    ->Args({4, 45, 1})
    ->Args({2, 100, 0})
    ->Args({3, 100, 0})
    ->Args({6, 15, 0})
    ->Args({6, 15, 1});

BENCHMARK(BM_ValueAndGradientBatch)
    ->Args({4, 45, 0, 0})
    ->Args({4, 45, 0, 1})
    ->Args({4, 45, 1, 0})
    ->Args({4, 45, 1, 1})
    ->Args({3, 100, 0, 0})
    ->Args({3, 100, 0, 1})
    ->Args({6, 15, 0, 0})
    ->Args({6, 15, 0, 1})
    ->Args({6, 15, 1, 0})
    ->Args({6, 15, 1, 1});

BENCHMARK_MAIN();
