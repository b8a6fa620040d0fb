// The HJI solver against independent truth: closed-form value functions, textbook minimum times and the
// Apollonius-circle solution of the simple-integrator reach-avoid game, never the solver's own output.
//
//   1. Isotropic motion x' = a u, |u| <= 1: V(x, tau) = max(|x - c| - a tau, 0) - r (2D and 3D, three schemes,
//      brs and brt, accuracy, zero level and observed order of convergence).
//   2. Double integrator: the zero-crossing time of a BRT against the exact minimum time to the target ball.
//   3. SIG 1v1 reach-avoid game: the sign of V against the Apollonius-circle solution.
//   4. Periodic dimensions: closed form on a cylinder, mirror symmetry across the seam, whole-cell shifts.
//   5. The Lax-Friedrichs dissipation bounds of every registered system dominate |dH/dp_i|; a bound at that
//      Lipschitz constant (below every velocity) solves a contested channel to its closed form.
//   6. Time integration (rk1/rk2/rk3), the convergence_tolerance stop, and the converged reach-avoid value
//      max(-r, g) of isotropic motion around a disc obstacle (inside the grid, and touching its edge).
//
// Grid sizes are chosen for a Release build on a two-core CI machine (every test a few seconds at most).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hjarl/hj/grid.hpp"
#include "hjarl/hj/hamiltonian.hpp"
#include "hjarl/hj/hji_solver.hpp"
#include "hjarl/hj/input_set.hpp"
#include "hjarl/hj/interpolation.hpp"
#include "hjarl/hj/reachability_problem.hpp"
#include "hjarl/hj/solver_settings.hpp"
#include "hjarl/hj/system_model.hpp"
#include "hjarl/hj/systems/air3d.hpp"
#include "hjarl/hj/systems/double_integrator.hpp"
#include "hjarl/hj/systems/dubins_game.hpp"
#include "hjarl/hj/systems/isotropic.hpp"
#include "hjarl/hj/systems/plane4d.hpp"
#include "hjarl/hj/systems/quadrotor_6d.hpp"
#include "hjarl/hj/systems/shapes.hpp"
#include "hjarl/hj/systems/sig_game.hpp"

namespace hjarl::hj {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------------------------
// Helpers

Grid box_grid(int ndim, double lo, double hi, int points) {
  GridSpec s;
  s.lo.assign(ndim, lo);
  s.hi.assign(ndim, hi);
  s.points.assign(ndim, points);
  return Grid(s);
}

SolverSettings scheme(SpatialScheme space, TimeIntegrator time, double cfl = 0.75) {
  SolverSettings s;
  s.spatial_scheme = space;
  s.time_integrator = time;
  s.cfl = cfl;
  return s;
}

TimeSettings horizon(double tau) {
  TimeSettings t;
  t.horizon = tau;
  return t;
}

std::string name_of(SpatialScheme s, TimeIntegrator t) { return to_string(s) + "+" + to_string(t); }

// Records a number both in the gtest XML (RecordProperty) and on stdout, so CI logs show observed accuracy.
void record(const std::string& key, double value) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
  std::cout << "[ measured ] " << key << " = " << value << "\n";
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// ---------------------------------------------------------------------------------------------------------------
// 1. Isotropic motion: V(x, tau) = max(|x - c| - a tau, 0) - r.

template <int N>
struct IsotropicCase {
  double speed = 0.7;
  double radius = 0.3;
  std::array<double, N> center{};
  double tau = 0.5;

  Isotropic<N> system() const {
    Isotropic<N> s(speed, radius);
    s.center = center;
    return s;
  }
  double distance(const double* x) const {
    double s = 0;
    for (int i = 0; i < N; ++i) s += (x[i] - center[i]) * (x[i] - center[i]);
    return std::sqrt(s);
  }
  // The exact value. Inside |x - c| < a tau it is flat (-r), not |x - c| - r - a tau.
  double exact(const double* x, double t) const { return std::max(distance(x) - speed * t, 0.0) - radius; }
};

template <int N>
IsotropicCase<N> default_isotropic_case() {
  IsotropicCase<N> c;
  // Off the grid nodes and away from the origin, so no node sits on the cone's tip and nothing is symmetric by accident.
  const std::array<double, 3> offset{0.13, -0.11, 0.07};
  for (int i = 0; i < N; ++i) c.center[i] = offset[i];
  return c;
}

// Error statistics against the closed form. The closed form has a kink on |x - c| = a tau (slope 0 inside, 1
// outside) that moves with the characteristics: a contact discontinuity of the gradient. Lax-Friedrichs dissipation
// smears it over a width ~ sqrt(nu tau) with nu ~ a dx / 2 for a first-order scheme, which is wider than any fixed
// number of cells as dx -> 0 (the error in cells next to the kink grows like dx^-1/2). So:
//   band: nodes with |x - c| > a tau + band_width: the accuracy criterion (error < 1.5 cells). band_width is two
//         cells, plus the smear width sqrt(a tau dx) for upwind1;
//   far:  nodes with |x - c| > a tau + 0.15 (a fixed distance): the order of convergence, free of the kink.
struct ErrorStats {
  double band_max = 0.0, band_mean = 0.0, far_max = 0.0, two_cell_max = 0.0;
  std::int64_t band_nodes = 0, far_nodes = 0;
};

constexpr double kFarDistance = 0.15;

double band_width(SpatialScheme space, double a, double tau, double dx) {
  return 2.0 * dx + (space == SpatialScheme::upwind1 ? std::sqrt(a * tau * dx) : 0.0);
}

template <int N>
ErrorStats isotropic_error(const Grid& grid, const IsotropicCase<N>& c, const std::vector<float>& v, double t,
                           SpatialScheme space) {
  ErrorStats e;
  double sum = 0.0;
  std::array<double, kMaxDims> x{};
  const double dx = grid.spacing(0), band = band_width(space, c.speed, t, dx);
  for (Index k = 0; k < grid.size(); ++k) {
    grid.state(k, x.data());
    const double beyond = c.distance(x.data()) - c.speed * t;  // distance outside the kink
    const double err = std::fabs(v[k] - c.exact(x.data(), t));
    if (beyond > 2.0 * dx) e.two_cell_max = std::max(e.two_cell_max, err);
    if (beyond > band) {
      e.band_max = std::max(e.band_max, err);
      sum += err;
      ++e.band_nodes;
    }
    if (beyond > kFarDistance) {
      e.far_max = std::max(e.far_max, err);
      ++e.far_nodes;
    }
  }
  e.band_mean = e.band_nodes ? sum / static_cast<double>(e.band_nodes) : 0.0;
  return e;
}

template <int N>
SolveResult solve_isotropic(const Grid& grid, const IsotropicCase<N>& c, ProblemMode mode, const SolverSettings& s,
                            const TimeSettings& t) {
  const auto sys = c.system();
  ReachabilityProblem p;
  p.mode = mode;
  p.target = sample(grid, [&](const double* x) { return sys.target(x); });
  return solve(grid, sys, p, s, t);
}

// Radius of the zero level of V along `rays` directions (2D: in the plane; 3D: in the three coordinate planes),
// found by bisection of the multilinear interpolant; returns the largest deviation from `expected`.
template <int N>
double zero_level_deviation(const Grid& grid, const IsotropicCase<N>& c, const std::vector<float>& v,
                            double expected, int rays) {
  const ValueInterpolator interp(grid, v);
  double worst = 0.0;
  for (int plane = 0; plane < (N == 2 ? 1 : 3); ++plane) {
    const int d0 = plane, d1 = (plane + 1) % N;
    for (int k = 0; k < rays; ++k) {
      const double phi = 2.0 * kPi * (k + 0.37) / rays;
      auto value_at = [&](double s) {
        double x[N];
        for (int i = 0; i < N; ++i) x[i] = c.center[i];
        x[d0] += s * std::cos(phi);
        x[d1] += s * std::sin(phi);
        return interp.value(x);
      };
      double lo = c.speed * c.tau + 2.0 * grid.spacing(0), hi = expected + 0.2;
      EXPECT_LT(value_at(lo), 0.0f);
      EXPECT_GT(value_at(hi), 0.0f);
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (value_at(mid) <= 0.0f ? lo : hi) = mid;
      }
      worst = std::max(worst, std::fabs(0.5 * (lo + hi) - expected));
    }
  }
  return worst;
}

