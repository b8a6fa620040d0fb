// ValueInterpolator: exactness on affine functions, periodic wrapping, clamping, the central-difference
// gradient grids, the batch interface, state validation, thread safety and zero allocation per query.
#include "hjarl/hj/interpolation.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

// ------------------------------------------------------------------------------------------------ allocation hook
// Replacing operator new is global to the test binary, so the replacement is a plain forward to malloc/free
// (what libstdc++'s defaults do) that only counts when the calling thread has switched counting on.
// GCC flags free() in the replaced operator delete as mismatched once it inlines it next to a new-expression;
// it is not (the replaced operator new is malloc).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
namespace {
thread_local bool g_counting = false;
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (g_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  if (g_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  if (g_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace hjarl::hj {
namespace {

using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

std::vector<double> random_point(const Grid& g, std::mt19937& rng, double margin = 0.0) {
  std::vector<double> x(g.ndim());
  for (int d = 0; d < g.ndim(); ++d) {
    x[d] = std::uniform_real_distribution<double>(g.lo(d) + margin, g.hi(d) - margin)(rng);
  }
  return x;
}

struct AffineCase {
  GridSpec spec;
  std::vector<double> c;
  double b;
};

// 2D .. 6D grids with mixed bounds, resolutions and (for dimensions the function does not depend on)
// periodic flags.
std::vector<AffineCase> affine_cases() {
  return {
      {{{-1.0, 0.5}, {1.0, 3.0}, {11, 7}, {}}, {0.7, -1.3}, 0.25},
      {{{-2.0, -1.0, 0.0}, {2.0, 1.0, 2 * kPi}, {9, 5, 12}, {false, false, true}}, {1.5, 2.0, 0.0}, -0.5},
      {{{-1.0, -1.0, -3.0, 10.0}, {1.0, 0.0, 3.0, 12.0}, {6, 5, 8, 4}, {}}, {0.3, -0.8, 0.45, 1.1}, -11.0},
      {{{0.0, -0.5, -1.0, -1.0, -2.0}, {1.0, 0.5, 1.0, 1.0, 2.0}, {4, 7, 5, 6, 3}, {false, false, false, true, false}},
       {-0.6, 1.4, 0.2, 0.0, -0.9},
       0.1},
      {{{-1.0, -1.0, -1.0, -3.0, -3.0, -3.0}, {1.0, 1.0, 1.0, 3.0, 3.0, 3.0}, {5, 6, 4, 5, 4, 6}, {}},
       {0.5, -0.25, 0.75, 0.1, -0.3, 0.2},
       2.0},
  };
}

double affine(const AffineCase& a, const double* x) {
  double v = a.b;
  for (std::size_t d = 0; d < a.c.size(); ++d) v += a.c[d] * x[d];
  return v;
}

TEST(ValueInterpolator, AffineFunctionsAreReproducedExactlyIn2Dto6D) {
  std::mt19937 rng(42);
  for (const auto& a : affine_cases()) {
    const Grid g(a.spec);
    SCOPED_TRACE(g.describe());
    const auto values = sample(g, [&](const double* x) { return affine(a, x); });
    const ValueInterpolator interp(g, values);
    ASSERT_EQ(interp.ndim(), g.ndim());
    EXPECT_EQ(interp.bytes(), static_cast<std::uint64_t>(g.size()) * (g.ndim() + 1) * sizeof(float));
    for (int trial = 0; trial < 300; ++trial) {
      const auto x = random_point(g, rng);
      const auto r = interp.evaluate(x.data());
      EXPECT_TRUE(r.in_bounds);
      EXPECT_NEAR(r.value, affine(a, x.data()), 1e-4);
      EXPECT_EQ(interp.value(x.data()), r.value);
      for (int d = 0; d < g.ndim(); ++d) EXPECT_NEAR(r.gradient[d], a.c[d], 1e-4) << "dimension " << d;
      for (int d = g.ndim(); d < kMaxDims; ++d) EXPECT_EQ(r.gradient[d], 0.0f);
    }
    // Nodes and the corners of the box are exact too.
    std::vector<double> corner(g.ndim());
    for (int d = 0; d < g.ndim(); ++d) corner[d] = g.periodic(d) ? g.coordinate(d, g.points(d) - 1) : g.hi(d);
    const auto r = interp.evaluate(corner.data());
    EXPECT_TRUE(r.in_bounds);
    EXPECT_NEAR(r.value, affine(a, corner.data()), 1e-4);
  }
}

TEST(ValueInterpolator, OneDimensionalGridWorks) {
  const Grid g(GridSpec{{-1.0}, {3.0}, {5}, {}});
  const ValueInterpolator interp(g, sample(g, [](const double* x) { return 2.0 * x[0] - 1.0; }));
  for (double x : {-1.0, -0.3, 0.0, 1.7, 3.0}) {
    const auto r = interp.evaluate(&x);
    EXPECT_NEAR(r.value, 2.0 * x - 1.0, 1e-5);
    EXPECT_NEAR(r.gradient[0], 2.0, 1e-5);
  }
}

// sin along a periodic angle (times an affine factor along a second, non-periodic dimension).
TEST(ValueInterpolator, PeriodicDimensionWrapsAcrossTheSeam) {
  const int n = 24;
  const Grid g(GridSpec{{-1.0, -kPi}, {1.0, kPi}, {9, n}, {false, true}});
  ASSERT_TRUE(g.periodic(1));
  auto f = [](const double* x) { return (1.5 + 0.5 * x[0]) * std::sin(x[1]); };
  const auto values = sample(g, f);
  const ValueInterpolator interp(g, values);
  const double period = g.period(1);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const auto x = random_point(g, rng);
    const auto r = interp.evaluate(x.data());
    EXPECT_TRUE(r.in_bounds);
    for (int k : {-3, -1, 1, 2, 5}) {
      const double y[2] = {x[0], x[1] + k * period};
      const auto s = interp.evaluate(y);
      EXPECT_TRUE(s.in_bounds) << "a periodic dimension is never out of bounds";
      EXPECT_NEAR(s.value, r.value, 1e-5) << "shift by " << k << " periods";
      EXPECT_NEAR(s.gradient[0], r.gradient[0], 1e-4);
      EXPECT_NEAR(s.gradient[1], r.gradient[1], 1e-4);
    }
    // Second-order accurate interpolation of a smooth function on a 24-node circle.
    EXPECT_NEAR(r.value, f(x.data()), 0.05);
  }
  // Between the last node (at hi - h) and hi (the image of the first node) the value is the linear blend of
  // those two node values.
  const double h = g.spacing(1);
  const int row = 4;  // x0 = 0 on node 4 of 9
  const double x0 = g.coordinate(0, row);
  const float last = values[row * n + (n - 1)], first = values[row * n + 0];
  ASSERT_NE(last, first);
  for (double frac : {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 0.999}) {
    const double x[2] = {x0, g.coordinate(1, n - 1) + frac * h};
    const auto r = interp.evaluate(x);
    EXPECT_GE(r.value, std::min(last, first) - 1e-6f) << "frac " << frac;
    EXPECT_LE(r.value, std::max(last, first) + 1e-6f) << "frac " << frac;
    EXPECT_NEAR(r.value, (1 - frac) * last + frac * first, 1e-5) << "frac " << frac;
    // The same point written as just below lo.
    const double y[2] = {x0, g.lo(1) - (1 - frac) * h};
    EXPECT_NEAR(interp.evaluate(y).value, r.value, 1e-5) << "frac " << frac;
  }
  // At hi exactly: the first node's value.
  const double at_hi[2] = {x0, g.hi(1)};
  EXPECT_NEAR(interp.evaluate(at_hi).value, first, 1e-5);
  // The gradient grid differences across the seam: at node 0 it is (V[1] - V[n-1]) / 2h ~ d/dtheta.
  const auto grads = gradient_grids(g, values);
  const double exact = (1.5 + 0.5 * x0) * std::cos(g.coordinate(1, 0));
  EXPECT_NEAR(grads[1][row * n + 0], (values[row * n + 1] - values[row * n + n - 1]) / (2 * h), 1e-5);
  EXPECT_NEAR(grads[1][row * n + 0], exact * std::sin(h) / h, 1e-4);  // central difference of sin
  EXPECT_NEAR(grads[1][row * n + n - 1], (values[row * n + 0] - values[row * n + n - 2]) / (2 * h), 1e-5);
}

TEST(ValueInterpolator, OutOfBoundsStatesAreClampedAndReported) {
  const AffineCase a{{{-1.0, 0.0, -2.0}, {1.0, 2 * kPi, 2.0}, {7, 10, 5}, {false, true, false}}, {0.5, 0.0, -1.5}, 1.0};
  const Grid g(a.spec);
  const ValueInterpolator interp(g, sample(g, [&](const double* x) { return affine(a, x); }));
  struct Probe {
    std::vector<double> x;
    std::vector<double> clamped;
    bool in_bounds;
  };
  const std::vector<Probe> probes{
      {{0.3, 1.0, 0.5}, {0.3, 1.0, 0.5}, true},
      {{-1.0, 0.0, -2.0}, {-1.0, 0.0, -2.0}, true},  // exactly on the lower bounds
      {{1.0, 6.0, 2.0}, {1.0, 6.0, 2.0}, true},      // exactly on the upper bounds
      {{1.5, 1.0, 0.5}, {1.0, 1.0, 0.5}, false},
      {{-7.0, 1.0, 0.5}, {-1.0, 1.0, 0.5}, false},
      {{0.3, 1.0, 2.0001}, {0.3, 1.0, 2.0}, false},
      {{0.3, 1.0, -100.0}, {0.3, 1.0, -2.0}, false},
      {{5.0, 1.0, -5.0}, {1.0, 1.0, -2.0}, false},
      {{0.3, 100.0, 0.5}, {0.3, 100.0, 0.5}, true},  // periodic: wraps, never out of bounds
  };
  for (const auto& probe : probes) {
    SCOPED_TRACE(::testing::PrintToString(probe.x));
    const auto r = interp.evaluate(probe.x.data());
    const auto c = interp.evaluate(probe.clamped.data());
    EXPECT_EQ(r.in_bounds, probe.in_bounds);
    EXPECT_TRUE(c.in_bounds);
    EXPECT_NEAR(r.value, c.value, 1e-6);
    EXPECT_NEAR(r.value, affine(a, probe.clamped.data()), 1e-4);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(r.gradient[d], c.gradient[d], 1e-6);
  }
}

// Central differences are exact for quadratics at interior nodes; one-sided differences at a non-periodic
// edge give the derivative half a cell inside.
TEST(GradientGrids, MatchTheAnalyticDerivativesOfAQuadratic) {
  const Grid g(GridSpec{{-1.0, -2.0, 0.5}, {1.0, 1.0, 1.5}, {9, 13, 6}, {}});
  auto V = [](const double* x) {
    return 0.8 * x[0] * x[0] - 0.3 * x[1] * x[1] + 1.2 * x[2] * x[2] + 0.5 * x[0] * x[1] - 0.7 * x[1] * x[2] +
           0.4 * x[0] - 0.1;
  };
  auto dV = [](const double* x, int d) {
    switch (d) {
      case 0: return 1.6 * x[0] + 0.5 * x[1] + 0.4;
      case 1: return -0.6 * x[1] + 0.5 * x[0] - 0.7 * x[2];
      default: return 2.4 * x[2] - 0.7 * x[1];
    }
  };
  const auto values = sample(g, V);
  const auto grads = gradient_grids(g, values);
  ASSERT_EQ(grads.size(), 3u);
  int interior = 0, edges = 0;
  for (Index k = 0; k < g.size(); ++k) {
    int m[kMaxDims];
    g.unflatten(k, m);
    double x[3];
    g.state(k, x);
    for (int d = 0; d < 3; ++d) {
      ASSERT_EQ(grads[d].size(), values.size());
      const double got = grads[d][k];
      const double tol = 2e-5 / g.spacing(d) + 1e-5;  // float32 values
      if (m[d] > 0 && m[d] < g.points(d) - 1) {
        EXPECT_NEAR(got, dV(x, d), tol) << "interior node " << k << " dim " << d;
        ++interior;
      } else {
        double y[3] = {x[0], x[1], x[2]};
        y[d] += (m[d] == 0 ? 0.5 : -0.5) * g.spacing(d);
        EXPECT_NEAR(got, dV(y, d), tol) << "edge node " << k << " dim " << d;
        ++edges;
      }
    }
  }
  EXPECT_GT(interior, 0);
  EXPECT_GT(edges, 0);
  // The interpolator stores these gradients: at nodes it returns them.
  const ValueInterpolator interp(g, values);
  for (Index k = 0; k < g.size(); k += 7) {
    double x[3];
    g.state(k, x);
    const auto r = interp.evaluate(x);
    EXPECT_NEAR(r.value, values[k], 1e-5);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(r.gradient[d], grads[d][k], 1e-4) << "node " << k << " dim " << d;
  }
}

TEST(GradientGrids, RejectAWrongNumberOfValues) {
  const Grid g(GridSpec{{0.0, 0.0}, {1.0, 1.0}, {4, 5}, {}});
  try {
    gradient_grids(g, std::vector<float>(19));
    FAIL() << "19 values for 20 nodes accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("19"));
    EXPECT_THAT(e.what(), HasSubstr("20"));
  }
  EXPECT_THROW(ValueInterpolator(g, std::vector<float>(21)), std::invalid_argument);
}

TEST(ValueInterpolator, EmptyInterpolatorThrows) {
  const ValueInterpolator empty;
  const double x[1] = {0.0};
  EXPECT_THROW(empty.evaluate(x), std::logic_error);
}

TEST(ValueInterpolator, BatchEqualsSingleEvaluationsAndCountsClamped) {
  const Grid g(GridSpec{{-1.0, -1.0, 0.0, -2.0}, {1.0, 1.0, 2 * kPi, 2.0}, {8, 6, 9, 5}, {false, false, true, false}});
  const auto values = sample(g, [](const double* x) { return x[0] * x[1] + std::cos(x[2]) - 0.3 * x[3] * x[3]; });
  const ValueInterpolator interp(g, values);
  std::mt19937 rng(3);
  const int count = 500;
  std::vector<double> states(count * 4);
  int outside = 0;
  for (int i = 0; i < count; ++i) {
    bool out = false;
    for (int d = 0; d < 4; ++d) {
      const double span = g.hi(d) - g.lo(d);
      // About a third of the states leave the box along some non-periodic dimension.
      double v = std::uniform_real_distribution<double>(g.lo(d) - 0.15 * span, g.hi(d) + 0.15 * span)(rng);
      states[i * 4 + d] = v;
      if (!g.periodic(d) && (v < g.lo(d) || v > g.hi(d))) out = true;
    }
    outside += out;
  }
  ASSERT_GT(outside, 0);
  ASSERT_LT(outside, count);
  std::vector<float> value(count), gradient(count * 4);
  const auto clamped = interp.evaluate_batch(states.data(), count, value.data(), gradient.data());
  EXPECT_EQ(clamped, outside);
  for (int i = 0; i < count; ++i) {
    const auto r = interp.evaluate(&states[i * 4]);
    EXPECT_EQ(value[i], r.value) << "state " << i;
    for (int d = 0; d < 4; ++d) EXPECT_EQ(gradient[i * 4 + d], r.gradient[d]) << "state " << i << " dim " << d;
  }
  EXPECT_EQ(interp.evaluate_batch(states.data(), 0, value.data(), gradient.data()), 0);

  // Both localities, and batches shorter than, equal to and just over the scattered pipeline's depth: the same
  // numbers and in_bounds flags as one evaluate() per state.
  for (const auto locality : {StateLocality::nearby, StateLocality::scattered}) {
    for (const int n : {0, 1, 3, 4, 5, 9, count}) {
      SCOPED_TRACE(std::string(locality == StateLocality::nearby ? "nearby" : "scattered") + ", " +
                   std::to_string(n) + " states");
      std::vector<float> v(n + 1, -7.0f), grad(n * 4 + 1, -7.0f);
      std::vector<std::uint8_t> inside(n + 1, 7);
      int expected_clamped = 0;
      const auto got = interp.evaluate_batch(states.data(), n, v.data(), grad.data(), inside.data(), locality);
      for (int i = 0; i < n; ++i) {
        const auto r = interp.evaluate(&states[i * 4]);
        expected_clamped += r.in_bounds ? 0 : 1;
        EXPECT_EQ(v[i], r.value) << "state " << i;
        for (int d = 0; d < 4; ++d) EXPECT_EQ(grad[i * 4 + d], r.gradient[d]) << "state " << i << " dim " << d;
        EXPECT_EQ(inside[i], r.in_bounds ? 1 : 0) << "state " << i;
      }
      EXPECT_EQ(got, expected_clamped);
      EXPECT_EQ(v[n], -7.0f) << "wrote past the batch";
      EXPECT_EQ(grad[n * 4], -7.0f) << "wrote past the batch";
      EXPECT_EQ(inside[n], 7) << "wrote past the batch";
    }
  }
}

TEST(CheckState, RejectsWrongSizesAndNonFiniteEntries) {
  EXPECT_NO_THROW(check_state({0.1, -2.0, 3.0}, 3));
  auto message = [](const std::vector<double>& x, int ndim) -> std::string {
    try {
      check_state(x, ndim);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(accepted)";
  };
  EXPECT_THAT(message({0.1, 0.2}, 3), HasSubstr("2 entries"));
  EXPECT_THAT(message({0.1, 0.2}, 3), HasSubstr("3 dimensions"));
  EXPECT_THAT(message({0.1, 0.2, 0.3, 0.4}, 3), HasSubstr("4 entries"));
  EXPECT_THAT(message({}, 2), HasSubstr("0 entries"));
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(message({0.1, nan, 0.3}, 3), HasSubstr("entry 1"));
  EXPECT_THAT(message({0.1, nan, 0.3}, 3), HasSubstr("not finite"));
  EXPECT_THAT(message({0.1, nan, 0.3}, 3), HasSubstr("nan"));
  EXPECT_THAT(message({inf, 0.0}, 2), HasSubstr("entry 0"));
  EXPECT_THAT(message({inf, 0.0}, 2), HasSubstr("inf"));
  EXPECT_THAT(message({0.0, -inf}, 2), HasSubstr("entry 1"));
}

TEST(ValueInterpolator, ConcurrentQueriesAgreeWithSerialOnes) {
  const Grid g(GridSpec{{-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0}, {21, 21, 21}, {}});
  const ValueInterpolator interp(g, sample(g, [](const double* x) { return std::sin(3 * x[0]) * x[1] - x[2] * x[2]; }));
  std::mt19937 rng(9);
  std::vector<std::vector<double>> states;
  for (int i = 0; i < 2000; ++i) states.push_back(random_point(g, rng));
  std::vector<float> serial(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) serial[i] = interp.value(states[i].data());
  std::vector<std::vector<float>> results(4, std::vector<float>(states.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 5; ++rep)
        for (std::size_t i = 0; i < states.size(); ++i) results[t][i] = interp.value(states[i].data());
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(results[t], serial) << "thread " << t;
}

TEST(ValueInterpolator, EvaluateAllocatesNothing) {
  // Sanity check of the hook itself: a vector allocation is counted.
  g_allocations = 0;
  g_counting = true;
  static std::vector<int>* volatile probe;
  probe = new std::vector<int>(10);
  delete probe;
  g_counting = false;
  ASSERT_GE(g_allocations.load(), 2) << "the operator new hook does not count";

  for (const auto& a : affine_cases()) {
    const Grid g(a.spec);
    SCOPED_TRACE(g.describe());
    const ValueInterpolator interp(g, sample(g, [&](const double* x) { return affine(a, x); }));
    std::mt19937 rng(1);
    std::vector<double> states;
    for (int i = 0; i < 1000; ++i) {
      auto x = random_point(g, rng, -0.2);  // some outside the box
      states.insert(states.end(), x.begin(), x.end());
    }
    std::vector<float> value(1000), gradient(1000 * g.ndim());
    double sink = 0;
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 1000; ++i) sink += interp.evaluate(&states[i * g.ndim()]).value;
    const auto clamped = interp.evaluate_batch(states.data(), 1000, value.data(), gradient.data());
    g_counting = false;
    std::vector<float> value_scattered(1000), gradient_scattered(1000 * g.ndim());
    g_counting = true;
    interp.evaluate_batch(states.data(), 1000, value_scattered.data(), gradient_scattered.data(), nullptr,
                          StateLocality::scattered);
    g_counting = false;
    EXPECT_EQ(value_scattered, value);
    EXPECT_EQ(gradient_scattered, gradient);
    EXPECT_EQ(g_allocations.load(), 0) << "evaluate()/evaluate_batch() allocated";
    EXPECT_TRUE(std::isfinite(sink));
    EXPECT_GE(clamped, 0);
  }
}

}  // namespace
}  // namespace hjarl::hj
