#include "hjarl/hj/systems/dubins_game.hpp"

#include "systems/model.hpp"

namespace hjarl::hj::systems {

static DubinsGameParams parse(const config::Node* p, nlohmann::json& j, bool game) {
  DubinsGameParams s;
  s.speed = positive_param(p, j, "speed", s.speed);
  s.attacker_max_turn = positive_param(p, j, "attacker_max_turn", s.attacker_max_turn);
  if (game) {
    s.defender_max_turn = positive_param(p, j, "defender_max_turn", s.defender_max_turn);
    s.capture_radius = positive_param(p, j, "capture_radius", s.capture_radius);
  }
  s.destinations = rectangles_param(p, j, "destinations", s.destinations);
  return s;
}

std::unique_ptr<SystemModel> make_dubins_1v0(const config::Node* p, std::optional<double> level) {
  no_level(level, "dubins_1v0");
  nlohmann::json j = nlohmann::json::object();
  const auto s = parse(p, j, false);
  return std::make_unique<Model<Dubins1v0>>("dubins_1v0", Dubins1v0(s), j,
                                            std::vector<std::string>{"x_A", "y_A", "theta_A"},
                                            std::vector<bool>{false, false, true});
}

std::unique_ptr<SystemModel> make_dubins_1v1(const config::Node* p, std::optional<double> level) {
  no_level(level, "dubins_1v1");
  nlohmann::json j = nlohmann::json::object();
  const auto s = parse(p, j, true);
  return std::make_unique<Model<Dubins1v1>>(
      "dubins_1v1", Dubins1v1(s), j, std::vector<std::string>{"x_A", "y_A", "theta_A", "x_D", "y_D", "theta_D"},
      std::vector<bool>{false, false, true, false, false, true});
}

}  // namespace hjarl::hj::systems