struct SchemeCase {
  SpatialScheme space;
  TimeIntegrator time;
  double min_far_ratio;   // the far max error must shrink at least this much when dx halves
  double min_mean_ratio;  // ... and the mean error over the band
};

// Observed (Release, this machine): far ratios 2.1 / 3.9 / 4.0 in 2D and 1.9 / 3.5 / 3.8 in 3D; mean ratios
// 1.8 / 2.9 / 4.2 in 2D and 1.9 / 3.4 / 7 in 3D (upwind1 / eno2 / weno5). WENO5's far error is limited by the
// grid edge (the ghost extrapolation is linear), hence about second order there.
const std::vector<SchemeCase> kSchemes = {
    {SpatialScheme::upwind1, TimeIntegrator::rk1, 1.5, 1.5},
    {SpatialScheme::eno2, TimeIntegrator::rk2, 3.0, 2.3},
    {SpatialScheme::weno5, TimeIntegrator::rk3, 3.0, 3.0},
};

template <int N>
void check_isotropic(const SchemeCase& sc, ProblemMode mode, const int (&sizes)[2], int rays) {
  const auto c = default_isotropic_case<N>();
  ErrorStats stats[2];
  for (int level = 0; level < 2; ++level) {
    const Grid grid = box_grid(N, -1.0, 1.0, sizes[level]);
    const double dx = grid.spacing(0);
    const auto r = solve_isotropic(grid, c, mode, scheme(sc.space, sc.time), horizon(c.tau));
    ASSERT_NEAR(r.time_reached, c.tau, 1e-12);
    const auto e = isotropic_error(grid, c, r.values, c.tau, sc.space);
    ASSERT_GT(e.band_nodes, grid.size() / 2);
    ASSERT_GT(e.far_nodes, grid.size() / 2);
    EXPECT_LT(e.band_max, 1.5 * dx) << sizes[level] << " points";
    stats[level] = e;
    const double zero = zero_level_deviation(grid, c, r.values, c.radius + c.speed * c.tau, rays);
    EXPECT_LT(zero, sc.space == SpatialScheme::upwind1 ? 1.5 * dx : 0.25 * dx) << sizes[level] << " points";
    const std::string key = "iso" + std::to_string(N) + "d_" + to_string(sc.space) + "_" + to_string(mode) + "_n" +
                            std::to_string(sizes[level]);
    record(key + "_band_max_error_cells", e.band_max / dx);
    record(key + "_two_cell_band_max_error_cells", e.two_cell_max / dx);
    record(key + "_band_mean_error_cells", e.band_mean / dx);
    record(key + "_far_max_error", e.far_max);
    record(key + "_zero_level_error_cells", zero / dx);
  }
  const double far_ratio = stats[0].far_max / stats[1].far_max, mean_ratio = stats[0].band_mean / stats[1].band_mean;
  const std::string key = "iso" + std::to_string(N) + "d_" + to_string(sc.space) + "_" + to_string(mode);
  record(key + "_far_order", std::log2(far_ratio));
  record(key + "_mean_order", std::log2(mean_ratio));
  EXPECT_GT(far_ratio, sc.min_far_ratio) << "far max error " << stats[0].far_max << " -> " << stats[1].far_max;
  EXPECT_GT(mean_ratio, sc.min_mean_ratio) << "mean error " << stats[0].band_mean << " -> " << stats[1].band_mean;
}

TEST(SolverAnalytic, Isotropic2dMatchesClosedFormAndConverges) {
  const int sizes[2] = {41, 81};
  for (const auto& sc : kSchemes) {
    for (const ProblemMode mode : {ProblemMode::brs, ProblemMode::brt}) {
      SCOPED_TRACE(name_of(sc.space, sc.time) + " " + to_string(mode));
      check_isotropic<2>(sc, mode, sizes, 48);
    }
  }
}

