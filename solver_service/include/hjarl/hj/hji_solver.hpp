#pragma once
// The HJI level-set solver: Lax-Friedrichs numerical Hamiltonian over upwind derivatives, integrated
// with a TVD Runge-Kutta scheme at a CFL time step (reachability_problem.hpp states the equation).
//
// Work is organised by blocks of the last (contiguous) dimension or two: for every block the
// one-sided derivatives of all dimensions are formed from neighbouring blocks, so inner loops run
// over contiguous memory and vectorise; blocks are shared among threads (OpenMP). All buffers are
// allocated before the first step: time stepping allocates nothing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <omp.h>

#include "hjarl/hj/boundary_conditions.hpp"
#include "hjarl/hj/grid.hpp"
#include "hjarl/hj/hamiltonian.hpp"
#include "hjarl/hj/inline.hpp"
#include "hjarl/hj/reachability_problem.hpp"
#include "hjarl/hj/solver_settings.hpp"
#include "hjarl/hj/tvd_runge_kutta.hpp"
#include "hjarl/hj/upwind_derivatives.hpp"

namespace hjarl::hj {

struct SolveProgress {
  std::int64_t step = 0;
  double time = 0.0;        // backward time reached
  double horizon = 0.0;
  double dt = 0.0;
  double max_change = 0.0;  // max |V_new - V_old| of this step
  double elapsed = 0.0;     // wall-clock seconds since the start
};

struct SolveResult {
  std::vector<float> values;
  std::vector<std::vector<float>> slices;  // when TimeSettings::keep_slices
  std::vector<double> slice_times;
  std::int64_t steps = 0;
  double time_reached = 0.0;
  bool converged = false;
  double seconds = 0.0;
  double node_updates_per_second = 0.0;  // grid nodes x time steps / seconds
};

// Bytes the solver will hold for this problem (value buffers, l, g, slices), to refuse up front.
std::uint64_t solver_memory_bytes(const Grid& grid, const SolverSettings& settings, const TimeSettings& time,
                                  bool has_avoid);

// Throws std::invalid_argument when settings or time settings are out of range.
void validate(const SolverSettings& settings, const TimeSettings& time);

namespace detail {

struct DissipationOverGrid {
  // Per-dimension maximum over the grid of alpha_i(x), and max over x of sum_i alpha_i(x) / dx_i.
  std::vector<float> alpha_max;
  double cfl_rate = 0.0;
};

template <class S>
DissipationOverGrid dissipation_over_grid(const Grid& grid, const S& sys) {
  constexpr int N = S::kStateDim;
  DissipationOverGrid out;
  out.alpha_max.assign(N, 0.0f);
  const Index n = grid.size();
  double rate = 0.0;
  std::vector<float> amax(N, 0.0f);
#pragma omp parallel
  {
    std::vector<float> local_max(N, 0.0f);
    double local_rate = 0.0;
    double xd[kMaxDims];
    float x[N], alpha[N];
#pragma omp for schedule(static)
    for (Index k = 0; k < n; ++k) {
      grid.state(k, xd);
      for (int d = 0; d < N; ++d) x[d] = static_cast<float>(xd[d]);
      dissipation_bounds(sys, x, alpha);
      double r = 0.0;
      for (int d = 0; d < N; ++d) {
        local_max[d] = std::max(local_max[d], alpha[d]);
        r += alpha[d] / grid.spacing(d);
      }
      local_rate = std::max(local_rate, r);
    }
#pragma omp critical
    {
      for (int d = 0; d < N; ++d) amax[d] = std::max(amax[d], local_max[d]);
      rate = std::max(rate, local_rate);
    }
  }
  out.alpha_max = amax;
  out.cfl_rate = rate;
  return out;
}

// Lines are processed in whole vector widths: loops run to the padded length and the lanes past the
// line's end compute values that are thrown away, so no loop has a scalar remainder. Value arrays carry
// kLinePad floats of slack at their end so those lanes may read past the last line.
inline constexpr int kLinePad = 16;
// Grids with fewer nodes are solved on one thread.
inline constexpr Index kParallelNodes = 32768;
inline int padded_length(int n) { return (n + kLinePad - 1) / kLinePad * kLinePad; }

// The CFL time step: cfl / max_x sum_i alpha_i(x) / dx_i for local dissipation, with the per-dimension
// maxima for global dissipation (the rate the global scheme's dissipation actually has).
inline double cfl_time_step(const Grid& grid, const DissipationOverGrid& bounds, const SolverSettings& settings) {
  double rate = bounds.cfl_rate;
  if (settings.dissipation == Dissipation::global) {
    rate = 0.0;
    for (std::size_t d = 0; d < bounds.alpha_max.size(); ++d) rate += bounds.alpha_max[d] / grid.spacing(static_cast<int>(d));
  }
  if (!(rate > 0.0)) throw std::invalid_argument("solver: the dynamics are zero everywhere on the grid");
  return settings.cfl / rate;
}

// Work is cut into blocks of the last one or two dimensions (contiguous in memory). Lines shorter than
// this are merged with the second-to-last dimension into planes: on the quadrotor's 15-node lines the
// per-block set-up (neighbour pointers, ghost cells, loop entry) cost as much as the arithmetic.
inline constexpr int kMergeLinesShorterThan = 64;

// Per-thread buffers for one block.
struct BlockWorkspace {
  std::vector<float> rows_padded;        // the block's lines along the last dimension, ghost cells at both ends
  std::vector<float> last_dm, last_dp;   // last-dimension derivatives in rows_padded's layout (planes only)
  std::vector<float> plane_padded;       // the plane with ghost lines along the second-to-last dimension
  std::vector<float> ghosts;             // extrapolated neighbour blocks of non-periodic outer dimensions
  std::vector<float> dm, dp;             // one-sided derivatives, N x padded block
  std::vector<float> coord;              // coordinates of the last two dimensions, 2 x padded block
  std::vector<float> rate;               // numerical Hamiltonian of each node of the block
};

struct StageIo {
  const float* source;   // V_{s-1}: the stencil is read here
  const float* initial;  // V_0
  float* out;            // V_s (may alias initial: each node is read before it is written)
  float weight_of_initial;
  float dt;
  bool track_change;
};

template <class S, class Scheme, bool kLocal>
class StageKernel {
 public:
  static constexpr int N = S::kStateDim;
  static constexpr int G = Scheme::kGhost;

