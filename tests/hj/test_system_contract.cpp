// The contract every system passes: its Hamiltonian is the min-max (or max-min) of p . f(x, u, d) over its
// control and disturbance sets, found here by brute force over finely sampled sets; the optimal inputs lie in
// their sets, attain the optimum of their own term and form a saddle point; the Lax-Friedrichs dissipation
// bounds dominate |f_i|; closed forms equal the generic forms; and the type-erased SystemModel built by name
// agrees with the template functions and round-trips its parameters.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/hamiltonian.hpp"
#include "hjarl/hj/hji_solver.hpp"
#include "hjarl/hj/input_set.hpp"
#include "hjarl/hj/system_model.hpp"
#include "hjarl/hj/systems/air3d.hpp"
#include "hjarl/hj/systems/double_integrator.hpp"
#include "hjarl/hj/systems/dubins_game.hpp"
#include "hjarl/hj/systems/isotropic.hpp"
#include "hjarl/hj/systems/plane4d.hpp"
#include "hjarl/hj/systems/quadrotor_6d.hpp"
#include "hjarl/hj/systems/sig_game.hpp"

namespace hjarl::hj {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using Range = std::pair<double, double>;
constexpr double kPi = std::numbers::pi;

// ------------------------------------------------------------------------------------------------ cases
// A case: a concrete system type, the parameters it was built with (as the JSON a config would give; empty =
// the registry's defaults), the disturbance level, where to sample states and which dimensions are angles.

struct Sig1v1Disk {
  using S = Sig1v1;
  static constexpr const char* kName = "sig_1v1";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(SigGameParams{}); }
  static std::vector<Range> box() { return {{-1, 1}, {-1, 1}, {-1, 1}, {-1, 1}}; }
  static std::vector<bool> periodic() { return std::vector<bool>(4, false); }
  static void reference(const double*, const double* u, const double* d, double* f) {
    f[0] = u[0], f[1] = u[1], f[2] = d[0], f[3] = d[1];
  }
};

struct Sig1v1Box {
  using S = Sig1v1;
  static constexpr const char* kName = "sig_1v1";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return {{"attacker_speed", 0.8}, {"defender_speed", 1.2}, {"defender_set", "box"}}; }
  static S make() {
    SigGameParams p;
    p.attacker_speed = 0.8;
    p.defender_speed = 1.2;
    p.defender_box = true;
    return S(p);
  }
  static std::vector<Range> box() { return {{-1, 1}, {-1, 1}, {-1, 1}, {-1, 1}}; }
  static std::vector<bool> periodic() { return std::vector<bool>(4, false); }
  static void reference(const double*, const double* u, const double* d, double* f) {
    f[0] = u[0], f[1] = u[1], f[2] = d[0], f[3] = d[1];
  }
};

struct Sig1v0Case {
  using S = Sig1v0;
  static constexpr const char* kName = "sig_1v0";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(SigGameParams{}); }
  static std::vector<Range> box() { return {{-1, 1}, {-1, 1}}; }
  static std::vector<bool> periodic() { return {false, false}; }
  static void reference(const double*, const double* u, const double*, double* f) { f[0] = u[0], f[1] = u[1]; }
};

struct Dubins1v0Case {
  using S = Dubins1v0;
  static constexpr const char* kName = "dubins_1v0";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(DubinsGameParams{}); }
  static std::vector<Range> box() { return {{-1.1, 1.1}, {-1.1, 1.1}, {-kPi, kPi}}; }
  static std::vector<bool> periodic() { return {false, false, true}; }
  static void reference(const double* x, const double* u, const double*, double* f) {
    f[0] = 0.22 * std::cos(x[2]), f[1] = 0.22 * std::sin(x[2]), f[2] = u[0];
  }
};

struct Dubins1v1Case {
  using S = Dubins1v1;
  static constexpr const char* kName = "dubins_1v1";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return {{"speed", 0.3}, {"attacker_max_turn", 0.7}, {"defender_max_turn", 1.4}}; }
  static S make() {
    DubinsGameParams p;
    p.speed = 0.3;
    p.attacker_max_turn = 0.7;
    p.defender_max_turn = 1.4;
    return S(p);
  }
  static std::vector<Range> box() { return {{-1.1, 1.1}, {-1.1, 1.1}, {-kPi, kPi}, {-1.1, 1.1}, {-1.1, 1.1}, {-kPi, kPi}}; }
  static std::vector<bool> periodic() { return {false, false, true, false, false, true}; }
  static void reference(const double* x, const double* u, const double* d, double* f) {
    f[0] = 0.3 * std::cos(x[2]), f[1] = 0.3 * std::sin(x[2]), f[2] = u[0];
    f[3] = 0.3 * std::cos(x[5]), f[4] = 0.3 * std::sin(x[5]), f[5] = d[0];
  }
};

struct QuadrotorLevel0 {
  using S = Quadrotor6d;
  static constexpr const char* kName = "quadrotor_6d";
  static std::optional<double> level() { return std::nullopt; }  // the registry's default level is 0
  static json params() { return json::object(); }
  static S make() { return S(QuadrotorParams{}); }
  static std::vector<Range> box() {
    const double a = 1.3089969389957472;
    return {{-a, a}, {-a, a}, {-a, a}, {-kPi, kPi}, {-kPi, kPi}, {-kPi, kPi}};
  }
  static std::vector<bool> periodic() { return std::vector<bool>(6, false); }
  static void reference(const double* x, const double* u, const double* d, double* f) {
    const QuadrotorParams q;
    const double phi = x[0], th = x[1], p = x[3], qq = x[4], r = x[5];
    f[0] = p + std::sin(phi) * std::tan(th) * qq + std::cos(phi) * std::tan(th) * r;
    f[1] = std::cos(phi) * qq - std::sin(phi) * r;
    f[2] = (std::sin(phi) * qq + std::cos(phi) * r) / std::cos(th);
    f[3] = ((q.iyy - q.izz) * qq * r + u[0] + d[0]) / q.ixx;
    f[4] = ((q.izz - q.ixx) * p * r + u[1] + d[1]) / q.iyy;
    f[5] = ((q.ixx - q.iyy) * p * qq + u[2] + d[2]) / q.izz;
  }
};

struct QuadrotorLevel13 : QuadrotorLevel0 {
  static std::optional<double> level() { return 1.3; }
  static S make() {
    QuadrotorParams p;
    p.level = 1.3;
    return S(p);
  }
};