TEST(SolverAnalytic, Isotropic3dMatchesClosedFormAndConverges) {
  const int sizes[2] = {31, 61};
  for (const auto& sc : kSchemes) {
    SCOPED_TRACE(name_of(sc.space, sc.time));
    check_isotropic<3>(sc, ProblemMode::brt, sizes, 24);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// 2. Double integrator, |u| <= 1: minimum time to a ball around the origin.

// The textbook minimum time to the origin (Bryson & Ho; Kirk, "Optimal Control Theory", 5.4), written out here
// independently of DoubleIntegrator::minimum_time.
double textbook_minimum_time(double x1, double x2) {
  if (x1 > -x2 * std::fabs(x2) / 2.0) return x2 + 2.0 * std::sqrt(x1 + x2 * x2 / 2.0);
  return -x2 + 2.0 * std::sqrt(-x1 + x2 * x2 / 2.0);
}

// One time-optimal path between two states: a u = first arc, then the opposite; z2 is the velocity at the switch.
struct BangBang {
  double time = kInf;
  double first_u = 0.0;
  double t1 = 0.0, t2 = 0.0;
};

// Minimum time from state x to state y with |u| <= 1. Pontryagin: the costate p2 is linear in time, so an optimal
// control is bang-bang with at most one switch; every switch state z lies on the u = -1 parabola through x
// (z1 + z2^2/2 = x1 + x2^2/2) and the u = +1 parabola through y (z1 - z2^2/2 = y1 - y2^2/2), or vice versa. The
// minimum over the feasible candidates (non-negative arc durations) is the exact two-point minimum time.
BangBang two_point_time(double x1, double x2, double y1, double y2) {
  BangBang best;
  const double eps = 1e-12;
  // u = -1 then u = +1.
  double q = (x1 + x2 * x2 / 2.0) - (y1 - y2 * y2 / 2.0);
  if (q >= 0.0) {
    for (const double z2 : {-std::sqrt(q), std::sqrt(q)}) {
      const double t1 = x2 - z2, t2 = y2 - z2;
      if (t1 >= -eps && t2 >= -eps && t1 + t2 < best.time) best = {t1 + t2, -1.0, std::max(t1, 0.0), std::max(t2, 0.0)};
    }
  }
  // u = +1 then u = -1.
  q = (y1 + y2 * y2 / 2.0) - (x1 - x2 * x2 / 2.0);
  if (q >= 0.0) {
    for (const double z2 : {-std::sqrt(q), std::sqrt(q)}) {
      const double t1 = z2 - x2, t2 = z2 - y2;
      if (t1 >= -eps && t2 >= -eps && t1 + t2 < best.time) best = {t1 + t2, 1.0, std::max(t1, 0.0), std::max(t2, 0.0)};
    }
  }
  return best;
}

// Largest |x1| and |x2| along a bang-bang path from x (to see whether it stays on the grid).
std::array<double, 2> path_extent(double x1, double x2, const BangBang& b) {
  std::array<double, 2> ext{std::fabs(x1), std::fabs(x2)};
  double p = x1, v = x2;
  for (int arc = 0; arc < 2; ++arc) {
    const double u = arc == 0 ? b.first_u : -b.first_u, t = arc == 0 ? b.t1 : b.t2;
    const double ts = -v / u;  // the velocity crosses zero: an extremum of x1
    if (ts > 0.0 && ts < t) ext[0] = std::max(ext[0], std::fabs(p + v * ts + u * ts * ts / 2.0));
    p += v * t + u * t * t / 2.0;
    v += u * t;
    ext[0] = std::max(ext[0], std::fabs(p));
    ext[1] = std::max(ext[1], std::fabs(v));
  }
  return ext;
}

// Minimum time to the ball |y| <= r: the path first touches the ball at a point of its boundary circle, so the time
// is the minimum of the two-point time over that circle (dense sampling, then golden-section refinement).
struct BallTime {
  double time = 0.0;
  std::array<double, 2> extent{};
  BangBang path;
};

BallTime ball_time(double x1, double x2, double r) {
  if (std::hypot(x1, x2) <= r) return {0.0, {std::fabs(x1), std::fabs(x2)}, {0.0, 1.0, 0.0, 0.0}};
  auto at = [&](double phi) { return two_point_time(x1, x2, r * std::cos(phi), r * std::sin(phi)); };
  const int samples = 720;
  double best_phi = 0.0, best = kInf;
  for (int k = 0; k < samples; ++k) {
    const double phi = 2.0 * kPi * k / samples;
    const double t = at(phi).time;
    if (t < best) best = t, best_phi = phi;
  }
  double a = best_phi - 2.0 * kPi / samples, b = best_phi + 2.0 * kPi / samples;
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int it = 0; it < 40; ++it) {
    const double m1 = b - g * (b - a), m2 = a + g * (b - a);
    if (at(m1).time < at(m2).time) {
      b = m2;
    } else {
      a = m1;
    }
  }
  BangBang bb = at(0.5 * (a + b));
  if (!(bb.time <= best)) bb = at(best_phi);
  return {bb.time, path_extent(x1, x2, bb), bb};
}

// The state after following a bang-bang path for time t.
std::array<double, 2> follow(double x1, double x2, const BangBang& b, double t) {
  double p = x1, v = x2;
  for (int arc = 0; arc < 2; ++arc) {
    const double u = arc == 0 ? b.first_u : -b.first_u;
    const double s = std::clamp(t - (arc == 0 ? 0.0 : b.t1), 0.0, arc == 0 ? b.t1 : b.t2);
    p += v * s + u * s * s / 2.0;
    v += u * s;
  }
  return {p, v};
}

TEST(SolverAnalytic, DoubleIntegratorMinimumTimeClosedFormIsTheTextbookOne) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 2000; ++k) {
    const double x1 = u(rng), x2 = u(rng);
    const double book = textbook_minimum_time(x1, x2);
    EXPECT_NEAR(DoubleIntegrator::minimum_time(x1, x2), book, 1e-12) << x1 << ", " << x2;
    // The two-arc construction to the origin is an independent derivation of the same number.
    EXPECT_NEAR(two_point_time(x1, x2, 0.0, 0.0).time, book, 1e-9) << x1 << ", " << x2;
    // Scaling: with |u| <= a, y = x / a is a unit-bound double integrator over the same time, so T_a(x) = T_1(x / a).
    const double a = 2.5;
    EXPECT_NEAR(DoubleIntegrator::minimum_time(x1, x2, a), textbook_minimum_time(x1 / a, x2 / a), 1e-9);
  }
  // The ball time used as truth below: its path is feasible (it ends on the ball's boundary and touches it first
  // there), it is no later than the time to the origin, and no earlier than that minus the largest time from a point
  // of the ball to the origin.
  const double r = 0.1;
  double worst_origin_time_in_ball = 0.0;
  for (int k = 0; k < 3600; ++k) {
    const double phi = 2 * kPi * k / 3600.0;
    for (const double s : {0.5 * r, r}) {
      worst_origin_time_in_ball = std::max(worst_origin_time_in_ball, textbook_minimum_time(s * std::cos(phi), s * std::sin(phi)));
    }
  }
  for (int k = 0; k < 300; ++k) {
    const double x1 = u(rng), x2 = u(rng);
    const auto bt = ball_time(x1, x2, r);
    if (std::hypot(x1, x2) <= r) continue;
    const auto end = follow(x1, x2, bt.path, bt.time);
    EXPECT_NEAR(std::hypot(end[0], end[1]), r, 1e-9) << x1 << ", " << x2;
    for (int j = 0; j < 200; ++j) {
      const auto y = follow(x1, x2, bt.path, bt.time * j / 200.0);
      EXPECT_GT(std::hypot(y[0], y[1]), r - 1e-9) << x1 << ", " << x2 << " enters the ball before " << bt.time;
    }
    const double t0 = textbook_minimum_time(x1, x2);
    EXPECT_LE(bt.time, t0 + 1e-9);
    EXPECT_GE(bt.time, t0 - worst_origin_time_in_ball - 1e-9);
  }
  // Textbook values: from rest at distance d the time is 2 sqrt(d); from the switching curve it is |x2|.
  EXPECT_NEAR(DoubleIntegrator::minimum_time(1.0, 0.0), 2.0, 1e-12);
  EXPECT_NEAR(DoubleIntegrator::minimum_time(-0.25, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(DoubleIntegrator::minimum_time(0.5, -1.0), 1.0, 1e-12);
  EXPECT_NEAR(DoubleIntegrator::minimum_time(-0.5, 1.0), 1.0, 1e-12);
}

TEST(SolverAnalytic, DoubleIntegratorBrtZeroLevelIsTheMinimumTime) {
  const double L = 2.0, r = 0.1, tau_max = 2.0, save = 0.05;
  const Grid grid = box_grid(2, -L, L, 161);
  const double dx = grid.spacing(0);
  const DoubleIntegrator sys(1.0, r);
  ReachabilityProblem p;
  p.mode = ProblemMode::brt;
  p.target = sample(grid, [&](const double* x) { return sys.target(x); });
  TimeSettings t = horizon(tau_max);
  t.save_interval = save;
  t.keep_slices = true;

  // Exact minimum time to the ball at every node, and whether its optimal path stays two cells inside the grid
  // (the analytic problem has no walls; paths that leave the grid are not the grid's problem).
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> truth(grid.size());
  std::vector<char> inside(grid.size());
#pragma omp parallel for schedule(dynamic, 64)
  for (Index k = 0; k < grid.size(); ++k) {
    double x[2];
    grid.state(k, x);
    const auto bt = ball_time(x[0], x[1], r);
    truth[k] = bt.time;
    inside[k] = bt.extent[0] <= L - 2 * dx && bt.extent[1] <= L - 2 * dx;
  }
  record("double_integrator_truth_seconds", seconds_since(start));

  for (const auto& sc : {SchemeCase{SpatialScheme::eno2, TimeIntegrator::rk2, 0, 0}, SchemeCase{SpatialScheme::weno5, TimeIntegrator::rk3, 0, 0}}) {
    SCOPED_TRACE(name_of(sc.space, sc.time));
    const auto res = solve(grid, sys, p, scheme(sc.space, sc.time), t);
    ASSERT_EQ(res.slices.size(), static_cast<std::size_t>(std::lround(tau_max / save)) + 1);
    for (std::size_t s = 0; s < res.slice_times.size(); ++s) ASSERT_NEAR(res.slice_times[s], s * save, 1e-9);

    // Sign at a few horizons, away from the zero level by a few cells' travel time (speed ~ 1 near the target:
    // one cell ~ dx seconds) and the error of the ball-time computation.
    const double margin = 3.0 * dx;
    for (const double tau : {0.5, 1.0, 1.5, 2.0}) {
      const auto& v = res.slices[static_cast<std::size_t>(std::lround(tau / save))];
      std::int64_t agree = 0, total = 0, in_agree = 0, in_total = 0;
      for (Index k = 0; k < grid.size(); ++k) {
        if (!inside[k]) continue;
        if (truth[k] < tau - margin) {
          ++in_total;
          in_agree += v[k] < 0.0f;
        } else if (truth[k] > tau + margin) {
          ++total;
          agree += v[k] > 0.0f;
        }
      }
      ASSERT_GT(in_total, 50);
      ASSERT_GT(total, 50);
      const double in_rate = double(in_agree) / in_total, out_rate = double(agree) / total;
      const std::string key = "double_integrator_" + to_string(sc.space) + "_tau" + std::to_string(tau).substr(0, 3);
      record(key + "_inside_agreement", in_rate);
      record(key + "_outside_agreement", out_rate);
      EXPECT_GE(in_rate, 0.97) << "tau " << tau << ": " << in_agree << " / " << in_total << " nodes with T < tau";
      EXPECT_GE(out_rate, 0.97) << "tau " << tau << ": " << agree << " / " << total << " nodes with T > tau";
    }

    // Zero-crossing time of V at each node (linear in time between saved slices) against the exact time.
    double sum = 0.0, worst = 0.0;
    std::int64_t count = 0, large = 0;
    for (Index k = 0; k < grid.size(); ++k) {
      if (!inside[k] || truth[k] < 0.2 || truth[k] > tau_max - 0.2) continue;
      double crossing = kInf;
      for (std::size_t s = 1; s < res.slices.size(); ++s) {
        const double a = res.slices[s - 1][k], b = res.slices[s][k];
        if (a > 0.0 && b <= 0.0) {
          crossing = res.slice_times[s - 1] + save * a / (a - b);
          break;
        }
      }
      const double err = std::isfinite(crossing) ? std::fabs(crossing - truth[k]) : tau_max;
      sum += err;
      worst = std::max(worst, err);
      large += err > 0.1;
      ++count;
    }
    ASSERT_GT(count, 1000);
    const double mean = sum / count;
    record("double_integrator_" + to_string(sc.space) + "_crossing_time_mean_abs_error", mean);
    record("double_integrator_" + to_string(sc.space) + "_crossing_time_max_abs_error", worst);
    record("double_integrator_" + to_string(sc.space) + "_crossing_time_fraction_over_0.1s", double(large) / count);
    // Observed: mean 0.047 s (eno2) and 0.021 s (weno5) with dx = 0.025, both converging under refinement (eno2
    // 0.22 / 0.053 / 0.018 s at 81 / 161 / 321 points). The largest errors sit where the optimal path grazes the
    // target ball (the crossing time is ill-conditioned there) and along the switching curve, where the minimum time
    // is only Hoelder-1/2 continuous.
    EXPECT_LT(mean, 3.0 * dx) << count << " nodes";
    EXPECT_LT(double(large) / count, 0.03);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// 3. SIG 1v1 reach-avoid game against the Apollonius circle.

struct Apollonius {
  double margin = -kInf;  // max over P in dest of |P - pD| / vD - |P - pA| / vA (seconds)
  double px = 0, py = 0;  // the maximiser
};

Apollonius apollonius(const SigGameParams& g, double ax, double ay, double dx_, double dy_) {
  Apollonius best;
  const int n = 41;
  for (const auto& rect : g.destinations) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double px = rect.x_min + (rect.x_max - rect.x_min) * i / (n - 1);
        const double py = rect.y_min + (rect.y_max - rect.y_min) * j / (n - 1);
        const double m = std::hypot(px - dx_, py - dy_) / g.defender_speed - std::hypot(px - ax, py - ay) / g.attacker_speed;
        if (m > best.margin) best = {m, px, py};
      }
    }
  }
  return best;
}

