#include "sim_test_support.hpp"

#include "../support/solve_from_yaml.hpp"

#include <atomic>
#include <cstdlib>
#include <map>
#include <new>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/solve_config.hpp"

// ------------------------------------------------------------------ allocation counter (this executable only)
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace hjarl::sim::test {

std::uint64_t allocation_count() { return g_allocations.load(std::memory_order_relaxed); }

namespace {
hj::ValueFunction solve_one(const std::string& yaml) { return testing::solve_from_yaml(yaml, "test_sim"); }
}  // namespace

const hj::ValueFunction& sig_1v1() {
  static const hj::ValueFunction vf = solve_one(R"(
value_functions:
  - name: sig_1v1
    system: sig_1v1
    parameters: {attacker_speed: 1.0, defender_speed: 1.5, capture_radius: 0.1, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1, -1, -1], hi: [1, 1, 1, 1], points: [25, 25, 25, 25]}
    mode: reach_avoid
    time: {horizon: 2.5}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)");
  return vf;
}

const hj::ValueFunction& sig_1v0() {
  static const hj::ValueFunction vf = solve_one(R"(
value_functions:
  - name: sig_1v0
    system: sig_1v0
    parameters: {attacker_speed: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1], hi: [1, 1], points: [41, 41]}
    mode: brt
    time: {horizon: 2.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)");
  return vf;
}

const hj::ValueFunction& dubins_1v0() {
  static const hj::ValueFunction vf = solve_one(R"(
value_functions:
  - name: dubins_1v0
    system: dubins_1v0
    parameters: {speed: 0.22, attacker_max_turn: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1.1, -1.1, -3.141592653589793], hi: [1.1, 1.1, 3.141592653589793], points: [41, 41, 36],
           periodic: [false, false, true]}
    mode: brt
    time: {horizon: 15.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)");
  return vf;
}

const hj::ValueFunction& quadrotor_at_level(double level) {
  static std::map<double, hj::ValueFunction> solved;
  if (const auto it = solved.find(level); it != solved.end()) return it->second;
  return solved.emplace(level, solve_one(R"(
value_functions:
  - name: quadrotor
    system: quadrotor_6d
    parameters: {ixx: 1.4e-5, iyy: 1.4e-5, izz: 2.17e-5, torque_bound: [5.3e-3, 5.3e-3, 1.43e-4]}
    levels: [)" + std::to_string(level) + R"(]
    grid:
      lo: [-1.3089969389957472, -1.3089969389957472, -1.3089969389957472, -3.141592653589793, -3.141592653589793, -3.141592653589793]
      hi: [1.3089969389957472, 1.3089969389957472, 1.3089969389957472, 3.141592653589793, 3.141592653589793, 3.141592653589793]
      points: [9, 9, 9, 9, 9, 9]
    mode: max_over_time
    time: {horizon: 0.5}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)")).first->second;
}

const hj::ValueFunction& quadrotor_level1() { return quadrotor_at_level(1.0); }

}  // namespace hjarl::sim::test