  StageKernel(const Grid& grid, const S& sys, const ReachabilityProblem& problem, const DissipationOverGrid& bounds,
              BoundaryCondition boundary)
      : grid_(grid), sys_(sys), problem_(problem), boundary_(boundary), n_last_(grid.points(N - 1)),
        block_dims_(N >= 2 && n_last_ < kMergeLinesShorterThan ? 2 : 1),
        n_rows_(block_dims_ == 2 ? grid.points(N - 2) : 1), block_(n_rows_ * n_last_),
        block_pad_(padded_length(block_)), row_span_(n_last_ + 2 * G),
        rows_loop_(n_rows_ == 1 ? block_pad_ : padded_length(n_rows_ * row_span_)) {
    for (int d = 0; d < N; ++d) {
      inv_dx_[d] = static_cast<float>(1.0 / grid.spacing(d));
      alpha_global_[d] = bounds.alpha_max[d];
    }
    for (int d = 0; d < N; ++d)
      if (grid.points(d) < G + 1)
        throw std::invalid_argument("grid: dimension " + std::to_string(d) + " has " +
                                    std::to_string(grid.points(d)) + " points; the scheme needs at least " +
                                    std::to_string(G + 1));
  }

  BlockWorkspace make_workspace() const {
    BlockWorkspace w;
    const std::size_t bp = static_cast<std::size_t>(block_pad_);
    // Derivative loops run to a padded length and read up to 2G + kLinePad values past their last node.
    const std::size_t rows_len = static_cast<std::size_t>(rows_loop_) + 2 * G;
    w.rows_padded.assign(rows_len, 0.0f);
    if (n_rows_ > 1) {
      w.last_dm.assign(rows_len, 0.0f);
      w.last_dp.assign(rows_len, 0.0f);
      w.plane_padded.assign(static_cast<std::size_t>(n_rows_ + 2 * G) * n_last_ + kLinePad, 0.0f);
    }
    w.ghosts.assign(static_cast<std::size_t>(2 * G) * bp, 0.0f);
    w.dm.assign(static_cast<std::size_t>(N) * bp, 0.0f);
    w.dp.assign(static_cast<std::size_t>(N) * bp, 0.0f);
    w.rate.assign(bp, 0.0f);
    // Lanes past the block's end repeat its last node's coordinates: their garbage stays finite.
    w.coord.assign(2 * bp, 0.0f);
    for (int j = 0; j < block_pad_; ++j) {
      const int node = std::min(j, block_ - 1);
      w.coord[bp + j] = static_cast<float>(grid_.coordinate(N - 1, node % n_last_));
      if (block_dims_ == 2) w.coord[j] = static_cast<float>(grid_.coordinate(N - 2, node / n_last_));
    }
    return w;
  }