struct SigAgreement {
  std::int64_t attacker_total = 0, attacker_agree = 0;
  std::int64_t defender_total = 0, defender_agree = 0;
  std::int64_t excluded_wall = 0;
};

SigAgreement sig_agreement(const SigGameParams& g, double horizon_s, const Grid& grid, const std::vector<float>& v,
                           int samples, unsigned seed) {
  const ValueInterpolator interp(grid, v);
  const double cell = grid.spacing(0);
  const double va = g.attacker_speed, vd = g.defender_speed, rc = g.capture_radius;
  const double lam = va / vd;
  // Two grid cells of the attacker's travel time, plus the capture radius' worth of the defender's.
  const double margin = 2.0 * cell / va + rc / vd;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(grid.lo(0), grid.hi(0));
  SigAgreement out;
  for (int n = 0; n < samples; ++n) {
    const double s[4] = {u(rng), u(rng), u(rng), u(rng)};
    const double ax = s[0], ay = s[1], dx_ = s[2], dy_ = s[3];
    if (signed_distance(g.destinations, ax, ay) <= 2 * cell) continue;  // already (nearly) in the destination
    if (std::hypot(ax - dx_, ay - dy_) <= rc + 2 * cell) continue;    // already (nearly) captured
    const auto ap = apollonius(g, ax, ay, dx_, dy_);
    if (std::fabs(ap.margin) <= margin) continue;
    const float value = interp.value(s);
    if (ap.margin > 0.0) {
      // The attacker wins by running straight to P at full speed: at every point Q of the segment the defender is
      // at least |Q - pD| - vD |Q - pA| / vA away. Require that clearance to exceed the capture radius too.
      double clearance = kInf;
      for (int k = 0; k <= 200; ++k) {
        const double qx = ax + (ap.px - ax) * k / 200.0, qy = ay + (ap.py - ay) * k / 200.0;
        clearance = std::min(clearance, std::hypot(qx - dx_, qy - dy_) - vd * std::hypot(qx - ax, qy - ay) / va);
      }
      if (clearance <= rc + 2 * cell * vd / va) continue;
      // ... and the attacker must get there well within the horizon.
      if (std::hypot(ap.px - ax, ap.py - ay) / va > horizon_s - 0.3) continue;
      ++out.attacker_total;
      out.attacker_agree += value < 0.0f;
    } else {
      // The defender wins (it reaches every destination point first; it intercepts on the Apollonius circle).
      // Its intercept point is the point of the attacker's dominance disc closest to the destination: the analytic
      // game has no walls, so where that point lies outside the grid the defender's strategy leaves it; exclude.
      const double cx = (ax - lam * lam * dx_) / (1 - lam * lam), cy = (ay - lam * lam * dy_) / (1 - lam * lam);
      const double rho = lam * std::hypot(ax - dx_, ay - dy_) / (1 - lam * lam);
      double best = kInf, ix = 0, iy = 0;
      for (const auto& rect : g.destinations) {
        const double qx = std::clamp(cx, rect.x_min, rect.x_max), qy = std::clamp(cy, rect.y_min, rect.y_max);
        const double d = std::hypot(qx - cx, qy - cy);
        if (d > 0.0 && d < best) best = d, ix = cx + (qx - cx) * rho / d, iy = cy + (qy - cy) * rho / d;
      }
      if (std::fabs(ix) > grid.hi(0) || std::fabs(iy) > grid.hi(1)) {
        ++out.excluded_wall;
        continue;
      }
      ++out.defender_total;
      out.defender_agree += value > 0.0f;
    }
  }
  return out;
}

void check_sig_game(const SigGameParams& g, const std::string& label) {
  const Sig1v1 sys(g);
  const Grid grid = box_grid(4, -1.0, 1.0, 31);
  ReachabilityProblem p;
  p.mode = ProblemMode::reach_avoid;
  p.target = sample(grid, [&](const double* x) { return sys.target(x); });
  p.avoid = sample(grid, [&](const double* x) { return sys.avoid(x); });
  const double tau = 3.0;
  const auto res = solve(grid, sys, p, scheme(SpatialScheme::eno2, TimeIntegrator::rk2), horizon(tau));
  record("sig_" + label + "_solve_seconds", res.seconds);
  // V = min over strategies of max(l(end), max g) can never fall below min l (the centre of the destination).
  const float lowest = *std::min_element(res.values.begin(), res.values.end());
  const float lowest_l = *std::min_element(p.target.begin(), p.target.end());
  record("sig_" + label + "_lowest_value_below_min_l_cells", (lowest_l - lowest) / grid.spacing(0));
  EXPECT_GE(lowest, lowest_l - 0.5 * grid.spacing(0));
  const auto a = sig_agreement(g, tau, grid, res.values, 6000, 2024);
  const double ra = double(a.attacker_agree) / a.attacker_total, rd = double(a.defender_agree) / a.defender_total;
  record("sig_" + label + "_attacker_states", a.attacker_total);
  record("sig_" + label + "_attacker_agreement", ra);
  record("sig_" + label + "_defender_states", a.defender_total);
  record("sig_" + label + "_defender_agreement", rd);
  record("sig_" + label + "_excluded_intercept_outside", a.excluded_wall);
  ASSERT_GT(a.attacker_total, 100);
  ASSERT_GT(a.defender_total, 100);
  EXPECT_GE(ra, 0.97) << a.attacker_agree << " / " << a.attacker_total << " attacker-wins states have V < 0";
  EXPECT_GE(rd, 0.97) << a.defender_agree << " / " << a.defender_total << " defender-wins states have V > 0";
}

TEST(SolverAnalytic, SigGameMatchesApolloniusDefaults) {
  check_sig_game(SigGameParams{}, "defaults");
}

TEST(SolverAnalytic, SigGameMatchesApolloniusOtherSpeedsAndDestination) {
  SigGameParams g;
  g.attacker_speed = 0.8;
  g.defender_speed = 1.2;
  g.capture_radius = 0.1;
  g.destinations = {{-0.5, -0.2, 0.3, 0.7}};
  check_sig_game(g, "other");
}

// ---------------------------------------------------------------------------------------------------------------
// 4. Periodic dimensions.

