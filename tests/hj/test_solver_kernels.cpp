// Properties of the solver's implementation rather than of the mathematics: results do not depend on
// the number of threads, the branch-free trigonometry matches libm, the padded block kernels agree with a
// direct per-node evaluation of the scheme.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "hjarl/hj/fast_trig.hpp"
#include "hjarl/hj/hji_solver.hpp"
#include "hjarl/hj/systems/air3d.hpp"
#include "hjarl/hj/systems/isotropic.hpp"
#include "hjarl/hj/systems/quadrotor_6d.hpp"
#include "hjarl/hj/systems/sig_game.hpp"

namespace hjarl::hj {
namespace {

TEST(FastTrig, MatchesLibmOverManyPeriods) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1000.0f, 1000.0f);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const float x = i < 1000 ? -20.0f + 0.04f * i : u(rng);
    float s, c;
    fast_sincos(x, s, c);
    worst = std::max({worst, std::fabs(s - std::sin(double(x))), std::fabs(c - std::cos(double(x)))});
  }
  EXPECT_LT(worst, 2e-7) << "the bound fast_trig.hpp states for |x| < 1000";
  double near = 0.0;
  for (int i = 0; i <= 20000; ++i) {
    const float x = -10.0f + 1e-3f * i;
    float s, c;
    fast_sincos(x, s, c);
    near = std::max({near, std::fabs(s - std::sin(double(x))), std::fabs(c - std::cos(double(x)))});
  }
  EXPECT_LT(near, 2e-7) << "|x| <= 10, the range the systems' angles live in";
}

template <class S>
SolveResult solve_with_threads(int threads, const Grid& grid, const S& sys, const ReachabilityProblem& problem,
                               const SolverSettings& settings, const TimeSettings& time) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  auto r = solve(grid, sys, problem, settings, time);
  omp_set_num_threads(before);
  return r;
}

TEST(SolverKernels, ResultsAreBitIdenticalForAnyThreadCount) {
  const Grid grid(GridSpec{{-1, -1, -1, -1}, {1, 1, 1, 1}, {17, 19, 21, 23}, {}});
  const Sig1v1 sys(SigGameParams{});
  ReachabilityProblem problem;
  problem.mode = ProblemMode::reach_avoid;
  problem.target = sample(grid, [&](const double* x) { return sys.target(x); });
  problem.avoid = sample(grid, [&](const double* x) { return sys.avoid(x); });
  TimeSettings time;
  time.horizon = 0.3;
  for (auto scheme : {SpatialScheme::upwind1, SpatialScheme::eno2, SpatialScheme::weno5}) {
    SolverSettings settings;
    settings.spatial_scheme = scheme;
    const auto one = solve_with_threads(1, grid, sys, problem, settings, time);
    const auto three = solve_with_threads(3, grid, sys, problem, settings, time);
    ASSERT_EQ(one.steps, three.steps);
    ASSERT_EQ(one.values.size(), three.values.size());
    for (std::size_t k = 0; k < one.values.size(); ++k)
      ASSERT_EQ(one.values[k], three.values[k]) << "node " << k << ", scheme " << to_string(scheme);
  }
}