  // One Runge-Kutta stage over every block; returns max |out - initial| when io.track_change.
  float run(const StageIo& io, std::vector<BlockWorkspace>& workspaces) const {
    const Index blocks = grid_.size() / block_;
    float change = 0.0f;
    // Small grids stay on one thread: a stage is then shorter than the threads' barrier costs.
#pragma omp parallel reduction(max : change) if (grid_.size() >= kParallelNodes)
    {
      BlockWorkspace& w = workspaces[omp_get_thread_num()];
#pragma omp for schedule(static)
      for (Index block = 0; block < blocks; ++block) change = std::max(change, run_block(io, block, w));
    }
    return change;
  }

 private:
  // The ghost line at `distance` >= 1 cells past an edge line, from the edge and its inner neighbour.
  void fill_ghost_line(const float* edge, const float* inner, int distance, int n, float* ghost) const {
    if (boundary_ == BoundaryCondition::constant) {
      for (int j = 0; j < n; ++j) ghost[j] = edge[j];
    } else {
      for (int j = 0; j < n; ++j) ghost[j] = extrapolate_away_from_zero(edge[j], inner[j], distance);
    }
  }

  // D-, D+ along the last dimension for every line of the block.
  void last_dimension_derivatives(const float* block, BlockWorkspace& w) const {
    float* pad = w.rows_padded.data();
    const bool periodic = grid_.periodic(N - 1);
    for (int row = 0; row < n_rows_; ++row) {
      const float* v = block + static_cast<Index>(row) * n_last_;
      float* line = pad + static_cast<std::size_t>(row) * row_span_;
      for (int j = 0; j < n_last_; ++j) line[G + j] = v[j];
      for (int k = 1; k <= G; ++k) {
        if (periodic) {
          line[G - k] = v[n_last_ - k];
          line[G + n_last_ - 1 + k] = v[k - 1];
        } else {
          line[G - k] = ghost_value(boundary_, v[0], v[1], k);
          line[G + n_last_ - 1 + k] = ghost_value(boundary_, v[n_last_ - 1], v[n_last_ - 2], k);
        }
      }
    }
    const float* rows[2 * G + 1];
    for (int k = 0; k <= 2 * G; ++k) rows[k] = pad + k;
    float* dm = &w.dm[static_cast<std::size_t>(N - 1) * block_pad_];
    float* dp = &w.dp[static_cast<std::size_t>(N - 1) * block_pad_];
    if (n_rows_ == 1) {
      line_derivatives<Scheme>(rows, rows_loop_, inv_dx_[N - 1], dm, dp);
      return;
    }
    // One loop over all lines with their ghost cells in between, then the ghosts' lanes are dropped.
    line_derivatives<Scheme>(rows, rows_loop_, inv_dx_[N - 1], w.last_dm.data(), w.last_dp.data());
    for (int row = 0; row < n_rows_; ++row) {
      const float* m = &w.last_dm[static_cast<std::size_t>(row) * row_span_];
      const float* p = &w.last_dp[static_cast<std::size_t>(row) * row_span_];
      std::copy(m, m + n_last_, dm + static_cast<std::size_t>(row) * n_last_);
      std::copy(p, p + n_last_, dp + static_cast<std::size_t>(row) * n_last_);
    }
  }

  // D-, D+ along the second-to-last dimension of a plane block: the plane gets G ghost lines on each side.
  void plane_dimension_derivatives(const float* block, BlockWorkspace& w) const {
    constexpr int d = N >= 2 ? N - 2 : 0;
    const int n = n_last_;
    float* plane = w.plane_padded.data();
    std::copy(block, block + block_, plane + static_cast<std::size_t>(G) * n);
    auto line = [&](int i) { return plane + static_cast<std::size_t>(G + i) * n; };  // i in -G .. n_rows + G - 1
    for (int k = 1; k <= G; ++k) {
      if (grid_.periodic(d)) {
        std::copy(line(n_rows_ - k), line(n_rows_ - k) + n, line(-k));
        std::copy(line(k - 1), line(k - 1) + n, line(n_rows_ - 1 + k));
      } else {
        fill_ghost_line(line(0), line(1), k, n, line(-k));
        fill_ghost_line(line(n_rows_ - 1), line(n_rows_ - 2), k, n, line(n_rows_ - 1 + k));
      }
    }
    const float* rows[2 * G + 1];
    for (int k = 0; k <= 2 * G; ++k) rows[k] = plane + static_cast<std::size_t>(k) * n;
    line_derivatives<Scheme>(rows, block_pad_, inv_dx_[d], &w.dm[static_cast<std::size_t>(d) * block_pad_],
                             &w.dp[static_cast<std::size_t>(d) * block_pad_]);
  }