// (theta, s) or (s, theta): theta' = w u (|u| <= 1), s' = v cos(theta). Symmetric under theta -> -theta.
template <int kTheta>
struct TurnAndDrift {
  static constexpr int kStateDim = 2, kControlDim = 1, kDisturbanceDim = 0;
  float w = 1.0f, v = 0.8f;
  InputSet<1> control_set = InputSet<1>::symmetric_box({1.0f});
  InputSet<0> disturbance_set;
  Objective control_objective = Objective::minimize;
  void dynamics(const float* x, float* f, float* G, float*) const {
    constexpr int kS = 1 - kTheta;
    f[kTheta] = 0.0f;
    f[kS] = v * std::cos(x[kTheta]);
    G[kTheta] = w;
    G[kS] = 0.0f;
  }
};

// Angle difference wrapped into [-pi, pi).
double wrap(double a) { return a - 2 * kPi * std::floor((a + kPi) / (2 * kPi)); }

Grid cylinder(int theta_dim, int n_theta, int n_s, double s_half) {
  GridSpec g;
  g.lo = {0.0, 0.0};
  g.hi = {0.0, 0.0};
  g.points = {0, 0};
  g.periodic = {false, false};
  g.lo[theta_dim] = 0.0;
  g.hi[theta_dim] = 2 * kPi;
  g.points[theta_dim] = n_theta;
  g.periodic[theta_dim] = true;
  g.lo[1 - theta_dim] = -s_half;
  g.hi[1 - theta_dim] = s_half;
  g.points[1 - theta_dim] = n_s;
  return Grid(g);
}

TEST(SolverAnalytic, PeriodicIsotropicMatchesClosedFormOnACylinder) {
  // Isotropic motion on the flat cylinder S^1 x [-2, 2]: V = max(d - a tau, 0) - r with d the geodesic distance
  // (the wrapped angle difference), across the seam.
  const double a = 1.0, r = 0.4, tau = 0.8, theta_c = 0.05, s_c = 0.2;
  for (const int theta_dim : {0, 1}) {
    for (const auto& sc : {SchemeCase{SpatialScheme::eno2, TimeIntegrator::rk2, 0, 0}, SchemeCase{SpatialScheme::weno5, TimeIntegrator::rk3, 0, 0}}) {
      SCOPED_TRACE(name_of(sc.space, sc.time) + " theta in dimension " + std::to_string(theta_dim));
      const Grid grid = cylinder(theta_dim, 64, 41, 2.0);
      const double dt = grid.spacing(theta_dim), ds = grid.spacing(1 - theta_dim), cell = std::max(dt, ds);
      auto dist = [&](const double* x) { return std::hypot(wrap(x[theta_dim] - theta_c), x[1 - theta_dim] - s_c); };
      const Isotropic<2> sys(a, r);
      ReachabilityProblem p;
      p.mode = ProblemMode::brt;
      p.target = sample(grid, [&](const double* x) { return dist(x) - r; });
      const auto res = solve(grid, sys, p, scheme(sc.space, sc.time), horizon(tau));
      double worst = 0.0, worst_seam = 0.0;
      std::int64_t nodes = 0, seam_nodes = 0;
      for (Index k = 0; k < grid.size(); ++k) {
        double x[2];
        grid.state(k, x);
        const double d = dist(x);
        // Away from the flat core, and from the antipodal cut line (a concave kink, where two images of the target meet).
        if (d <= a * tau + 2 * cell || std::fabs(wrap(x[theta_dim] - theta_c)) >= kPi - 2 * dt) continue;
        const double err = std::fabs(res.values[k] - (std::max(d - a * tau, 0.0) - r));
        worst = std::max(worst, err);
        ++nodes;
        if (x[theta_dim] > 2 * kPi - 1.5 || x[theta_dim] < 1.5) {  // within reach of the seam
          worst_seam = std::max(worst_seam, err);
          ++seam_nodes;
        }
      }
      ASSERT_GT(seam_nodes, 100);
      record("cylinder_" + to_string(sc.space) + "_theta" + std::to_string(theta_dim) + "_max_error_cells", worst / cell);
      EXPECT_LT(worst, 1.5 * cell) << nodes << " nodes";
      EXPECT_LT(worst_seam, 1.5 * cell) << seam_nodes << " nodes near the seam";
    }
  }
}

template <int kTheta>
void check_mirror_symmetry(SpatialScheme space, TimeIntegrator time) {
  const int n_theta = 72, n_s = 41;
  const Grid grid = cylinder(kTheta, n_theta, n_s, 1.5);
  const double dth = grid.spacing(kTheta);
  const TurnAndDrift<kTheta> sys;
  // Target centred on the seam (theta = 0), built from the integer angle index so that node i and node n - i get
  // bit-identical targets: its mirror image is itself.
  ReachabilityProblem p;
  p.mode = ProblemMode::brt;
  p.target.resize(grid.size());
  for (Index k = 0; k < grid.size(); ++k) {
    int m[2];
    grid.unflatten(k, m);
    const int i = m[kTheta];
    const double th = std::min(i, n_theta - i) * dth;
    const double s = grid.coordinate(1 - kTheta, m[1 - kTheta]);
    p.target[k] = static_cast<float>(std::hypot(th, s - 0.5) - 0.3);
  }
  const auto res = solve(grid, sys, p, scheme(space, time), horizon(1.5));
  double worst = 0.0, spread = 0.0;
  for (Index k = 0; k < grid.size(); ++k) {
    int m[2];
    grid.unflatten(k, m);
    int mirror[2] = {m[0], m[1]};
    mirror[kTheta] = (n_theta - m[kTheta]) % n_theta;
    worst = std::max(worst, double(std::fabs(res.values[k] - res.values[grid.flat(mirror)])));
    spread = std::max(spread, double(std::fabs(res.values[k] - p.target[k])));
  }
  // The value moved (the problem is not trivial) ...
  EXPECT_GT(spread, 0.5);
  // ... and V(eps) == V(2 pi - eps) up to float rounding (cos of mirrored float angles differs in the last bit).
  record("mirror_" + to_string(space) + "_theta" + std::to_string(kTheta) + "_max_asymmetry", worst);
  EXPECT_LT(worst, 1e-4);
  // The first ring of nodes on either side of the seam in particular.
  for (int j = 0; j < n_s; ++j) {
    int a[2], b[2];
    a[kTheta] = 1, b[kTheta] = n_theta - 1;
    a[1 - kTheta] = b[1 - kTheta] = j;
    EXPECT_NEAR(res.values[grid.flat(a)], res.values[grid.flat(b)], 1e-4) << "s index " << j;
  }
}

TEST(SolverAnalytic, PeriodicMirrorSymmetryAcrossTheSeam) {
  for (const auto& [space, time] : {std::pair{SpatialScheme::eno2, TimeIntegrator::rk2}, std::pair{SpatialScheme::weno5, TimeIntegrator::rk3}}) {
    SCOPED_TRACE(name_of(space, time));
    check_mirror_symmetry<0>(space, time);
    check_mirror_symmetry<1>(space, time);
  }
}