// The quadrotor without the yaw angle (what quadrotor_6d solves on): a concrete system with closed forms,
// not registered by name (Quadrotor.ReducedModelIsTheFullModelWithoutYaw ties it to quadrotor_6d).
struct Quadrotor5dLevel0 {
  using S = Quadrotor5d;
  static constexpr const char* kName = "quadrotor_5d";
  static constexpr bool kUnregistered = true;
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(QuadrotorParams{}); }
  static std::vector<Range> box() {
    const double a = 1.3089969389957472;
    return {{-a, a}, {-a, a}, {-kPi, kPi}, {-kPi, kPi}, {-kPi, kPi}};
  }
  static std::vector<bool> periodic() { return std::vector<bool>(5, false); }
  static void reference(const double* x, const double* u, const double* d, double* f) {
    const double x6[6] = {x[0], x[1], 0.0, x[2], x[3], x[4]};
    double f6[6];
    QuadrotorLevel0::reference(x6, u, d, f6);
    f[0] = f6[0], f[1] = f6[1], f[2] = f6[3], f[3] = f6[4], f[4] = f6[5];
  }
};

struct Quadrotor5dLevel13 : Quadrotor5dLevel0 {
  static std::optional<double> level() { return 1.3; }
  static S make() {
    QuadrotorParams p;
    p.level = 1.3;
    return S(p);
  }
};

struct Air3dCase {
  using S = Air3d;
  static constexpr const char* kName = "air3d";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(Air3dParams{}); }
  static std::vector<Range> box() { return {{-6, 20}, {-10, 10}, {0, 2 * kPi}}; }
  static std::vector<bool> periodic() { return {false, false, true}; }
  static void reference(const double* x, const double* u, const double* d, double* f) {
    f[0] = -5.0 + 5.0 * std::cos(x[2]) + u[0] * x[1];
    f[1] = 5.0 * std::sin(x[2]) - u[0] * x[0];
    f[2] = d[0] - u[0];
  }
};

// Unequal speeds and turn rates: the evader (control) maximises, the pursuer minimises.
struct Air3dAsymmetric : Air3dCase {
  static json params() {
    return {{"evader_speed", 3.0}, {"pursuer_speed", 4.0}, {"evader_max_turn", 0.5}, {"pursuer_max_turn", 2.0},
            {"collision_radius", 2.0}};
  }
  static S make() {
    Air3dParams p;
    p.evader_speed = 3.0;
    p.pursuer_speed = 4.0;
    p.evader_max_turn = 0.5;
    p.pursuer_max_turn = 2.0;
    p.collision_radius = 2.0;
    return S(p);
  }
  static void reference(const double* x, const double* u, const double* d, double* f) {
    f[0] = -3.0 + 4.0 * std::cos(x[2]) + u[0] * x[1];
    f[1] = 4.0 * std::sin(x[2]) - u[0] * x[0];
    f[2] = d[0] - u[0];
  }
};

struct Plane4dCase {
  using S = Plane4d;
  static constexpr const char* kName = "plane4d";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(Plane4dParams{}); }
  static std::vector<Range> box() { return {{-5, 15}, {-10, 10}, {0, 2 * kPi}, {6, 12}}; }
  static std::vector<bool> periodic() { return {false, false, true, false}; }
  static void reference(const double* x, const double* u, const double*, double* f) {
    f[0] = x[3] * std::cos(x[2]), f[1] = x[3] * std::sin(x[2]), f[2] = u[0], f[3] = u[1];
  }
};

struct Isotropic2Case {
  using S = Isotropic<2>;
  static constexpr const char* kName = "isotropic_2d";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(1.0, 0.5); }
  static std::vector<Range> box() { return {{-1, 1}, {-1, 1}}; }
  static std::vector<bool> periodic() { return {false, false}; }
  static void reference(const double*, const double* u, const double*, double* f) { f[0] = u[0], f[1] = u[1]; }
};

struct Isotropic3Case {
  using S = Isotropic<3>;
  static constexpr const char* kName = "isotropic_3d";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return {{"speed", 1.7}, {"radius", 0.25}}; }
  static S make() { return S(1.7, 0.25); }
  static std::vector<Range> box() { return {{-1, 1}, {-1, 1}, {-1, 1}}; }
  static std::vector<bool> periodic() { return {false, false, false}; }
  static void reference(const double*, const double* u, const double*, double* f) {
    f[0] = u[0], f[1] = u[1], f[2] = u[2];
  }
};

struct DoubleIntegratorCase {
  using S = DoubleIntegrator;
  static constexpr const char* kName = "double_integrator";
  static std::optional<double> level() { return std::nullopt; }
  static json params() { return json::object(); }
  static S make() { return S(1.0, 0.05); }
  static std::vector<Range> box() { return {{-2, 2}, {-2, 2}}; }
  static std::vector<bool> periodic() { return {false, false}; }
  static void reference(const double* x, const double* u, const double*, double* f) { f[0] = x[1], f[1] = u[0]; }
};

// Every registered system must appear here (checked by Registry.EveryRegisteredSystemIsInTheContractSuite).
const std::set<std::string> kCoveredSystems{"sig_1v1", "sig_1v0",      "dubins_1v0",   "dubins_1v1",
                                            "quadrotor_6d", "air3d", "plane4d", "isotropic_2d",
                                            "isotropic_3d", "double_integrator"};

// ------------------------------------------------------------------------------------------------ sampling

// Points of an input set and the relative gap of its sampled optimum: for any c, the best sample's c . u is
// within radius * |c| * delta of the true optimum (0 for boxes, whose corners are sampled).
template <int M>
struct SetSamples {
  std::vector<std::array<float, M>> points;
  double delta = 0.0;
};