  float run_block(const StageIo& io, Index block, BlockWorkspace& w) const {
    int m[kMaxDims] = {};
    const Index base = block * block_;
    grid_.unflatten(base, m);
    const float* V = io.source;

    last_dimension_derivatives(V + base, w);
    if (block_dims_ == 2) plane_dimension_derivatives(V + base, w);

    // Outer dimensions: neighbour blocks at offsets -G..G, wrapped or extrapolated off the edges.
    for (int d = 0; d < N - block_dims_; ++d) {
      const float* rows[2 * G + 1];
      const int n = grid_.points(d);
      const Index stride = grid_.stride(d);
      for (int k = -G; k <= G; ++k) {
        const int i = m[d] + k;
        if (i >= 0 && i < n) {
          rows[k + G] = V + base + k * stride;
        } else if (grid_.periodic(d)) {
          const int wrapped = (i + n) % n;
          rows[k + G] = V + base + (wrapped - m[d]) * stride;
        } else {
          const int edge = i < 0 ? 0 : n - 1;
          const int inner = i < 0 ? 1 : n - 2;
          const int distance = i < 0 ? -i : i - (n - 1);
          const float* e = V + base + (edge - m[d]) * stride;
          if (boundary_ == BoundaryCondition::constant) {
            rows[k + G] = e;  // the ghost block is the edge block itself
            continue;
          }
          float* ghost = &w.ghosts[static_cast<std::size_t>(k + G - (k > 0 ? 1 : 0)) * block_pad_];
          fill_ghost_line(e, V + base + (inner - m[d]) * stride, distance, block_pad_, ghost);
          rows[k + G] = ghost;
        }
      }
      float* __restrict dm = &w.dm[static_cast<std::size_t>(d) * block_pad_];
      float* __restrict dp = &w.dp[static_cast<std::size_t>(d) * block_pad_];
      line_derivatives<Scheme>(rows, block_pad_, inv_dx_[d], dm, dp);
    }

    if (block_dims_ == 1 && N >= 2) {
      const float x = static_cast<float>(grid_.coordinate(N >= 2 ? N - 2 : 0, m[N >= 2 ? N - 2 : 0]));
      std::fill(w.coord.begin(), w.coord.begin() + block_pad_, x);
    }

    // Lax-Friedrichs numerical Hamiltonian, the Runge-Kutta combination and the mode's projection.
    switch (problem_.mode) {
      case ProblemMode::brs: return finish_block<ProblemMode::brs>(io, base, m, w);
      case ProblemMode::brt: return finish_block<ProblemMode::brt>(io, base, m, w);
      case ProblemMode::reach_avoid:
        return problem_.avoid.empty() ? finish_block<ProblemMode::reach_avoid, false>(io, base, m, w)
                                      : finish_block<ProblemMode::reach_avoid, true>(io, base, m, w);
      case ProblemMode::max_over_time: return finish_block<ProblemMode::max_over_time>(io, base, m, w);
    }
    return 0.0f;
  }

  template <ProblemMode kMode, bool kAvoid = false>
  float finish_block(const StageIo& io, Index base, const int* m, BlockWorkspace& w) const {
    if constexpr (std::is_trivially_copyable_v<S>) {
      // A local copy of the system: its parameters are then provably loop-invariant and the loop vectorises.
      const S local = sys_;
      return finish_block_with<kMode, kAvoid>(local, io, base, m, w);
    } else {
      return finish_block_with<kMode, kAvoid>(sys_, io, base, m, w);
    }
  }

