#include "hjarl/hj/systems/quadrotor_6d.hpp"

#include "systems/model.hpp"

namespace hjarl::hj::systems {
namespace {

// quadrotor_6d, solved on the grid without psi (Quadrotor5d) and broadcast along psi.
class Quadrotor6dModel final : public SystemModel {
 public:
  Quadrotor6dModel(const QuadrotorParams& params, nlohmann::json json)
      : full_("quadrotor_6d", Quadrotor6d(params), std::move(json),
              std::vector<std::string>{"phi", "theta", "psi", "p", "q", "r"}, std::vector<bool>(6, false)),
        reduced_(params) {}

  const std::string& name() const override { return full_.name(); }
  int state_dim() const override { return 6; }
  int control_dim() const override { return 3; }
  int disturbance_dim() const override { return 3; }
  std::vector<std::string> state_names() const override { return full_.state_names(); }
  std::vector<bool> periodic_dims() const override { return full_.periodic_dims(); }
  const nlohmann::json& parameters() const override { return full_.parameters(); }
  double target(const double* x) const override { return full_.target(x); }
  bool has_avoid() const override { return false; }
  double avoid(const double* x) const override { return full_.avoid(x); }
  void optimal_control(const float* x, const float* p, float* u) const override { full_.optimal_control(x, p, u); }
  void optimal_disturbance(const float* x, const float* p, float* d) const override {
    full_.optimal_disturbance(x, p, d);
  }
  float hamiltonian(const float* x, const float* p) const override { return full_.hamiltonian(x, p); }
  // 2: the rates' dissipation bound is the Hamiltonian's Lipschitz constant |dmax - umax| / I, not umax + dmax.
  int numerics_revision() const override { return 2; }
  void dynamics(const float* x, const float* u, const float* d, float* xdot) const override {
    full_.dynamics(x, u, d, xdot);
  }

  SolveResult solve(const Grid& grid, const ReachabilityProblem& problem, const SolverSettings& settings,
                    const TimeSettings& time,
                    const std::function<void(const SolveProgress&)>& progress) const override {
    if (grid.ndim() != 6)
      throw std::invalid_argument("quadrotor_6d: the grid has " + std::to_string(grid.ndim()) + " dimensions, expected 6");
    if (problem.target.size() != static_cast<std::size_t>(grid.size()))
      throw std::invalid_argument("quadrotor_6d: target has " + std::to_string(problem.target.size()) +
                                  " values, the grid has " + std::to_string(grid.size()));
    if (!problem.avoid.empty()) throw std::invalid_argument("quadrotor_6d: has no avoid set");
    constexpr int kPsi = 2;
    GridSpec full = grid.spec(), spec;
    for (int d = 0; d < 6; ++d) {
      if (d == kPsi) continue;
      spec.lo.push_back(full.lo[d]);
      spec.hi.push_back(full.hi[d]);
      spec.points.push_back(full.points[d]);
      spec.periodic.push_back(full.periodic[d]);
    }
    const Grid small(spec);
    const Index inner = grid.stride(kPsi), psi_points = grid.points(kPsi);
    // l does not depend on psi: the reduced target is the psi = lo slice of the full one.
    ReachabilityProblem reduced;
    reduced.mode = problem.mode;
    reduced.target.resize(static_cast<std::size_t>(small.size()));
    for (Index k = 0; k < small.size(); ++k) {
      const Index outer = k / inner, rest = k % inner;
      reduced.target[k] = problem.target[outer * psi_points * inner + rest];
    }
    // The reduced problem's own CFL step: psi' bounds no step of it (the 6D grid's bound, with psi', would take
    // 3 to 5 % more steps and a pass over 15x the nodes to compute).
    auto result = hj::solve(small, reduced_, reduced, settings, time, progress);
    auto broadcast = [&](const std::vector<float>& v) {
      std::vector<float> out(static_cast<std::size_t>(grid.size()));
#pragma omp parallel for schedule(static)
      for (Index k = 0; k < grid.size(); ++k) {
        const Index outer = k / (psi_points * inner), rest = k % inner;
        out[k] = v[outer * inner + rest];
      }
      return out;
    };
    result.values = broadcast(result.values);
    for (auto& s : result.slices) s = broadcast(s);
    return result;
  }

 private:
  Model<Quadrotor6d> full_;
  Quadrotor5d reduced_;
};

}  // namespace

std::unique_ptr<SystemModel> make_quadrotor_6d(const config::Node* p, std::optional<double> level) {
  nlohmann::json j = nlohmann::json::object();
  QuadrotorParams s;
  s.ixx = positive_param(p, j, "ixx", s.ixx);
  s.iyy = positive_param(p, j, "iyy", s.iyy);
  s.izz = positive_param(p, j, "izz", s.izz);
  if (p && p->has("torque_bound")) {
    const auto v = p->get<std::vector<double>>("torque_bound");
    if (v.size() != 3 || v[0] <= 0 || v[1] <= 0 || v[2] <= 0)
      p->at("torque_bound").fail("expected three positive torques [x, y, z] in N m");
    s.torque_bound = {v[0], v[1], v[2]};
  }
  j["torque_bound"] = s.torque_bound;
  s.level = level.value_or(0.0);
  if (!(s.level >= 0.0)) throw std::invalid_argument("quadrotor_6d: level must be >= 0");
  return std::make_unique<Quadrotor6dModel>(s, j);
}

}  // namespace hjarl::hj::systems