template <int M>
SetSamples<M> sample_set(const InputSet<M>& s) {
  SetSamples<M> out;
  if constexpr (M == 0) {
    out.points.push_back({});
  } else {
    if (s.shape == InputSet<M>::Shape::box || M == 1) {
      // A grid including every corner (a 1D ball is an interval: its two ends are the corners).
      const int per_axis = M == 1 ? 11 : (M == 2 ? 7 : 5);
      std::array<int, M> idx{};
      while (true) {
        std::array<float, M> u{};
        for (int j = 0; j < M; ++j)
          u[j] = idx[j] == per_axis - 1 ? s.hi[j]
                                        : s.lo[j] + (s.hi[j] - s.lo[j]) * static_cast<float>(idx[j]) / (per_axis - 1);
        out.points.push_back(u);
        int j = 0;
        while (j < M && ++idx[j] == per_axis) idx[j++] = 0;
        if (j == M) break;
      }
      out.delta = 0.0;
    } else if constexpr (M == 2) {
      const int boundary = 360;
      for (int k = 0; k < boundary; ++k) {
        const double a = 2 * kPi * k / boundary;
        out.points.push_back({s.center[0] + s.radius * static_cast<float>(std::cos(a)),
                              s.center[1] + s.radius * static_cast<float>(std::sin(a))});
      }
      for (double ring : {0.3, 0.7})
        for (int k = 0; k < 24; ++k) {
          const double a = 2 * kPi * (k + 0.5) / 24;
          out.points.push_back({s.center[0] + static_cast<float>(ring * s.radius * std::cos(a)),
                                s.center[1] + static_cast<float>(ring * s.radius * std::sin(a))});
        }
      out.points.push_back(s.center);
      out.delta = 1.0 - std::cos(kPi / boundary) + 1e-6;
    } else if constexpr (M == 3) {
      // Fibonacci sphere on the boundary, a smaller one inside, and the centre.
      auto sphere = [&](int count, double scale) {
        const double golden = kPi * (3.0 - std::sqrt(5.0));
        for (int k = 0; k < count; ++k) {
          const double z = 1.0 - 2.0 * (k + 0.5) / count;
          const double rho = std::sqrt(1.0 - z * z);
          const double a = golden * k;
          out.points.push_back({s.center[0] + static_cast<float>(scale * s.radius * rho * std::cos(a)),
                                s.center[1] + static_cast<float>(scale * s.radius * rho * std::sin(a)),
                                s.center[2] + static_cast<float>(scale * s.radius * z)});
        }
      };
      sphere(6000, 1.0);
      sphere(100, 0.5);
      out.points.push_back(s.center);
      out.delta = 1e-3;  // covering angle of 6000 Fibonacci points is ~0.03 rad: 1 - cos(0.03) = 4.5e-4
    } else {
      ADD_FAILURE() << "no ball sampler for dimension " << M;
    }
  }
  return out;
}

template <int M>
double sampling_gap(const InputSet<M>& s, const SetSamples<M>& samples, const float* c) {
  if constexpr (M == 0) {
    return 0.0;
  } else {
    if (s.shape == InputSet<M>::Shape::box || M == 1) return 0.0;
    double n2 = 0;
    for (int j = 0; j < M; ++j) n2 += double(c[j]) * c[j];
    return s.radius * std::sqrt(n2) * samples.delta;
  }
}

template <int M>
bool inside(const InputSet<M>& s, const float* u) {
  if constexpr (M == 0) {
    return true;
  } else {
    if (s.shape == InputSet<M>::Shape::box) {
      for (int j = 0; j < M; ++j) {
        const float slack = 1e-6f * (1.0f + std::fabs(s.lo[j]) + std::fabs(s.hi[j]));
        if (!(u[j] >= s.lo[j] - slack && u[j] <= s.hi[j] + slack)) return false;
      }
      return true;
    }
    double n2 = 0;
    for (int j = 0; j < M; ++j) n2 += double(u[j] - s.center[j]) * (u[j] - s.center[j]);
    return std::sqrt(n2) <= s.radius * (1.0 + 1e-5) + 1e-7;
  }
}

double better(Objective o, double a, double b) { return o == Objective::minimize ? std::min(a, b) : std::max(a, b); }
double worst_start(Objective o) {
  return o == Objective::minimize ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
}
// > 0 when `value` is worse (for objective o) than `reference`: the size of the violation.
double worse_by(Objective o, double value, double reference) {
  return o == Objective::minimize ? value - reference : reference - value;
}

template <class S>
double p_dot_f(const S& sys, const float* x, const float* u, const float* d, const float* p) {
  float f[S::kStateDim];
  dynamics(sys, x, u, d, f);
  double v = 0;
  for (int i = 0; i < S::kStateDim; ++i) v += double(p[i]) * f[i];
  return v;
}

template <class Case>
std::vector<float> random_state(std::mt19937& rng) {
  std::vector<float> x;
  for (const auto& [lo, hi] : Case::box()) x.push_back(static_cast<float>(std::uniform_real_distribution<double>(lo, hi)(rng)));
  return x;
}

// Gradients: mostly Gaussian with some exact zeros (ties for the optimisers), plus p = 0 and every unit vector.
std::vector<std::vector<float>> gradients(int n, int random_count, std::mt19937& rng) {
  std::vector<std::vector<float>> out;
  out.emplace_back(n, 0.0f);
  for (int i = 0; i < n; ++i) {
    std::vector<float> e(n, 0.0f);
    e[i] = i % 2 ? -1.0f : 1.0f;
    out.push_back(e);
  }
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::bernoulli_distribution zero(0.15);
  for (int k = 0; k < random_count; ++k) {
    std::vector<float> p(n);
    for (float& v : p) v = zero(rng) ? 0.0f : normal(rng);
    out.push_back(p);
  }
  return out;
}

std::string show(const float* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}

// ------------------------------------------------------------------------------------------------ suite

template <class Case>
constexpr bool kRegistered = !requires { Case::kUnregistered; };

template <class Case>
std::unique_ptr<SystemModel> make_model() {
  const json p = Case::params();
  return p.empty() ? make_system(Case::kName, nullptr, Case::level())
                   : make_system_from_json(Case::kName, p, Case::level());
}

template <class Case>
class SystemContract : public ::testing::Test {};

struct CaseNames {
  template <class T>
  static std::string GetName(int i) {
    std::string n = std::string(T::kName) + "_" + std::to_string(i);
    for (char& c : n)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return n;
  }
};

using Cases = ::testing::Types<Sig1v1Disk, Sig1v1Box, Sig1v0Case, Dubins1v0Case, Dubins1v1Case, QuadrotorLevel0,
                               QuadrotorLevel13, Quadrotor5dLevel0, Quadrotor5dLevel13, Air3dCase, Air3dAsymmetric, Plane4dCase, Isotropic2Case,
                               Isotropic3Case, DoubleIntegratorCase>;
TYPED_TEST_SUITE(SystemContract, Cases, CaseNames);

