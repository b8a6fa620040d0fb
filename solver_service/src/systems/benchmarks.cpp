// The field's benchmark problems and the closed-form test problems.
#include "hjarl/hj/systems/air3d.hpp"
#include "hjarl/hj/systems/double_integrator.hpp"
#include "hjarl/hj/systems/isotropic.hpp"
#include "hjarl/hj/systems/plane4d.hpp"
#include "systems/model.hpp"

namespace hjarl::hj::systems {

std::unique_ptr<SystemModel> make_air3d(const config::Node* p, std::optional<double> level) {
  no_level(level, "air3d");
  nlohmann::json j = nlohmann::json::object();
  Air3dParams s;
  s.evader_speed = positive_param(p, j, "evader_speed", s.evader_speed);
  s.pursuer_speed = positive_param(p, j, "pursuer_speed", s.pursuer_speed);
  s.evader_max_turn = positive_param(p, j, "evader_max_turn", s.evader_max_turn);
  s.pursuer_max_turn = positive_param(p, j, "pursuer_max_turn", s.pursuer_max_turn);
  s.collision_radius = positive_param(p, j, "collision_radius", s.collision_radius);
  return std::make_unique<Model<Air3d>>("air3d", Air3d(s), j, std::vector<std::string>{"x", "y", "psi"},
                                        std::vector<bool>{false, false, true});
}

std::unique_ptr<SystemModel> make_plane4d(const config::Node* p, std::optional<double> level) {
  no_level(level, "plane4d");
  nlohmann::json j = nlohmann::json::object();
  Plane4dParams s;
  s.max_turn = positive_param(p, j, "max_turn", s.max_turn);
  s.min_acceleration = param(p, j, "min_acceleration", s.min_acceleration);
  s.max_acceleration = param(p, j, "max_acceleration", s.max_acceleration);
  if (!(s.min_acceleration < s.max_acceleration))
    throw std::invalid_argument("plane4d: min_acceleration must be below max_acceleration");
  for (const char* key : {"target_center", "target_width"}) {
    auto& field = std::string_view(key) == "target_center" ? s.target_center : s.target_width;
    if (p && p->has(key)) {
      const auto v = p->get<std::vector<double>>(key);
      if (v.size() != 4) p->at(key).fail("expected 4 numbers");
      for (int i = 0; i < 4; ++i) field[i] = v[i];
    }
    j[key] = field;
  }
  return std::make_unique<Model<Plane4d>>("plane4d", Plane4d(s), j, std::vector<std::string>{"x", "y", "theta", "v"},
                                          std::vector<bool>{false, false, true, false});
}

template <int N>
static std::unique_ptr<SystemModel> make_isotropic(const char* name, const config::Node* p, std::optional<double> level) {
  no_level(level, name);
  nlohmann::json j = nlohmann::json::object();
  const double speed = positive_param(p, j, "speed", 1.0);
  const double radius = positive_param(p, j, "radius", 0.5);
  std::vector<std::string> names;
  for (int i = 0; i < N; ++i) names.push_back("x" + std::to_string(i));
  return std::make_unique<Model<Isotropic<N>>>(name, Isotropic<N>(speed, radius), j, names, std::vector<bool>(N, false));
}

std::unique_ptr<SystemModel> make_isotropic_2d(const config::Node* p, std::optional<double> level) {
  return make_isotropic<2>("isotropic_2d", p, level);
}
std::unique_ptr<SystemModel> make_isotropic_3d(const config::Node* p, std::optional<double> level) {
  return make_isotropic<3>("isotropic_3d", p, level);
}

std::unique_ptr<SystemModel> make_double_integrator(const config::Node* p, std::optional<double> level) {
  no_level(level, "double_integrator");
  nlohmann::json j = nlohmann::json::object();
  const double umax = positive_param(p, j, "max_acceleration", 1.0);
  const double radius = positive_param(p, j, "radius", 0.05);
  return std::make_unique<Model<DoubleIntegrator>>("double_integrator", DoubleIntegrator(umax, radius), j,
                                                   std::vector<std::string>{"position", "velocity"},
                                                   std::vector<bool>(2, false));
}

}  // namespace hjarl::hj::systems