  template <ProblemMode kMode, bool kAvoid>
  HJARL_INLINE float finish_block_with(const S& sys, const StageIo& io, Index base, const int* m,
                                       BlockWorkspace& w) const {
    // The block's coordinates: dimensions before the last two are fixed, the last two vary per node.
    constexpr int kFixed = N >= 2 ? N - 2 : 0;
    float x[N];
    for (int d = 0; d < kFixed; ++d) x[d] = static_cast<float>(grid_.coordinate(d, m[d]));
    const float* __restrict l = problem_.target.data() + base;
    const float* __restrict g = kAvoid ? problem_.avoid.data() + base : nullptr;
    const float* V0 = io.initial + base;
    const float* __restrict Vs = io.source + base;
    float* out = io.out + base;
    const float* __restrict dm = w.dm.data();
    const float* __restrict dp = w.dp.data();
    const float* __restrict coord_second = w.coord.data();
    const float* __restrict coord_last = w.coord.data() + block_pad_;
    float* __restrict rate = w.rate.data();
    const int n = block_pad_;
    for (int j = 0; j < n; ++j) {
      float xj[N], p[N], alpha[N];
      for (int d = 0; d < kFixed; ++d) xj[d] = x[d];
      if constexpr (N >= 2) xj[N - 2] = coord_second[j];
      xj[N - 1] = coord_last[j];
      for (int d = 0; d < N; ++d) p[d] = 0.5f * (dm[d * n + j] + dp[d * n + j]);
      if constexpr (kLocal) {
        dissipation_bounds(sys, xj, alpha);
      } else {
        for (int d = 0; d < N; ++d) alpha[d] = alpha_global_[d];
      }
      float r = hamiltonian(sys, xj, p);
      for (int d = 0; d < N; ++d) r += 0.5f * alpha[d] * (dp[d * n + j] - dm[d * n + j]);
      if constexpr (kMode == ProblemMode::brt) r = std::min(r, 0.0f);
      rate[j] = r;
    }
    const float a = io.weight_of_initial, b = 1.0f - io.weight_of_initial, dt = io.dt;
    float change = 0.0f;
    for (int j = 0; j < block_; ++j) {
      const float v0 = V0[j];
      float v = a * v0 + b * (Vs[j] + dt * rate[j]);
      if constexpr (kMode == ProblemMode::reach_avoid) {
        v = std::min(v, l[j]);
        if constexpr (kAvoid) v = std::max(v, g[j]);
      } else if constexpr (kMode == ProblemMode::max_over_time) {
        v = std::max(v, l[j]);
      }
      change = std::max(change, std::fabs(v - v0));
      out[j] = v;
    }
    return change;
  }

  const Grid& grid_;
  const S& sys_;
  const ReachabilityProblem& problem_;
  const BoundaryCondition boundary_;
  const int n_last_;
  const int block_dims_;  // 1: blocks are lines of the last dimension; 2: planes of the last two
  const int n_rows_;      // lines per block
  const int block_;       // nodes per block
  const int block_pad_;   // block_ rounded up to whole vector widths
  const int row_span_;    // a line with its ghost cells
  const int rows_loop_;   // length of the last dimension's derivative loop
  float inv_dx_[N];
  float alpha_global_[N];
};

template <class S, class Scheme, bool kLocal>
SolveResult solve_with(const Grid& grid, const S& sys, const ReachabilityProblem& problem,
                       const SolverSettings& settings, const TimeSettings& time,
                       const std::function<void(const SolveProgress&)>& progress) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto bounds = dissipation_over_grid(grid, sys);
  const StageKernel<S, Scheme, kLocal> kernel(grid, sys, problem, bounds, settings.boundary_for(problem.mode));
  const double cfl_step = cfl_time_step(grid, bounds, settings);
  const double dt_cfl = time.max_step > 0.0 ? std::min(cfl_step, time.max_step) : cfl_step;

  const std::size_t n = static_cast<std::size_t>(grid.size());
  SolveResult result;
  std::vector<float> v0(n + kLinePad), v1(n + kLinePad), v2;
  const TvdRkTableau rk = tableau(settings.time_integrator);
  if (rk.stages == 3) v2.resize(n + kLinePad);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) {
    float v = problem.target[k];
    if (problem.mode == ProblemMode::reach_avoid && !problem.avoid.empty()) v = std::max(v, problem.avoid[k]);
    v0[k] = v;
  }
  std::vector<BlockWorkspace> workspaces;
  for (int t = 0; t < omp_get_max_threads(); ++t) workspaces.push_back(kernel.make_workspace());

  const bool saving = time.save_interval > 0.0;
  const bool converging = time.convergence_tolerance > 0.0;
  std::vector<float> last_saved;
  if (converging) last_saved = v0;
  if (saving && time.keep_slices) {
    result.slices.emplace_back(v0.begin(), v0.begin() + static_cast<std::ptrdiff_t>(n));
    result.slice_times.push_back(0.0);
  }