// (a) + (b) + (c): the Hamiltonian is the sampled game value; the optimal inputs are in their sets, attain the
// optimum of their own term, realise H and form a saddle point against every sampled input.
TYPED_TEST(SystemContract, HamiltonianIsTheBruteForceGameValueAndOptimalInputsAreASaddle) {
  using S = typename TypeParam::S;
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  const S sys = TypeParam::make();
  const Objective ou = sys.control_objective, od = opposite(sys.control_objective);
  const auto U = sample_set<M>(sys.control_set);
  const auto D = sample_set<K>(sys.disturbance_set);
  ASSERT_FALSE(U.points.empty());
  ASSERT_FALSE(D.points.empty());
  // Keep the product of samples x trials bounded (the 2D balls of sig_1v1 have ~400 points each).
  const int random_gradients = U.points.size() * D.points.size() > 10000 ? 6 : 20;
  std::mt19937 rng(12345);
  float dummy_d[1] = {0.0f};

  for (int trial = 0; trial < 4; ++trial) {
    const auto xv = random_state<TypeParam>(rng);
    const float* x = xv.data();
    for (const auto& pv : gradients(N, random_gradients, rng)) {
      const float* p = pv.data();
      SCOPED_TRACE("x = " + show(x, N) + ", p = " + show(p, N));
      AffineTerms<S> t;
      evaluate_terms(sys, x, t);
      float cu[M > 0 ? M : 1] = {}, cd[K > 0 ? K : 1] = {};
      for (int j = 0; j < M; ++j)
        for (int i = 0; i < N; ++i) cu[j] += p[i] * t.G[i * M + j];
      for (int j = 0; j < K; ++j)
        for (int i = 0; i < N; ++i) cd[j] += p[i] * t.D[i * K + j];
      float alpha[N];
      generic_dissipation_bounds(sys, x, alpha);
      double scale = 1.0;
      for (int i = 0; i < N; ++i) scale += std::fabs(p[i]) * alpha[i];
      const double tol = 2e-6 * scale;  // float rounding of sums of N terms of size |p_i| alpha_i
      const double gap = sampling_gap<M>(sys.control_set, U, cu) + sampling_gap<K>(sys.disturbance_set, D, cd);

      // (a) brute-force game value: opt_u opt_d p . f(x, u, d) over the samples, through hj::dynamics.
      double game = worst_start(ou);
      for (const auto& u : U.points) {
        double inner = worst_start(od);
        for (const auto& d : D.points) inner = better(od, inner, p_dot_f(sys, x, u.data(), K ? d.data() : dummy_d, p));
        game = better(ou, game, inner);
      }
      const float H = hamiltonian(sys, x, p);
      const float Hg = generic_hamiltonian(sys, x, p);
      EXPECT_NEAR(H, game, tol + gap) << "hamiltonian vs brute force";
      EXPECT_NEAR(Hg, game, tol + gap) << "generic_hamiltonian vs brute force";
      if constexpr (HasClosedFormHamiltonian<S>) {
        EXPECT_NEAR(sys.hamiltonian(x, p), Hg, tol) << "closed form vs generic";
      }

      // (b) optimal inputs: inside their sets and attaining the optimum of their own term.
      float u_star[M > 0 ? M : 1] = {}, d_star[K > 0 ? K : 1] = {};
      optimal_control(sys, x, p, u_star);
      optimal_disturbance(sys, x, p, d_star);
      EXPECT_TRUE(inside<M>(sys.control_set, u_star)) << "optimal control " << show(u_star, M) << " outside the set";
      EXPECT_TRUE(inside<K>(sys.disturbance_set, d_star)) << "worst disturbance " << show(d_star, K) << " outside the set";
      auto dot = [](const float* a, const float* b, int n) {
        double s = 0;
        for (int j = 0; j < n; ++j) s += double(a[j]) * b[j];
        return s;
      };
      double cu_norm = 0, cd_norm = 0;
      for (int j = 0; j < M; ++j) cu_norm += std::fabs(cu[j]) * (std::fabs(sys.control_set.lo[j]) + std::fabs(sys.control_set.hi[j]) + sys.control_set.radius);
      for (int j = 0; j < K; ++j) cd_norm += std::fabs(cd[j]) * (std::fabs(sys.disturbance_set.lo[j]) + std::fabs(sys.disturbance_set.hi[j]) + sys.disturbance_set.radius);
      const double tol_u = 1e-5 * (1.0 + cu_norm), tol_d = 1e-5 * (1.0 + cd_norm);
      if constexpr (M > 0) {
        double best = worst_start(ou);
        for (const auto& u : U.points) best = better(ou, best, dot(cu, u.data(), M));
        const double mine = dot(cu, u_star, M);
        EXPECT_LE(worse_by(ou, mine, best), tol_u) << "a sampled control beats the optimal control on p^T G u";
        EXPECT_LE(worse_by(ou, best, mine), tol_u + sampling_gap<M>(sys.control_set, U, cu))
            << "optimal control is far from the sampled optimum of p^T G u";
        EXPECT_NEAR(mine, sys.control_set.optimum(cu, ou), tol_u);
      }
      if constexpr (K > 0) {
        double best = worst_start(od);
        for (const auto& d : D.points) best = better(od, best, dot(cd, d.data(), K));
        const double mine = dot(cd, d_star, K);
        EXPECT_LE(worse_by(od, mine, best), tol_d) << "a sampled disturbance beats the worst-case one on p^T D d";
        EXPECT_LE(worse_by(od, best, mine), tol_d + sampling_gap<K>(sys.disturbance_set, D, cd))
            << "worst-case disturbance is far from the sampled optimum of p^T D d";
        EXPECT_NEAR(mine, sys.disturbance_set.optimum(cd, od), tol_d);
      }

      // The optimal pair realises H ...
      const double saddle = p_dot_f(sys, x, u_star, K ? d_star : dummy_d, p);
      EXPECT_NEAR(saddle, H, tol) << "p . f(x, u*, d*) != H";
      // (c) ... no sampled disturbance is better for the control than d* (against u*), and no sampled control
      // does better than u* (against d*).
      double worst_d_violation = -1e300, worst_u_violation = -1e300;
      for (const auto& d : D.points)
        worst_d_violation = std::max(worst_d_violation, worse_by(od, saddle, p_dot_f(sys, x, u_star, K ? d.data() : dummy_d, p)));
      for (const auto& u : U.points)
        worst_u_violation = std::max(worst_u_violation, worse_by(ou, saddle, p_dot_f(sys, x, u.data(), K ? d_star : dummy_d, p)));
      EXPECT_LE(worst_d_violation, tol) << "a sampled disturbance is worse for the control than the worst case";
      EXPECT_LE(worst_u_violation, tol) << "a sampled control beats the optimal control against d*";
    }
  }
}

