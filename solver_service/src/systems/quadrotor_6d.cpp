#include "hjarl/hj/systems/quadrotor_6d.hpp"

#include "systems/model.hpp"

namespace hjarl::hj::systems {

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
  return std::make_unique<Model<Quadrotor6d>>("quadrotor_6d", Quadrotor6d(s), j,
                                              std::vector<std::string>{"phi", "theta", "psi", "p", "q", "r"},
                                              std::vector<bool>(6, false));
}

}  // namespace hjarl::hj::systems
