#pragma once
// SystemModel over a concrete system type (private to the registry's translation units).
#include <string>
#include <utility>
#include <vector>

#include "hjarl/hj/hamiltonian.hpp"
#include "hjarl/hj/hji_solver.hpp"
#include "hjarl/hj/system_model.hpp"
#include "hjarl/hj/systems/shapes.hpp"

namespace hjarl::hj::systems {

template <class S>
class Model final : public SystemModel {
 public:
  Model(std::string name, S sys, nlohmann::json params, std::vector<std::string> names, std::vector<bool> periodic)
      : name_(std::move(name)), sys_(std::move(sys)), params_(std::move(params)), names_(std::move(names)),
        periodic_(std::move(periodic)) {}

  const std::string& name() const override { return name_; }
  int state_dim() const override { return S::kStateDim; }
  int control_dim() const override { return S::kControlDim; }
  int disturbance_dim() const override { return S::kDisturbanceDim; }
  std::vector<std::string> state_names() const override { return names_; }
  std::vector<bool> periodic_dims() const override { return periodic_; }
  const nlohmann::json& parameters() const override { return params_; }
  double target(const double* x) const override { return sys_.target(x); }
  bool has_avoid() const override { return requires(const double* x) { sys_.avoid(x); }; }
  double avoid(const double* x) const override {
    if constexpr (requires(const double* y) { sys_.avoid(y); }) return sys_.avoid(x);
    return -1.0;
  }
  void optimal_control(const float* x, const float* p, float* u) const override {
    hj::optimal_control(sys_, x, p, u);
  }
  void optimal_disturbance(const float* x, const float* p, float* d) const override {
    hj::optimal_disturbance(sys_, x, p, d);
  }
  float hamiltonian(const float* x, const float* p) const override { return hj::hamiltonian(sys_, x, p); }
  void dynamics(const float* x, const float* u, const float* d, float* xdot) const override {
    hj::dynamics(sys_, x, u, d, xdot);
  }
  SolveResult solve(const Grid& grid, const ReachabilityProblem& problem, const SolverSettings& settings,
                    const TimeSettings& time,
                    const std::function<void(const SolveProgress&)>& progress) const override {
    return hj::solve(grid, sys_, problem, settings, time, progress);
  }
  const S& system() const { return sys_; }

 private:
  std::string name_;
  S sys_;
  nlohmann::json params_;
  std::vector<std::string> names_;
  std::vector<bool> periodic_;
};

// Reads an optional double parameter, records it in `json`.
inline double param(const config::Node* p, nlohmann::json& json, const char* key, double default_value) {
  const double v = p ? p->get<double>(key, default_value) : default_value;
  json[key] = v;
  return v;
}
inline double positive_param(const config::Node* p, nlohmann::json& json, const char* key, double default_value) {
  const double v = p ? p->get_positive(key, default_value) : default_value;
  json[key] = v;
  return v;
}

// destinations: [[x_min, x_max, y_min, y_max], ...]
inline std::vector<Rectangle> rectangles_param(const config::Node* p, nlohmann::json& json, const char* key,
                                               std::vector<Rectangle> default_value) {
  if (p && p->has(key)) {
    default_value.clear();
    const auto list = p->at(key);
    for (const auto& item : list.items()) {
      const auto r = item.as<std::vector<double>>();
      if (r.size() != 4 || !(r[0] < r[1]) || !(r[2] < r[3]))
        item.fail("expected [x_min, x_max, y_min, y_max] with x_min < x_max and y_min < y_max");
      default_value.push_back({r[0], r[1], r[2], r[3]});
    }
    if (default_value.empty()) list.fail("needs at least one rectangle");
  }
  auto& out = json[key] = nlohmann::json::array();
  for (const auto& r : default_value) out.push_back({r.x_min, r.x_max, r.y_min, r.y_max});
  return default_value;
}

inline void no_level(std::optional<double> level, const char* system) {
  if (level)
    throw std::invalid_argument(std::string("system ") + system +
                                " has no disturbance levels; remove \"levels\"/\"level\" from its entry");
}

}  // namespace hjarl::hj::systems