// (d) the generic dissipation bound dominates |f_i(x, u, d)| over the sampled inputs and is tight; a closed form
// is never looser than it (a tighter one must still bound |dH/dp_i|: check_dissipation in test_solver_analytic).
TYPED_TEST(SystemContract, DissipationBoundsDominateEveryVelocity) {
  using S = typename TypeParam::S;
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  const S sys = TypeParam::make();
  const auto U = sample_set<M>(sys.control_set);
  const auto D = sample_set<K>(sys.disturbance_set);
  std::mt19937 rng(777);
  float dummy_d[1] = {0.0f};
  // For the tightness check the gap of a ball's samples is radius * |row| * delta per input.
  for (int trial = 0; trial < 25; ++trial) {
    const auto xv = random_state<TypeParam>(rng);
    const float* x = xv.data();
    SCOPED_TRACE("x = " + show(x, N));
    float alpha[N], alpha_generic[N];
    dissipation_bounds(sys, x, alpha);
    generic_dissipation_bounds(sys, x, alpha_generic);
    if constexpr (HasClosedFormDissipation<S>) {
      for (int i = 0; i < N; ++i) {
        EXPECT_LE(alpha[i], alpha_generic[i] + 1e-6 * (1 + alpha_generic[i])) << "dim " << i;
      }
    }
    double max_abs[N] = {};
    for (const auto& u : U.points)
      for (const auto& d : D.points) {
        float f[N];
        dynamics(sys, x, u.data(), K ? d.data() : dummy_d, f);
        for (int i = 0; i < N; ++i) max_abs[i] = std::max(max_abs[i], double(std::fabs(f[i])));
      }
    AffineTerms<S> t;
    evaluate_terms(sys, x, t);
    for (int i = 0; i < N; ++i) {
      const double tol = 1e-5 * (1.0 + alpha_generic[i]);
      EXPECT_GE(alpha_generic[i] + tol, max_abs[i]) << "dim " << i << ": bound below a sampled |f_i|";
      double gap = 0;
      if constexpr (M > 0) gap += sampling_gap<M>(sys.control_set, U, &t.G[i * M]);
      if constexpr (K > 0) gap += sampling_gap<K>(sys.disturbance_set, D, &t.D[i * K]);
      EXPECT_LE(alpha_generic[i], max_abs[i] + tol + gap) << "dim " << i << ": generic bound is not tight";
    }
  }
}

// The dynamics are the documented model equations: hj::dynamics (with fast_sincos inside) against a
// double-precision reference at random states and sampled inputs.
TYPED_TEST(SystemContract, DynamicsMatchTheModelEquations) {
  using S = typename TypeParam::S;
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  const S sys = TypeParam::make();
  const auto U = sample_set<M>(sys.control_set);
  const auto D = sample_set<K>(sys.disturbance_set);
  std::mt19937 rng(31);
  float dummy_d[1] = {0.0f};
  double worst = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    const auto xv = random_state<TypeParam>(rng);
    const auto& u = U.points[rng() % U.points.size()];
    const auto& d = D.points[rng() % D.points.size()];
    float f[N], alpha[N];
    dynamics(sys, xv.data(), u.data(), K ? d.data() : dummy_d, f);
    generic_dissipation_bounds(sys, xv.data(), alpha);
    double xd[N], ud[M > 0 ? M : 1] = {}, dd[K > 0 ? K : 1] = {}, ref[N];
    for (int i = 0; i < N; ++i) xd[i] = xv[i];
    for (int j = 0; j < M; ++j) ud[j] = u[j];
    for (int j = 0; j < K; ++j) dd[j] = d[j];
    TypeParam::reference(xd, ud, dd, ref);
    // float rounding of |f_i| <= alpha_i, plus sin/cos errors (2e-7) times state factors like the speed.
    double x_max = 0;
    for (int i = 0; i < N; ++i) x_max = std::max(x_max, std::fabs(xd[i]));
    for (int i = 0; i < N; ++i) {
      const double err = std::fabs(f[i] - ref[i]) / (1.0 + alpha[i] + x_max);
      worst = std::max(worst, err);
      EXPECT_LE(err, 1e-6) << "f_" << i << " at x = " << show(xv.data(), N) << ": " << f[i] << " vs " << ref[i];
    }
  }
  ::testing::Test::RecordProperty("worst_relative_dynamics_error", std::to_string(worst));
}

// (e) the SystemModel built by name agrees with the template functions on the same concrete system.
template <class Case>
void check_model_agrees() {
  using S = typename Case::S;
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  const S sys = Case::make();
  const auto model = make_model<Case>();
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->name(), Case::kName);
  EXPECT_EQ(model->state_dim(), N);
  EXPECT_EQ(model->control_dim(), M);
  EXPECT_EQ(model->disturbance_dim(), K);
  const auto names = model->state_names();
  ASSERT_EQ(static_cast<int>(names.size()), N);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size()) << "state names must be distinct";
  for (const auto& n : names) EXPECT_FALSE(n.empty());
  ASSERT_EQ(static_cast<int>(model->periodic_dims().size()), N);
  EXPECT_EQ(model->periodic_dims(), Case::periodic());
  EXPECT_EQ(model->has_avoid(), (requires(const double* y) { sys.avoid(y); }));

  std::mt19937 rng(99);
  for (int trial = 0; trial < 50; ++trial) {
    const auto xv = random_state<Case>(rng);
    const float* x = xv.data();
    std::vector<double> xd(xv.begin(), xv.end());
    std::normal_distribution<float> normal(0.0f, 1.0f);
    float p[N];
    for (float& v : p) v = normal(rng);
    SCOPED_TRACE("x = " + show(x, N) + ", p = " + show(p, N));
    float alpha[N];
    generic_dissipation_bounds(sys, x, alpha);
    double scale = 1.0;
    for (int i = 0; i < N; ++i) scale += std::fabs(p[i]) * alpha[i];

    EXPECT_NEAR(model->hamiltonian(x, p), hamiltonian(sys, x, p), 1e-6 * scale);
    float u1[M > 0 ? M : 1] = {}, u2[M > 0 ? M : 1] = {}, d1[K > 0 ? K : 1] = {}, d2[K > 0 ? K : 1] = {};
    model->optimal_control(x, p, u1);
    optimal_control(sys, x, p, u2);
    for (int j = 0; j < M; ++j) EXPECT_NEAR(u1[j], u2[j], 1e-6 * (1 + std::fabs(u2[j]))) << "control " << j;
    model->optimal_disturbance(x, p, d1);
    optimal_disturbance(sys, x, p, d2);
    for (int j = 0; j < K; ++j) EXPECT_NEAR(d1[j], d2[j], 1e-6 * (1 + std::fabs(d2[j]))) << "disturbance " << j;
    float f1[N], f2[N];
    model->dynamics(x, u2, K ? d2 : nullptr, f1);
    dynamics(sys, x, u2, K ? d2 : nullptr, f2);
    for (int i = 0; i < N; ++i) EXPECT_NEAR(f1[i], f2[i], 1e-6 * (1 + std::fabs(f2[i]))) << "dynamics " << i;
    EXPECT_DOUBLE_EQ(model->target(xd.data()), sys.target(xd.data()));
    if constexpr (requires(const double* y) { sys.avoid(y); }) {
      EXPECT_DOUBLE_EQ(model->avoid(xd.data()), sys.avoid(xd.data()));
    }
  }
}