// The block kernel (lines or planes, padded, vectorised) against the scheme applied node by node with
// explicit ghost values, for one forward-Euler step from a noisy target on a 3D grid.
template <class S>
void expect_one_euler_step_equals_nodewise_scheme(const Grid& grid, const S& sys) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> noise(-0.3f, 0.3f);
  ReachabilityProblem problem;
  problem.mode = ProblemMode::brs;
  problem.target = sample(grid, [&](const double* x) { return sys.target(x); });
  for (auto& v : problem.target) v += noise(rng);
  SolverSettings settings;
  settings.spatial_scheme = SpatialScheme::eno2;
  settings.time_integrator = TimeIntegrator::rk1;
  const auto bounds = detail::dissipation_over_grid(grid, sys);
  const double dt = settings.cfl / bounds.cfl_rate;
  TimeSettings time;
  time.horizon = dt;
  const auto result = solve(grid, sys, problem, settings, time);
  ASSERT_EQ(result.steps, 1);

  const auto& V = problem.target;
  auto value = [&](int i0, int i1, int i2) {
    // ghost rule of boundary_conditions.hpp, written out per node
    int m[3] = {i0, i1, i2};
    for (int d = 0; d < 3; ++d) {
      const int n = grid.points(d);
      if (grid.periodic(d)) m[d] = (m[d] % n + n) % n;
    }
    auto at = [&](const int* q) { return V[grid.flat(q)]; };
    for (int d = 0; d < 3; ++d) {
      const int n = grid.points(d);
      if (m[d] < 0 || m[d] >= n) {
        int edge[3] = {m[0], m[1], m[2]}, inner[3] = {m[0], m[1], m[2]};
        edge[d] = m[d] < 0 ? 0 : n - 1;
        inner[d] = m[d] < 0 ? 1 : n - 2;
        const int k = m[d] < 0 ? -m[d] : m[d] - (n - 1);
        // only one dimension is ever out of range in a one-dimensional stencil
        return extrapolate_away_from_zero(at(edge), at(inner), k);
      }
    }
    return at(m);
  };
  double worst = 0.0;
  for (int i0 = 0; i0 < grid.points(0); ++i0)
    for (int i1 = 0; i1 < grid.points(1); ++i1)
      for (int i2 = 0; i2 < grid.points(2); ++i2) {
        const int node[3] = {i0, i1, i2};
        float dm[3], dp[3], p[3], x[3], alpha[3];
        for (int d = 0; d < 3; ++d) {
          int q[3] = {i0, i1, i2};
          float s[5];
          for (int k = -2; k <= 2; ++k) {
            q[d] = node[d] + k;
            s[k + 2] = value(q[0], q[1], q[2]);
          }
          Eno2::from_values(s[0], s[1], s[2], s[3], s[4], static_cast<float>(1.0 / grid.spacing(d)), dm[d], dp[d]);
          p[d] = 0.5f * (dm[d] + dp[d]);
          x[d] = static_cast<float>(grid.coordinate(d, node[d]));
        }
        dissipation_bounds(sys, x, alpha);
        double rate = hamiltonian(sys, x, p);
        for (int d = 0; d < 3; ++d) rate += 0.5 * alpha[d] * (dp[d] - dm[d]);
        const double expected = V[grid.flat(node)] + dt * rate;
        worst = std::max(worst, std::fabs(expected - result.values[grid.flat(node)]));
      }
  EXPECT_LT(worst, 2e-5);
}

// Short last lines: blocks are planes of the last two dimensions (air3d's heading, the last, periodic).
TEST(SolverKernels, OneEulerStepEqualsTheNodewiseNumericalHamiltonian) {
  const Grid grid(GridSpec{{-6.0, -10.0, 0.0}, {20.0, 10.0, 2 * M_PI}, {13, 11, 9}, {false, false, true}});
  expect_one_euler_step_equals_nodewise_scheme(grid, Air3d(Air3dParams{}));
}

// Planes whose first dimension (the second-to-last) is the periodic one.
TEST(SolverKernels, PlaneBlocksWrapAPeriodicSecondToLastDimension) {
  const Grid grid(GridSpec{{-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0}, {7, 12, 10}, {false, true, false}});
  expect_one_euler_step_equals_nodewise_scheme(grid, Isotropic<3>(0.7, 0.4));
}

// Lines long enough to be blocks on their own (no planes), periodic outer dimension.
TEST(SolverKernels, LineBlocksAgreeWithTheNodewiseScheme) {
  const Grid grid(GridSpec{{-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0}, {6, 5, 70}, {true, false, false}});
  expect_one_euler_step_equals_nodewise_scheme(grid, Isotropic<3>(0.7, 0.4));
}

// A max-over-time value can never exceed the largest cost on the grid when the ghosts cannot add any
// (maximum principle of a monotone scheme). Under extrapolated ghosts the quadrotor's value grew without
// bound (7e3 against a largest cost of 33 after 0.4 s at level 1 on 15^5): the automatic boundary avoids that.
TEST(SolverKernels, MaxOverTimeValueStaysBelowTheLargestCost) {
  const double a = 75.0 * M_PI / 180.0, w = M_PI;
  const Grid grid(GridSpec{{-a, -a, -w, -w, -w}, {a, a, w, w, w}, {7, 7, 7, 7, 7}, {}});
  QuadrotorParams params;
  params.level = 1.0;
  const Quadrotor5d sys(params);
  ReachabilityProblem problem;
  problem.mode = ProblemMode::max_over_time;
  problem.target = sample(grid, [&](const double* x) { return sys.target(x); });
  const float largest = *std::max_element(problem.target.begin(), problem.target.end());
  TimeSettings time;
  time.horizon = 0.3;
  SolverSettings settings;  // boundary: automatic -> constant for max_over_time
  const auto r = solve(grid, sys, problem, settings, time);
  const float top = *std::max_element(r.values.begin(), r.values.end());
  EXPECT_LE(top, largest * (1.0f + 1e-5f));
  for (std::size_t k = 0; k < r.values.size(); ++k) ASSERT_GE(r.values[k], problem.target[k]) << "V >= l, node " << k;
}

}  // namespace
}  // namespace hjarl::hj