TEST(SolverAnalytic, PeriodicWholeCellShiftAcrossTheSeamShiftsTheValue) {
  // Isotropic dynamics do not depend on the angle: rotating the target by a whole number of cells must rotate the
  // value by the same number of cells, exactly, even when the rotation moves the target across the seam.
  const int n_theta = 60, n_s = 33, shift = 9;
  for (const int theta_dim : {0, 1}) {
    for (const auto& [space, time] : {std::pair{SpatialScheme::eno2, TimeIntegrator::rk2}, std::pair{SpatialScheme::weno5, TimeIntegrator::rk3}}) {
      SCOPED_TRACE(name_of(space, time) + " theta in dimension " + std::to_string(theta_dim));
      const Grid grid = cylinder(theta_dim, n_theta, n_s, 1.5);
      const Isotropic<2> sys(1.0, 0.3);
      // Target 1 centred at theta index 54.5 (west of the seam): rotated by 9 cells it straddles the seam at 3.5.
      const double c1 = 54.5 * grid.spacing(theta_dim);
      ReachabilityProblem p1;
      p1.mode = ProblemMode::brt;
      p1.target = sample(grid, [&](const double* x) {
        return std::hypot(wrap(x[theta_dim] - c1), x[1 - theta_dim] + 0.2) - 0.3;
      });
      auto rotated = [&](const std::vector<float>& v) {
        std::vector<float> out(v.size());
        for (Index k = 0; k < grid.size(); ++k) {
          int m[2];
          grid.unflatten(k, m);
          m[theta_dim] = (m[theta_dim] + shift) % n_theta;
          out[grid.flat(m)] = v[k];
        }
        return out;
      };
      ReachabilityProblem p2 = p1;
      p2.target = rotated(p1.target);
      const auto r1 = solve(grid, sys, p1, scheme(space, time), horizon(1.0));
      const auto r2 = solve(grid, sys, p2, scheme(space, time), horizon(1.0));
      const auto expected = rotated(r1.values);
      double worst = 0.0;
      for (Index k = 0; k < grid.size(); ++k) worst = std::max(worst, double(std::fabs(r2.values[k] - expected[k])));
      record("shift_" + to_string(space) + "_theta" + std::to_string(theta_dim) + "_max_difference", worst);
      EXPECT_LE(worst, 1e-6);
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// 5. Dissipation bounds dominate the slope of the Hamiltonian.

// |dH/dp_i| <= alpha_i(x) for all p. A central difference quotient of a Lipschitz function is an average of its
// derivative over the step, so it is bounded by alpha_i for *any* step: small steps probe the slope at p, large
// ones keep float rounding of H (a sum of terms of size up to alpha_j |p_j|) small against the bound.
template <class S, class StateSampler>
void check_dissipation(const S& sys, const std::string& label, StateSampler&& draw, int trials = 400) {
  constexpr int N = S::kStateDim;
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  double worst_ratio = 0.0;  // max |slope| / alpha over the checks whose rounding tolerance is below 0.1% of alpha
  for (int trial = 0; trial < trials; ++trial) {
    float x[N], p[N], alpha[N];
    draw(rng, x);
    // Gradients of mixed scales; some components exactly zero (the non-smooth points of |c| and of the box optimum).
    const double scale = std::pow(10.0, std::uniform_real_distribution<double>(-2.0, 2.0)(rng));
    for (int i = 0; i < N; ++i) p[i] = static_cast<float>(scale * normal(rng));
    if (trial % 5 == 0) p[trial / 5 % N] = 0.0f;
    dissipation_bounds(sys, x, alpha);
    // H's float rounding scales with the terms it sums, which the velocity bound measures: a tighter closed form
    // (the quadrotor's cancelling torques) does not make those terms smaller.
    float velocity_bound[N];
    generic_dissipation_bounds(sys, x, velocity_bound);
    double pnorm = 0.0, size = 0.0;
    for (int i = 0; i < N; ++i) {
      ASSERT_TRUE(std::isfinite(alpha[i]) && alpha[i] >= 0.0f) << label << " alpha_" << i;
      pnorm += double(p[i]) * p[i];
      size += double(velocity_bound[i]) * std::fabs(p[i]);
    }
    pnorm = std::sqrt(pnorm);
    for (int i = 0; i < N; ++i) {
      for (const double relative : {1e-3, 3e-2, 1.0}) {
        const double h = relative * std::max(pnorm, 1e-3);
        float pp[N], pm[N];
        std::copy(p, p + N, pp);
        std::copy(p, p + N, pm);
        pp[i] = static_cast<float>(p[i] + h);
        pm[i] = static_cast<float>(p[i] - h);
        const double step = double(pp[i]) - double(pm[i]);  // the step actually taken in float
        const double hp = hamiltonian(sys, x, pp), hm = hamiltonian(sys, x, pm);
        const double slope = (hp - hm) / step;
        const double magnitude = size + velocity_bound[i] * h + std::max(std::fabs(hp), std::fabs(hm));
        const double tol = 1e-6 * alpha[i] + 32 * 6e-8 * magnitude / step + 1e-9;
        EXPECT_LE(std::fabs(slope), alpha[i] + tol)
            << label << ": dH/dp_" << i << " = " << slope << " > alpha = " << alpha[i] << " (trial " << trial
            << ", step " << step << ", rounding tolerance " << tol << ")";
        if (alpha[i] > 0 && tol < 1e-3 * alpha[i]) worst_ratio = std::max(worst_ratio, std::fabs(slope) / alpha[i]);
      }
    }
    // The closed forms, when a system has them: the same Hamiltonian as the generic form (the inner loop's
    // speed-up), and dissipation bounds never looser than the generic velocity bound (tighter ones, such as the
    // quadrotor's, are held to |dH/dp_i| above).
    if constexpr (HasClosedFormHamiltonian<S>) {
      EXPECT_NEAR(sys.hamiltonian(x, p), generic_hamiltonian(sys, x, p), 1e-5 * (1.0 + size)) << label;
    }
    if constexpr (HasClosedFormDissipation<S>) {
      float generic[N];
      generic_dissipation_bounds(sys, x, generic);
      for (int i = 0; i < N; ++i) EXPECT_LE(alpha[i], generic[i] + 1e-6 * (1.0 + generic[i])) << label;
    }
  }
  record("dissipation_" + label + "_max_slope_over_alpha", worst_ratio);
  // Not absurdly loose either: every system has a component whose bound is attained (a row without inputs, or a
  // gradient along an input direction), so some sampled slope comes close to it.
  EXPECT_GT(worst_ratio, 0.9) << label;
}

template <int N>
auto uniform_state(std::array<double, N> lo, std::array<double, N> hi) {
  return [lo, hi](std::mt19937& rng, float* x) {
    for (int i = 0; i < N; ++i) x[i] = static_cast<float>(std::uniform_real_distribution<double>(lo[i], hi[i])(rng));
  };
}

TEST(SolverAnalytic, DissipationBoundsDominateHamiltonianSlope) {
  SigGameParams sig;
  check_dissipation(Sig1v1(sig), "sig_1v1", uniform_state<4>({-1, -1, -1, -1}, {1, 1, 1, 1}));
  SigGameParams sig_box = sig;
  sig_box.defender_box = true;
  check_dissipation(Sig1v1(sig_box), "sig_1v1_box", uniform_state<4>({-1, -1, -1, -1}, {1, 1, 1, 1}));
  check_dissipation(Sig1v0(sig), "sig_1v0", uniform_state<2>({-1, -1}, {1, 1}));
  const DubinsGameParams dub;
  check_dissipation(Dubins1v0(dub), "dubins_1v0", uniform_state<3>({-1, -1, -kPi}, {1, 1, kPi}));
  check_dissipation(Dubins1v1(dub), "dubins_1v1",
                    uniform_state<6>({-1, -1, -kPi, -1, -1, -kPi}, {1, 1, kPi, 1, 1, kPi}));
  // Levels below, at and above 1, where the control's and the disturbance's torques cancel exactly.
  for (const double level : {0.0, 0.3, 1.0, 1.7}) {
    QuadrotorParams q;
    q.level = level;
    const std::string at = "_level" + std::to_string(level).substr(0, 3);
    check_dissipation(Quadrotor6d(q), "quadrotor_6d" + at,
                      uniform_state<6>({-1.2, -1.2, -kPi, -20, -20, -20}, {1.2, 1.2, kPi, 20, 20, 20}));
    check_dissipation(Quadrotor5d(q), "quadrotor_5d" + at,
                      uniform_state<5>({-1.2, -1.2, -20, -20, -20}, {1.2, 1.2, 20, 20, 20}));
  }
  check_dissipation(Air3d(Air3dParams{}), "air3d", uniform_state<3>({-20, -20, 0}, {20, 20, 2 * kPi}));
  check_dissipation(Plane4d(Plane4dParams{}), "plane4d", uniform_state<4>({-10, -10, 0, 6}, {10, 10, 2 * kPi, 12}));
  check_dissipation(Isotropic<2>(0.7, 0.3), "isotropic_2d", uniform_state<2>({-1, -1}, {1, 1}));
  check_dissipation(Isotropic<3>(1.3, 0.3), "isotropic_3d", uniform_state<3>({-1, -1, -1}, {1, 1, 1}));
  check_dissipation(DoubleIntegrator(1.0, 0.05), "double_integrator", uniform_state<2>({-3, -3}, {3, 3}));
  check_dissipation(DoubleIntegrator(2.5, 0.05), "double_integrator_umax2.5", uniform_state<2>({-3, -3}, {3, 3}));
}

// A control and a disturbance pushing the same channel, as the quadrotor's torques do: x' = u + d, |u_i| <= a,
// |d_i| <= b < a (boxes, the control reaching a ball around c). Each coordinate moves at net speed a - b, so
//   V(x, t) = | (max(|x_i - c_i| - (a - b) t, 0))_i | - r.
// H = (b - a) sum_i |p_i| has Lipschitz constant a - b per dimension: the Lax-Friedrichs bound the quadrotor's
// closed form uses. Solved with it and with the velocity bound a + b, both must match the closed form; the
// Lipschitz bound takes (a + b) / (a - b) times fewer steps and smears less.
template <bool kLipschitzBound>
struct ContestedChannel {
  static constexpr int kStateDim = 2, kControlDim = 2, kDisturbanceDim = 2;
  InputSet<2> control_set = InputSet<2>::symmetric_box({1.0f, 1.0f});
  InputSet<2> disturbance_set = InputSet<2>::symmetric_box({0.6f, 0.6f});
  Objective control_objective = Objective::minimize;
  std::array<double, 2> center{0.07, -0.04};
  double radius = 0.3;

  HJARL_INLINE void dynamics(const float*, float* f, float* G, float* D) const {
    for (int i = 0; i < 2; ++i) {
      f[i] = 0.0f;
      for (int j = 0; j < 2; ++j) G[i * 2 + j] = D[i * 2 + j] = i == j ? 1.0f : 0.0f;
    }
  }
  double target(const double* x) const { return std::hypot(x[0] - center[0], x[1] - center[1]) - radius; }
  void dissipation_bounds(const float*, float* alpha) const
    requires kLipschitzBound
  {
    for (int i = 0; i < 2; ++i) alpha[i] = std::fabs(control_set.hi[i] - disturbance_set.hi[i]);
  }
};

TEST(SolverAnalytic, LipschitzDissipationOfAContestedChannelMatchesTheClosedForm) {
  constexpr double a = 1.0, b = 0.6, tau = 0.5;
  const Grid grid = box_grid(2, -1.0, 1.0, 81);
  const double dx = grid.spacing(0);
  auto solve_with = [&](const auto& sys) {
    ReachabilityProblem p;
    p.mode = ProblemMode::brt;
    p.target = sample(grid, [&](const double* x) { return sys.target(x); });
    return solve(grid, sys, p, scheme(SpatialScheme::eno2, TimeIntegrator::rk2), horizon(tau));
  };
  const ContestedChannel<true> tight;
  const ContestedChannel<false> loose;
  const auto r_tight = solve_with(tight), r_loose = solve_with(loose);
  struct Errors {
    double max = 0.0, mean = 0.0;
  };
  // Nodes two cells beyond every kink line |x_i - c_i| = (a - b) tau and beyond the ball's offset corners.
  auto errors = [&](const std::vector<float>& v) {
    Errors e;
    std::int64_t n = 0;
    double x[2];
    for (Index k = 0; k < grid.size(); ++k) {
      grid.state(k, x);
      double beyond[2], squared = 0.0;
      for (int i = 0; i < 2; ++i) {
        const double off = std::fabs(x[i] - tight.center[i]) - (a - b) * tau;
        beyond[i] = std::fabs(off);
        squared += std::max(off, 0.0) * std::max(off, 0.0);
      }
      if (std::min(beyond[0], beyond[1]) < 2.0 * dx) continue;
      const double err = std::fabs(v[k] - (std::sqrt(squared) - tight.radius));
      e.max = std::max(e.max, err);
      e.mean += err;
      ++n;
    }
    EXPECT_GT(n, grid.size() / 2);
    e.mean /= static_cast<double>(n);
    return e;
  };
  const Errors e_tight = errors(r_tight.values), e_loose = errors(r_loose.values);
  record("contested_lipschitz_max_error_cells", e_tight.max / dx);
  record("contested_lipschitz_mean_error_cells", e_tight.mean / dx);
  record("contested_velocity_bound_max_error_cells", e_loose.max / dx);
  record("contested_velocity_bound_mean_error_cells", e_loose.mean / dx);
  EXPECT_LT(e_tight.max, 1.5 * dx);
  EXPECT_LT(e_loose.max, 1.5 * dx);
  EXPECT_LT(e_tight.mean, e_loose.mean);
  // CFL steps: cfl / sum_i alpha_i / dx = 0.75 dx / (2 (a - b)) against 0.75 dx / (2 (a + b)).
  EXPECT_EQ(r_tight.steps, static_cast<std::int64_t>(std::ceil(tau / (0.75 * dx / (2 * (a - b))) - 1e-9)));
  EXPECT_EQ(r_loose.steps, static_cast<std::int64_t>(std::ceil(tau / (0.75 * dx / (2 * (a + b))) - 1e-9)));
}

TEST(SolverAnalytic, RegistryBuildsTheSameHamiltoniansWithDefaults) {
  // Every registered name maps to the concrete type above with its documented defaults (so section 5 covers them).
  const std::vector<std::string> names = system_names();
  ASSERT_EQ(names.size(), 10u);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  auto compare = [&](const std::string& name, auto&& sys) {
    using S = std::decay_t<decltype(sys)>;
    constexpr int N = S::kStateDim;
    const auto model = make_system(name, nullptr);
    ASSERT_EQ(model->state_dim(), N) << name;
    for (int k = 0; k < 50; ++k) {
      float x[N], p[N];
      for (int i = 0; i < N; ++i) x[i] = u(rng), p[i] = u(rng);
      const float h = hamiltonian(sys, x, p);
      // Not bit-equal: the virtual call and the inlined template may contract multiply-adds differently.
      EXPECT_NEAR(model->hamiltonian(x, p), h, 1e-5f * (1.0f + std::fabs(h))) << name;
    }
  };
  compare("sig_1v1", Sig1v1(SigGameParams{}));
  compare("sig_1v0", Sig1v0(SigGameParams{}));
  compare("dubins_1v0", Dubins1v0(DubinsGameParams{}));
  compare("dubins_1v1", Dubins1v1(DubinsGameParams{}));
  compare("quadrotor_6d", Quadrotor6d(QuadrotorParams{}));
  compare("air3d", Air3d(Air3dParams{}));
  compare("plane4d", Plane4d(Plane4dParams{}));
  compare("isotropic_2d", Isotropic<2>(1.0, 0.5));
  compare("isotropic_3d", Isotropic<3>(1.0, 0.5));
  compare("double_integrator", DoubleIntegrator(1.0, 0.05));
}

// ---------------------------------------------------------------------------------------------------------------
// 6. Time integration and the convergence stop.

TEST(SolverAnalytic, TimeIntegratorsAllConvergeToTheClosedForm) {
  // rk1, rk2 and rk3 with the second- and fifth-order spatial schemes: accurate and convergent (spatial error
  // dominates at cfl 0.75, so the orders are those of the spatial schemes).
  const auto c = default_isotropic_case<2>();
  for (const TimeIntegrator ti : {TimeIntegrator::rk1, TimeIntegrator::rk2, TimeIntegrator::rk3}) {
    for (const SpatialScheme space : {SpatialScheme::eno2, SpatialScheme::weno5}) {
      SCOPED_TRACE(name_of(space, ti));
      double errors[2];
      const int sizes[2] = {41, 81};
      for (int level = 0; level < 2; ++level) {
        const Grid grid = box_grid(2, -1.0, 1.0, sizes[level]);
        const auto r = solve_isotropic(grid, c, ProblemMode::brs, scheme(space, ti), horizon(c.tau));
        const auto e = isotropic_error(grid, c, r.values, c.tau, space);
        EXPECT_LT(e.band_max, 1.5 * grid.spacing(0));
        errors[level] = e.far_max;
      }
      record("time_" + to_string(space) + "_" + to_string(ti) + "_far_order", std::log2(errors[0] / errors[1]));
      EXPECT_GT(errors[0] / errors[1], 3.0) << errors[0] << " -> " << errors[1];
    }
  }
}

TEST(SolverAnalytic, TimeIntegratorsAtLargeCflStayAccurate) {
  // At cfl 1 forward Euler is at the edge of its stability; every scheme must still be accurate.
  const auto c = default_isotropic_case<2>();
  const Grid grid = box_grid(2, -1.0, 1.0, 81);
  for (const TimeIntegrator ti : {TimeIntegrator::rk1, TimeIntegrator::rk2, TimeIntegrator::rk3}) {
    SCOPED_TRACE(to_string(ti));
    const auto r = solve_isotropic(grid, c, ProblemMode::brt, scheme(SpatialScheme::eno2, ti, 1.0), horizon(c.tau));
    const auto e = isotropic_error(grid, c, r.values, c.tau, SpatialScheme::eno2);
    record("time_cfl1_" + to_string(ti) + "_band_max_error_cells", e.band_max / grid.spacing(0));
    EXPECT_LT(e.band_max, 1.5 * grid.spacing(0));
  }
}

TEST(SolverAnalytic, ConvergenceToleranceStopsASaturatedProblem) {
  // Isotropic reach on [-1, 1]^2: V = max(|x - c| - a tau, 0) - r becomes -r everywhere once a tau exceeds the
  // largest distance from c to a corner, and stops changing.
  auto c = default_isotropic_case<2>();
  const Grid grid = box_grid(2, -1.0, 1.0, 61);
  const double dx = grid.spacing(0);
  double far = 0.0;
  for (const double x : {-1.0, 1.0})
    for (const double y : {-1.0, 1.0}) far = std::max(far, std::hypot(x - c.center[0], y - c.center[1]));
  const double saturation = far / c.speed;  // ~2.3 s
  TimeSettings t = horizon(20.0);
  t.save_interval = 0.1;
  t.convergence_tolerance = 1e-4;
  for (const ProblemMode mode : {ProblemMode::brt, ProblemMode::brs}) {
    SCOPED_TRACE(to_string(mode));
    const auto r = solve_isotropic(grid, c, mode, scheme(SpatialScheme::eno2, TimeIntegrator::rk2), t);
    record("convergence_" + to_string(mode) + "_stop_time", r.time_reached);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(r.time_reached, t.horizon);
    // It cannot stop before the value saturates (the far corner still changes by a * 0.1 per interval) ...
    EXPECT_GE(r.time_reached, saturation - t.save_interval);
    // ... nor much after (a few intervals for the numerical tail).
    EXPECT_LE(r.time_reached, saturation + 1.0);
    // A whole number of save intervals.
    EXPECT_NEAR(r.time_reached / t.save_interval, std::round(r.time_reached / t.save_interval), 1e-6);
    double worst = 0.0;
    for (const float v : r.values) worst = std::max(worst, std::fabs(v + c.radius));
    record("convergence_" + to_string(mode) + "_saturated_error_cells", worst / dx);
    EXPECT_LT(worst, 0.5 * dx) << "the saturated value is -r everywhere";
  }
}

TEST(SolverAnalytic, ConvergenceToleranceDoesNotStopAProblemThatKeepsChanging) {
  // Same problem on a grid large enough that the value keeps changing up to the horizon.
  auto c = default_isotropic_case<2>();
  const Grid grid = box_grid(2, -4.0, 4.0, 81);
  TimeSettings t = horizon(2.0);
  t.save_interval = 0.1;
  t.convergence_tolerance = 1e-4;
  t.keep_slices = true;
  const auto r = solve_isotropic(grid, c, ProblemMode::brt, scheme(SpatialScheme::eno2, TimeIntegrator::rk2), t);
  EXPECT_FALSE(r.converged);
  EXPECT_NEAR(r.time_reached, t.horizon, 1e-9);
  EXPECT_EQ(r.slices.size(), 21u);
  const auto e = isotropic_error(grid, c, r.values, t.horizon, SpatialScheme::eno2);
  EXPECT_LT(e.band_max, 1.5 * grid.spacing(0));

  // A reach-avoid problem whose value keeps moving within the horizon too.
  ReachabilityProblem p;
  p.mode = ProblemMode::reach_avoid;
  const auto sys = c.system();
  p.target = sample(grid, [&](const double* x) { return sys.target(x); });
  p.avoid = sample(grid, [&](const double* x) { return 0.2 - std::hypot(x[0] + 2.0, x[1] - 2.0); });
  const auto ra = solve(grid, sys, p, scheme(SpatialScheme::eno2, TimeIntegrator::rk2), t);
  EXPECT_FALSE(ra.converged);
  EXPECT_NEAR(ra.time_reached, t.horizon, 1e-9);
}

// Isotropic reach-avoid with a disc obstacle: with an unbounded horizon every state outside the obstacle reaches
// the target by a path that never gets closer to the obstacle's centre than it starts (round the obstacle on a
// circle, then straight in), so the converged value is V = max(min l, g) = max(-r, g) (l >= -r and g is the
// largest along the path at its start). Obstacle at o with radius 0.15: g = 0.15 - |x - o|.
struct ReachAvoidCase {
  IsotropicCase<2> reach = default_isotropic_case<2>();
  std::array<double, 2> obstacle{};
  double avoid(const double* x) const { return 0.15 - std::hypot(x[0] - obstacle[0], x[1] - obstacle[1]); }
  double converged_value(const double* x) const { return std::max(-reach.radius, avoid(x)); }
  ReachabilityProblem problem(const Grid& grid) const {
    const auto sys = reach.system();
    ReachabilityProblem p;
    p.mode = ProblemMode::reach_avoid;
    p.target = sample(grid, [&](const double* x) { return sys.target(x); });
    p.avoid = sample(grid, [&](const double* x) { return avoid(x); });
    return p;
  }
};

TEST(SolverAnalytic, ConvergenceToleranceStopsASaturatedReachAvoidProblem) {
  // The obstacle's zone of influence {g > -r} = {|x - o| < 0.45} lies inside the grid.
  ReachAvoidCase ra;
  ra.obstacle = {-0.4, 0.4};
  const Grid grid = box_grid(2, -1.0, 1.0, 61);
  const double dx = grid.spacing(0);
  const auto p = ra.problem(grid);
  TimeSettings t = horizon(30.0);
  t.save_interval = 0.1;
  t.convergence_tolerance = 1e-4;
  for (const auto& [space, time] : {std::pair{SpatialScheme::eno2, TimeIntegrator::rk2}, std::pair{SpatialScheme::weno5, TimeIntegrator::rk3}}) {
    SCOPED_TRACE(name_of(space, time));
    const auto r = solve(grid, ra.reach.system(), p, scheme(space, time), t);
    record("convergence_reach_avoid_" + to_string(space) + "_stop_time", r.time_reached);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(r.time_reached, 10.0);
    double worst = 0.0;
    for (Index k = 0; k < grid.size(); ++k) {
      double x[2];
      grid.state(k, x);
      worst = std::max(worst, std::fabs(r.values[k] - ra.converged_value(x)));
      if (p.avoid[k] > 0) {
        EXPECT_FLOAT_EQ(r.values[k], p.avoid[k]);  // inside the obstacle V = g exactly
      }
    }
    record("convergence_reach_avoid_" + to_string(space) + "_max_error_cells", worst / dx);
    EXPECT_LT(worst, 1.0 * dx);
  }
}

TEST(SolverAnalytic, ReachAvoidValueStaysAboveTheTargetMinimumWhenTheAvoidZoneTouchesTheGridEdge) {
  // Same problem with the obstacle near the corner (-1, 1): its zone of influence {|x - o| < 0.45} now crosses the
  // grid edges. The value of a reach-avoid problem can never fall below min l = -r (V = min over paths of
  // max(l(end), max g)), whatever the boundary treatment, and away from that corner (x - y > 0, where paths do not
  // need to pass the obstacle) it is max(-r, g) = -r.
  ReachAvoidCase ra;
  ra.obstacle = {-0.6, 0.6};
  const Grid grid = box_grid(2, -1.0, 1.0, 61);
  const double dx = grid.spacing(0);
  const auto p = ra.problem(grid);
  const auto r = solve(grid, ra.reach.system(), p, scheme(SpatialScheme::eno2, TimeIntegrator::rk2), horizon(8.0));
  double lowest = kInf, worst_far = 0.0;
  for (Index k = 0; k < grid.size(); ++k) {
    double x[2];
    grid.state(k, x);
    lowest = std::min(lowest, double(r.values[k]));
    if (x[0] - x[1] > 0.0) worst_far = std::max(worst_far, std::fabs(r.values[k] - ra.converged_value(x)));
  }
  record("reach_avoid_edge_lowest_value", lowest);
  record("reach_avoid_edge_far_max_error_cells", worst_far / dx);
  EXPECT_GE(lowest, -ra.reach.radius - 0.5 * dx);
  EXPECT_LT(worst_far, 1.5 * dx);
}

}  // namespace
}  // namespace hjarl::hj