TYPED_TEST(SystemContract, SystemModelAgreesWithTheTemplateFunctions) {
  if constexpr (!kRegistered<TypeParam>) {
    GTEST_SKIP() << TypeParam::kName << " is not registered by name";
  } else {
    check_model_agrees<TypeParam>();
  }
}

// parameters() is complete: rebuilding from it gives the same parameters and the same system.
template <class Case>
void check_parameters_round_trip() {
  constexpr int N = Case::S::kStateDim;
  const auto model = make_model<Case>();
  const json& params = model->parameters();
  ASSERT_TRUE(params.is_object());
  const json given = Case::params();
  for (const auto& [key, value] : given.items())
    EXPECT_EQ(params.value(key, json()), value) << "parameter " << key << " was not recorded as given";
  const auto again = make_system_from_json(Case::kName, params, Case::level());
  EXPECT_EQ(again->parameters(), params);
  EXPECT_EQ(again->parameters().dump(), params.dump());
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const auto xv = random_state<Case>(rng);
    std::vector<double> xd(xv.begin(), xv.end());
    float p[N];
    for (float& v : p) v = std::normal_distribution<float>(0.0f, 1.0f)(rng);
    EXPECT_EQ(again->hamiltonian(xv.data(), p), model->hamiltonian(xv.data(), p));
    EXPECT_EQ(again->target(xd.data()), model->target(xd.data()));
  }
}

TYPED_TEST(SystemContract, ParametersRoundTripThroughJson) {
  if constexpr (!kRegistered<TypeParam>) {
    GTEST_SKIP() << TypeParam::kName << " is not registered by name";
  } else {
    check_parameters_round_trip<TypeParam>();
  }
}

// ------------------------------------------------------------------------------------------------ specifics

TEST(SigGame, DefenderBoxGivesTheBoxOptimum) {
  SigGameParams sp;
  sp.attacker_speed = 0.8;
  sp.defender_speed = 1.2;
  sp.defender_box = true;
  const Sig1v1 box(sp);
  sp.defender_box = false;
  const Sig1v1 disk(sp);
  auto doc = config::load_string("attacker_speed: 0.8\ndefender_speed: 1.2\ndefender_set: box\n");
  const auto root = doc.root();
  const auto model = make_system("sig_1v1", &root);
  EXPECT_EQ(model->parameters().at("defender_set"), "box");
  std::mt19937 rng(3);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int trial = 0; trial < 100; ++trial) {
    float x[4], p[4];
    for (float& v : x) v = normal(rng);
    for (float& v : p) v = normal(rng);
    if (trial == 0) p[2] = 0.0f;
    SCOPED_TRACE("p = " + show(p, 4));
    const float expected = -0.8f * std::hypot(p[0], p[1]) + 1.2f * (std::fabs(p[2]) + std::fabs(p[3]));
    EXPECT_NEAR(hamiltonian(box, x, p), expected, 1e-5);
    EXPECT_NEAR(generic_hamiltonian(box, x, p), expected, 1e-5);
    EXPECT_NEAR(model->hamiltonian(x, p), expected, 1e-5);
    // The box contains the disk: the defender does at least as well with it.
    EXPECT_GE(hamiltonian(box, x, p) + 1e-6f, hamiltonian(disk, x, p));
    float d[2];
    model->optimal_disturbance(x, p, d);
    for (int j = 0; j < 2; ++j) {
      const float c = p[2 + j];
      EXPECT_FLOAT_EQ(d[j], c > 0 ? 1.2f : (c < 0 ? -1.2f : 0.0f)) << "component " << j << " is not the box corner";
    }
    float u[2];
    model->optimal_control(x, p, u);
    const float n = std::hypot(p[0], p[1]);
    EXPECT_NEAR(u[0], -0.8f * p[0] / n, 1e-5);
    EXPECT_NEAR(u[1], -0.8f * p[1] / n, 1e-5);
  }
  // An unknown defender_set is an error naming the key and the choices.
  auto bad = config::load_string("defender_set: square\n");
  const auto bad_root = bad.root();
  try {
    make_system("sig_1v1", &bad_root);
    ADD_FAILURE() << "defender_set: square accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("defender_set"));
    EXPECT_THAT(e.what(), HasSubstr("box"));
  }
}

// REFERENCE fix: the disturbance torque plays against the controller, so with the control minimising the
// cost-to-go the worst case pushes each rate the way V increases: d_i = +dmax_i when dV/d(rate_i) > 0.
TEST(Quadrotor, WorstCaseDisturbanceFollowsTheRateGradient) {
  const auto model = make_system("quadrotor_6d", nullptr, 1.3);
  QuadrotorParams qp;
  qp.level = 1.3;
  const Quadrotor6d sys(qp);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> angle(-1.3f, 1.3f), rate(-3.0f, 3.0f);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    float x[6] = {angle(rng), angle(rng), angle(rng), rate(rng), rate(rng), rate(rng)};
    float p[6];
    for (float& v : p) v = normal(rng);
    SCOPED_TRACE("p = " + show(p, 6));
    float d[3], u[3], dt[3];
    model->optimal_disturbance(x, p, d);
    model->optimal_control(x, p, u);
    optimal_disturbance(sys, x, p, dt);
    for (int i = 0; i < 3; ++i) {
      const float dmax = static_cast<float>(1.3 * qp.torque_bound[i]);
      const float umax = static_cast<float>(qp.torque_bound[i]);
      const float g = p[3 + i];
      EXPECT_FLOAT_EQ(d[i], g > 0 ? dmax : -dmax) << "axis " << i << ": dV/d(rate) = " << g;
      EXPECT_FLOAT_EQ(dt[i], d[i]);
      EXPECT_FLOAT_EQ(u[i], g > 0 ? -umax : umax) << "axis " << i << ": the control must oppose the gradient";
    }
    // The worst case raises dV/dt at least as much as its opposite.
    float minus_d[3] = {-d[0], -d[1], -d[2]};
    float f_plus[6], f_minus[6];
    model->dynamics(x, u, d, f_plus);
    model->dynamics(x, u, minus_d, f_minus);
    double plus = 0, minus = 0;
    for (int i = 0; i < 6; ++i) {
      plus += double(p[i]) * f_plus[i];
      minus += double(p[i]) * f_minus[i];
    }
    EXPECT_GE(plus, minus);
    // The angle components of the gradient do not change the torques.
    float p_rates[6] = {0, 0, 0, p[3], p[4], p[5]}, d2[3];
    model->optimal_disturbance(x, p_rates, d2);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(d2[i], d[i]);
  }
}

