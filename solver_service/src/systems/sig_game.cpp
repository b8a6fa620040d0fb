#include "hjarl/hj/systems/sig_game.hpp"

#include "systems/model.hpp"

namespace hjarl::hj::systems {

static SigGameParams parse(const config::Node* p, nlohmann::json& j) {
  SigGameParams s;
  s.attacker_speed = positive_param(p, j, "attacker_speed", s.attacker_speed);
  s.defender_speed = positive_param(p, j, "defender_speed", s.defender_speed);
  s.capture_radius = positive_param(p, j, "capture_radius", s.capture_radius);
  s.destinations = rectangles_param(p, j, "destinations", s.destinations);
  const std::string set = p ? p->get_enum("defender_set", {"disk", "box"}, "disk") : "disk";
  s.defender_box = set == "box";
  j["defender_set"] = set;
  return s;
}

std::unique_ptr<SystemModel> make_sig_1v1(const config::Node* p, std::optional<double> level) {
  no_level(level, "sig_1v1");
  nlohmann::json j = nlohmann::json::object();
  const auto s = parse(p, j);
  return std::make_unique<Model<Sig1v1>>("sig_1v1", Sig1v1(s), j, std::vector<std::string>{"x_A", "y_A", "x_D", "y_D"},
                                         std::vector<bool>(4, false));
}

std::unique_ptr<SystemModel> make_sig_1v0(const config::Node* p, std::optional<double> level) {
  no_level(level, "sig_1v0");
  nlohmann::json j = nlohmann::json::object();
  SigGameParams s;
  s.attacker_speed = positive_param(p, j, "attacker_speed", s.attacker_speed);
  s.destinations = rectangles_param(p, j, "destinations", s.destinations);
  return std::make_unique<Model<Sig1v0>>("sig_1v0", Sig1v0(s), j, std::vector<std::string>{"x_A", "y_A"},
                                         std::vector<bool>(2, false));
}

}  // namespace hjarl::hj::systems
