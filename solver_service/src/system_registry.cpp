#include <array>
#include <stdexcept>

#include "hjarl/hj/system_model.hpp"

namespace hjarl::hj {
namespace systems {
using Factory = std::unique_ptr<SystemModel> (*)(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_sig_1v1(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_sig_1v0(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_dubins_1v0(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_dubins_1v1(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_quadrotor_6d(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_air3d(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_plane4d(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_isotropic_2d(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_isotropic_3d(const config::Node*, std::optional<double>);
std::unique_ptr<SystemModel> make_double_integrator(const config::Node*, std::optional<double>);
}  // namespace systems

namespace {
struct Entry {
  const char* name;
  systems::Factory make;
  bool has_levels = false;
};
constexpr std::array kSystems{
    Entry{"sig_1v1", systems::make_sig_1v1},         Entry{"sig_1v0", systems::make_sig_1v0},
    Entry{"dubins_1v0", systems::make_dubins_1v0},   Entry{"dubins_1v1", systems::make_dubins_1v1},
    Entry{"quadrotor_6d", systems::make_quadrotor_6d, true}, Entry{"air3d", systems::make_air3d},
    Entry{"plane4d", systems::make_plane4d},         Entry{"isotropic_2d", systems::make_isotropic_2d},
    Entry{"isotropic_3d", systems::make_isotropic_3d}, Entry{"double_integrator", systems::make_double_integrator},
};
}  // namespace

std::vector<std::string> system_names() {
  std::vector<std::string> out;
  for (const auto& e : kSystems) out.emplace_back(e.name);
  return out;
}

bool system_has_levels(std::string_view name) {
  for (const auto& e : kSystems)
    if (name == e.name) return e.has_levels;
  return false;
}

std::unique_ptr<SystemModel> make_system(std::string_view name, const config::Node* parameters,
                                         std::optional<double> level) {
  for (const auto& e : kSystems) {
    if (name != e.name) continue;
    auto model = e.make(parameters, level);
    if (parameters) parameters->finish();  // unknown parameter names are errors, with a suggestion
    return model;
  }
  std::string known;
  for (const auto& e : kSystems) known += std::string(known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown system \"" + std::string(name) + "\" (known: " + known + ")");
}

std::unique_ptr<SystemModel> make_system_from_json(std::string_view name, const nlohmann::json& parameters,
                                                   std::optional<double> level) {
  // JSON is YAML: the same strict reader checks what a file's metadata claims.
  auto doc = config::load_string(parameters.dump(), "value-function metadata");
  const auto root = doc.root();
  return make_system(name, &root, level);
}

}  // namespace hjarl::hj