// quadrotor_6d is solved as Quadrotor5d (no yaw) broadcast along psi: the reduced system is the full one
// with psi dropped, wherever the value does not depend on psi (dV/dpsi = 0).
TEST(Quadrotor, ReducedModelIsTheFullModelWithoutYaw) {
  constexpr int kFrom[5] = {0, 1, 3, 4, 5};
  for (double level : {0.0, 1.3}) {
    SCOPED_TRACE("level " + std::to_string(level));
    QuadrotorParams qp;
    qp.level = level;
    const Quadrotor6d full(qp);
    const Quadrotor5d reduced(qp);
    const auto model = make_system("quadrotor_6d", nullptr, level);
    std::mt19937 rng(41);
    std::uniform_real_distribution<float> angle(-1.3f, 1.3f), rate(-3.0f, 3.0f);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (int trial = 0; trial < 200; ++trial) {
      float x6[6] = {angle(rng), angle(rng), angle(rng), rate(rng), rate(rng), rate(rng)};
      float p6[6];
      for (float& v : p6) v = normal(rng);
      p6[2] = 0.0f;
      float x5[5], p5[5];
      for (int i = 0; i < 5; ++i) {
        x5[i] = x6[kFrom[i]];
        p5[i] = p6[kFrom[i]];
      }
      SCOPED_TRACE("x = " + show(x6, 6) + ", p = " + show(p6, 6));
      float alpha6[6], alpha5[5];
      dissipation_bounds(full, x6, alpha6);
      dissipation_bounds(reduced, x5, alpha5);
      double scale = 1.0;
      for (int i = 0; i < 6; ++i) scale += std::fabs(p6[i]) * alpha6[i];
      const float h6 = hamiltonian(full, x6, p6);
      EXPECT_NEAR(hamiltonian(reduced, x5, p5), h6, 2e-6 * scale);
      EXPECT_NEAR(generic_hamiltonian(reduced, x5, p5), h6, 2e-6 * scale);
      EXPECT_NEAR(model->hamiltonian(x6, p6), h6, 2e-6 * scale);
      for (int i = 0; i < 5; ++i) EXPECT_NEAR(alpha5[i], alpha6[kFrom[i]], 1e-6 * (1 + alpha6[kFrom[i]])) << "dim " << i;
      float u5[3], u6[3], d5[3], d6[3];
      optimal_control(reduced, x5, p5, u5);
      optimal_control(full, x6, p6, u6);
      optimal_disturbance(reduced, x5, p5, d5);
      optimal_disturbance(full, x6, p6, d6);
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(u5[j], u6[j]);
        EXPECT_EQ(d5[j], d6[j]);
      }
      double xd6[6], xd5[5];
      for (int i = 0; i < 6; ++i) xd6[i] = x6[i];
      for (int i = 0; i < 5; ++i) xd5[i] = x5[i];
      EXPECT_EQ(reduced.target(xd5), full.target(xd6));
      // Nothing but psi' depends on psi.
      float y6[6] = {x6[0], x6[1], angle(rng), x6[3], x6[4], x6[5]};
      EXPECT_EQ(hamiltonian(full, y6, p6), h6);
    }
  }
}

// model->solve (reduced and broadcast) against the direct 6D solve of the same problem.
TEST(Quadrotor, ReducedSolveIsConstantAlongYawAndMatchesTheFullSolve) {
  const auto model = make_system("quadrotor_6d", nullptr, 1.3);
  QuadrotorParams qp;
  qp.level = 1.3;
  const Quadrotor6d full(qp);
  const Grid grid(GridSpec{{-1.0, -1.0, -1.0, -3.0, -3.0, -3.0}, {1.0, 1.0, 1.0, 3.0, 3.0, 3.0}, {5, 5, 4, 5, 5, 5}, {}});
  ReachabilityProblem problem;
  problem.mode = ProblemMode::max_over_time;
  problem.target = sample(grid, [&](const double* x) { return full.target(x); });
  SolverSettings settings;
  TimeSettings time;
  time.horizon = 0.02;
  // Both solves take the same steps: below the 6D grid's CFL step, which psi' makes the smaller of the two.
  time.max_step = 0.9 * detail::cfl_time_step(grid, detail::dissipation_over_grid(grid, full), settings);
  const auto via_model = model->solve(grid, problem, settings, time, {});
  const auto direct = solve(grid, full, problem, settings, time);
  ASSERT_EQ(via_model.values.size(), static_cast<std::size_t>(grid.size()));
  ASSERT_EQ(direct.values.size(), via_model.values.size());
  EXPECT_NEAR(via_model.time_reached, 0.02, 1e-12);
  EXPECT_GT(via_model.steps, 0);
  const Index psi_stride = grid.stride(2);
  double worst = 0.0, scale = 0.0;
  for (Index k = 0; k < grid.size(); ++k) {
    int m[kMaxDims];
    grid.unflatten(k, m);
    // Constant along psi.
    const Index first = k - m[2] * psi_stride;
    EXPECT_EQ(via_model.values[k], via_model.values[first]) << "node " << k;
    worst = std::max(worst, double(std::fabs(via_model.values[k] - direct.values[k])));
    scale = std::max(scale, double(std::fabs(direct.values[k])));
  }
  EXPECT_EQ(via_model.steps, direct.steps);
  // The same steps of the same scheme; p_psi is zero everywhere in the full solve and adds exact zeros.
  EXPECT_LE(worst, 1e-6 * scale) << "max |reduced - full| = " << worst << " of max |V| = " << scale;
  RecordProperty("reduced_vs_full_max_abs_diff", std::to_string(worst));
}