  double t = 0.0;
  double next_save = saving ? time.save_interval : time.horizon;
  std::int64_t steps = 0;
  while (t < time.horizon * (1.0 - 1e-12)) {
    const double target_time = std::min(next_save, time.horizon);
    double dt = std::min(dt_cfl, target_time - t);
    // Avoid a sliver of a step just before a save time: split the remainder evenly instead.
    if (target_time - t - dt < 1e-3 * dt_cfl) dt = target_time - t;
    float change = 0.0f;
    for (int s = 0; s < rk.stages; ++s) {
      const bool last = s == rk.stages - 1;
      StageIo io;
      io.initial = v0.data();
      io.source = s == 0 ? v0.data() : (s == 1 ? v1.data() : v2.data());
      io.out = (last && s > 0) ? v0.data() : (s == 0 ? v1.data() : v2.data());
      io.weight_of_initial = rk.weight_of_initial[s];
      io.dt = static_cast<float>(dt);
      io.track_change = last;
      change = kernel.run(io, workspaces);
    }
    if (rk.stages == 1) std::swap(v0, v1);
    t = (target_time - t - dt == 0.0) ? target_time : t + dt;
    ++steps;
    if (progress) {
      SolveProgress p;
      p.step = steps;
      p.time = t;
      p.horizon = time.horizon;
      p.dt = dt;
      p.max_change = change;
      p.elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      progress(p);
    }
    if (saving && t >= next_save * (1.0 - 1e-12)) {
      next_save += time.save_interval;
      if (time.keep_slices) {
        result.slices.emplace_back(v0.begin(), v0.begin() + static_cast<std::ptrdiff_t>(n));
        result.slice_times.push_back(t);
      }
      if (converging) {
        float diff = 0.0f;
#pragma omp parallel for reduction(max : diff) schedule(static)
        for (std::size_t k = 0; k < n; ++k) diff = std::max(diff, std::fabs(v0[k] - last_saved[k]));
        if (diff < time.convergence_tolerance) {
          result.converged = true;
          break;
        }
        std::copy(v0.begin(), v0.end(), last_saved.begin());
      }
    }
  }
  v0.resize(n);
  result.values = std::move(v0);
  result.steps = steps;
  result.time_reached = t;
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.node_updates_per_second =
      result.seconds > 0 ? static_cast<double>(grid.size()) * static_cast<double>(steps) / result.seconds : 0.0;
  return result;
}

}  // namespace detail

// Solves the problem on the grid for system `sys`. `problem.target` (and `problem.avoid`, when given)
// hold grid.size() values. `progress`, when set, is called after every time step.
template <class S>
SolveResult solve(const Grid& grid, const S& sys, const ReachabilityProblem& problem, const SolverSettings& settings,
                  const TimeSettings& time, const std::function<void(const SolveProgress&)>& progress = {}) {
  if (grid.ndim() != S::kStateDim)
    throw std::invalid_argument("solver: the system has " + std::to_string(S::kStateDim) +
                                " states but the grid has " + std::to_string(grid.ndim()) + " dimensions");
  validate(settings, time);
  const auto n = static_cast<std::size_t>(grid.size());
  if (problem.target.size() != n)
    throw std::invalid_argument("solver: target has " + std::to_string(problem.target.size()) + " values, grid has " +
                                std::to_string(n));
  if (!problem.avoid.empty() && problem.avoid.size() != n)
    throw std::invalid_argument("solver: avoid has " + std::to_string(problem.avoid.size()) + " values, grid has " +
                                std::to_string(n));
  if (!problem.avoid.empty() && problem.mode != ProblemMode::reach_avoid)
    throw std::invalid_argument("solver: an avoid set is only used by the reach_avoid mode");
  const bool local = settings.dissipation == Dissipation::local;
  auto run = [&]<class Scheme>() {
    return local ? detail::solve_with<S, Scheme, true>(grid, sys, problem, settings, time, progress)
                 : detail::solve_with<S, Scheme, false>(grid, sys, problem, settings, time, progress);
  };
  switch (settings.spatial_scheme) {
    case SpatialScheme::upwind1: return run.template operator()<Upwind1>();
    case SpatialScheme::eno2: return run.template operator()<Eno2>();
    case SpatialScheme::weno5: return run.template operator()<Weno5>();
  }
  throw std::invalid_argument("solver: unknown spatial scheme");
}

}  // namespace hjarl::hj