TEST(Quadrotor, LevelZeroHasNoDisturbanceAndLevelsAddLinearly) {
  const auto level0 = make_system("quadrotor_6d", nullptr);  // default level 0
  const auto level0_explicit = make_system("quadrotor_6d", nullptr, 0.0);
  const auto level13 = make_system("quadrotor_6d", nullptr, 1.3);
  const Quadrotor6d sys0{QuadrotorParams{}};
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(sys0.disturbance_set.lo[j], 0.0f);
    EXPECT_EQ(sys0.disturbance_set.hi[j], 0.0f);
  }
  const QuadrotorParams qp;
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> angle(-1.3f, 1.3f), rate(-3.0f, 3.0f);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int trial = 0; trial < 100; ++trial) {
    float x[6] = {angle(rng), angle(rng), angle(rng), rate(rng), rate(rng), rate(rng)};
    float p[6];
    for (float& v : p) v = normal(rng);
    SCOPED_TRACE("p = " + show(p, 6));
    float d[3] = {1, 1, 1};
    level0->optimal_disturbance(x, p, d);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(d[i], 0.0f) << "level 0 must have zero disturbance";
    EXPECT_EQ(level0->hamiltonian(x, p), level0_explicit->hamiltonian(x, p));
    // H(level L) = H(level 0) + L sum_i torque_bound_i |p_rate_i| / I_i.
    const double inertia[3] = {qp.ixx, qp.iyy, qp.izz};
    double extra = 0, scale = 1;
    for (int i = 0; i < 3; ++i) {
      extra += 1.3 * qp.torque_bound[i] * std::fabs(p[3 + i]) / inertia[i];
      scale += qp.torque_bound[i] * std::fabs(p[3 + i]) / inertia[i];
    }
    EXPECT_NEAR(level13->hamiltonian(x, p) - level0->hamiltonian(x, p), extra, 1e-5 * (scale + std::fabs(extra)) * 10);
  }
  EXPECT_THROW(make_system("quadrotor_6d", nullptr, -0.5), std::invalid_argument);
}

// ------------------------------------------------------------------------------------------------ registry

TEST(Registry, EveryRegisteredSystemIsInTheContractSuite) {
  const auto names = system_names();
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size()) << "duplicate system names";
  for (const auto& n : names)
    EXPECT_TRUE(kCoveredSystems.contains(n)) << "system " << n << " is registered but has no case in the contract suite";
  for (const auto& n : kCoveredSystems)
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n << " is no longer registered";
}

TEST(Registry, UnknownSystemListsTheKnownOnes) {
  try {
    make_system("sig_2v2", nullptr);
    FAIL() << "unknown system accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("sig_2v2"));
    for (const auto& n : system_names()) EXPECT_THAT(e.what(), HasSubstr(n));
  }
}

// Every registered system by name (including any added later without a typed case): defaults build, the optimal
// inputs realise H, the parameters round-trip, unknown parameters and undeclared levels are refused.
class RegisteredSystem : public ::testing::TestWithParam<std::string> {};

TEST_P(RegisteredSystem, DefaultsBuildAndOptimalInputsRealiseTheHamiltonian) {
  const auto model = make_system(GetParam(), nullptr);
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->name(), GetParam());
  const int n = model->state_dim();
  ASSERT_GE(n, 1);
  ASSERT_LE(n, 6);
  EXPECT_EQ(static_cast<int>(model->state_names().size()), n);
  EXPECT_EQ(static_cast<int>(model->periodic_dims().size()), n);
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> small(-0.5f, 0.5f);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<float> x(n), p(n), u(std::max(1, model->control_dim())), d(std::max(1, model->disturbance_dim())), f(n);
    for (float& v : x) v = small(rng);
    for (float& v : p) v = normal(rng);
    model->optimal_control(x.data(), p.data(), u.data());
    model->optimal_disturbance(x.data(), p.data(), d.data());
    model->dynamics(x.data(), u.data(), d.data(), f.data());
    double pf = 0, scale = 1;
    for (int i = 0; i < n; ++i) {
      pf += double(p[i]) * f[i];
      scale += std::fabs(p[i] * f[i]);
    }
    EXPECT_NEAR(pf, model->hamiltonian(x.data(), p.data()), 1e-5 * scale);
    std::vector<double> xd(x.begin(), x.end());
    EXPECT_TRUE(std::isfinite(model->target(xd.data())));
    if (model->has_avoid()) {
      EXPECT_TRUE(std::isfinite(model->avoid(xd.data())));
    }
  }
}

TEST_P(RegisteredSystem, ParametersRoundTripAndUnknownKeysAreRefused) {
  const auto model = make_system(GetParam(), nullptr);
  const json& params = model->parameters();
  ASSERT_TRUE(params.is_object());
  ASSERT_FALSE(params.empty()) << "parameters() must record the defaults";
  EXPECT_EQ(make_system_from_json(GetParam(), params)->parameters(), params);
  // The same through a YAML config map.
  auto doc = config::load_string(params.dump(), "params");
  const auto root = doc.root();
  EXPECT_EQ(make_system(GetParam(), &root)->parameters(), params);

  // A misspelt parameter is refused with a suggestion.
  const std::string key = params.begin().key();
  json typo = params;
  typo.erase(key);
  typo[key + "x"] = params.begin().value();
  try {
    make_system_from_json(GetParam(), typo);
    ADD_FAILURE() << "misspelt parameter " << key << "x accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(key + "x"));
    EXPECT_THAT(e.what(), HasSubstr("did you mean"));
    EXPECT_THAT(e.what(), HasSubstr(key));
  }
}

TEST_P(RegisteredSystem, LevelsOnlyForSystemsWithLevels) {
  if (GetParam() == "quadrotor_6d") {
    EXPECT_NO_THROW(make_system(GetParam(), nullptr, 0.5));
    return;
  }
  try {
    make_system(GetParam(), nullptr, 0.5);
    ADD_FAILURE() << GetParam() << " accepted a disturbance level";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(GetParam()));
    EXPECT_THAT(e.what(), HasSubstr("level"));
  }
}

INSTANTIATE_TEST_SUITE_P(AllSystems, RegisteredSystem, ::testing::ValuesIn(system_names()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace hjarl::hj
