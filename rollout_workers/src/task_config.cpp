#include "hjarl/sim/task_config.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/sim/game_attackers.hpp"
#include "hjarl/sim/hj_disturbance.hpp"

namespace hjarl::sim {

namespace {

constexpr std::string_view kKinds[] = {"none",         "random",     "constant",    "hj",      "hj_boltzmann",
                                       "hj_uniform",   "hj_attacker", "scripted",   "external"};

bool is_game(const std::string& task) { return task == "reach_avoid_sig" || task == "reach_avoid_dubins"; }
bool is_hj_levels(DisturbanceKind k) {
  return k == DisturbanceKind::hj || k == DisturbanceKind::hj_boltzmann || k == DisturbanceKind::hj_uniform;
}

// Levels as the solver reads them (solve_config.cpp): a list, or {from, to, count} spaced evenly.
std::vector<double> read_levels(const config::Node& node) {
  std::vector<double> out;
  if (node.is_sequence()) {
    for (const auto& item : node.items()) out.push_back(item.as<double>());
  } else if (node.is_map()) {
    const double from = node.get<double>("from"), to = node.get<double>("to");
    const auto count = node.get_in_range<int>("count", 1, 1000);
    node.finish();
    for (int i = 0; i < count; ++i) out.push_back(count == 1 ? from : from + (to - from) * i / (count - 1));
  } else {
    node.fail("expected a list of levels or {from, to, count}");
  }
  if (out.empty()) node.fail("needs at least one level");
  for (const double l : out)
    if (!(l >= 0)) node.fail("levels must be >= 0, got " + std::to_string(l));
  return out;
}

DisturbanceConfig read_disturbance(const config::Node& node, const std::string& task, int dim) {
  DisturbanceConfig c;
  const std::string kind = node.get_enum("kind", {"none", "random", "constant", "hj", "hj_boltzmann", "hj_uniform",
                                                  "hj_attacker", "scripted", "external"});
  for (std::size_t i = 0; i < std::size(kKinds); ++i)
    if (kKinds[i] == kind) c.kind = static_cast<DisturbanceKind>(i);
  const bool game = is_game(task);
  if ((c.kind == DisturbanceKind::hj_attacker || c.kind == DisturbanceKind::scripted) && !game)
    node.at("kind").fail(kind + " drives the attacker of reach_avoid_sig or reach_avoid_dubins, not of " + task);
  if (is_hj_levels(c.kind) && game)
    node.at("kind").fail(kind + " gives a value function's worst-case disturbance; the game's attacker is "
                         "kind hj_attacker");

  auto check_size = [&](std::string_view key, const std::vector<double>& v) {
    if (static_cast<int>(v.size()) != dim)
      node.at(key).fail("expected " + std::to_string(dim) + " entries (" + task + "'s disturbance dimension), got " +
                        std::to_string(v.size()));
  };
  switch (c.kind) {
    case DisturbanceKind::none:
    case DisturbanceKind::external:
      break;
    case DisturbanceKind::random:
      if (node.has("half_width") && node.has("scale")) node.at("scale").fail("give half_width or scale, not both");
      c.half_width = node.get<std::vector<double>>("half_width", {});
      if (node.has("half_width")) {
        check_size("half_width", c.half_width);
        for (const double h : c.half_width)
          if (!(h >= 0)) node.at("half_width").fail("entries must be >= 0");
      }
      c.scale = node.get_positive("scale", c.scale);
      break;
    case DisturbanceKind::constant:
      c.value = node.get<std::vector<double>>("value");
      check_size("value", c.value);
      break;
    case DisturbanceKind::hj:
    case DisturbanceKind::hj_boltzmann:
    case DisturbanceKind::hj_uniform: {
      c.value_function = node.get<std::string>("value_function");
      if (c.value_function.empty()) node.at("value_function").fail("must not be empty");
      c.shared_value_function = node.get<bool>("shared_value_function", false);
      if (c.kind == DisturbanceKind::hj) {
        c.levels = {node.get_in_range("level", 0.0, 1e6)};
      } else {
        c.levels = read_levels(node.at("levels"));
      }
      if (c.kind == DisturbanceKind::hj_boltzmann) {
        c.temperature = node.get_positive("temperature", c.temperature);
        c.energies = node.get<std::vector<double>>("energies", {});
        if (node.has("energies") && c.energies.size() != c.levels.size())
          node.at("energies").fail("expected one energy per level (" + std::to_string(c.levels.size()) + "), got " +
                                   std::to_string(c.energies.size()));
      }
      break;
    }
    case DisturbanceKind::hj_attacker:
      if (task == "reach_avoid_sig") {
        c.value_function_1v1 = node.get<std::string>("value_function_1v1");
        if (c.value_function_1v1.empty()) node.at("value_function_1v1").fail("must not be empty");
      }
      c.value_function_1v0 = node.get<std::string>("value_function_1v0");
      if (c.value_function_1v0.empty()) node.at("value_function_1v0").fail("must not be empty");
      if (node.has("flat_gradient")) c.flat_gradient = node.get_in_range("flat_gradient", 0.0, 1e6);
      if (task == "reach_avoid_dubins") c.turn_gain = node.get_positive("turn_gain", c.turn_gain);
      break;
    case DisturbanceKind::scripted:
      if (task == "reach_avoid_dubins") c.turn_gain = node.get_positive("turn_gain", c.turn_gain);
      break;
  }
  node.finish();
  return c;
}

}  // namespace

std::string_view disturbance_kind_name(DisturbanceKind kind) { return kKinds[static_cast<int>(kind)]; }

std::vector<std::string> DisturbanceConfig::value_function_names() const {
  std::vector<std::string> out;
  if (is_hj_levels(kind)) {
    if (shared_value_function) return {value_function};
    for (const double l : levels) out.push_back(level_value_function_name(value_function, l));
  } else if (kind == DisturbanceKind::hj_attacker) {
    if (!value_function_1v1.empty()) out.push_back(value_function_1v1);
    out.push_back(value_function_1v0);
  }
  return out;
}

std::string level_value_function_name(const std::string& base, double level) {
  // The solver's format (solve_config.cpp, level_name): two decimals, so 0.30000000000000004 is "0.30".
  char buf[64];
  std::snprintf(buf, sizeof buf, "_level%.2f", level);
  return base + buf;
}

int disturbance_dim(const TaskConfig& task) {
  if (task.name == "reach_avoid_sig") return 2;
  if (task.name == "quadrotor") return 3;
  return 1;  // reach_avoid_dubins (the attacker's turn rate), pendulum (a torque)
}

TaskConfig read_task_config(const config::Node& node) {
  TaskConfig t;
  t.name = node.get_enum("name", {"reach_avoid_sig", "reach_avoid_dubins", "quadrotor", "pendulum"});
  t.seed = node.get<std::uint64_t>("seed", 0);
  const auto env = node.optional_child("env");
  // An absent env section is the task's defaults (the reference's parameters); a present one is read strictly.
  const auto empty = config::load_string("{}", "defaults").root();
  const config::Node& e = env ? *env : empty;
  if (t.name == "reach_avoid_sig")
    t.env = read_reach_avoid_sig_config(e);
  else if (t.name == "reach_avoid_dubins")
    t.env = read_reach_avoid_dubins_config(e);
  else if (t.name == "quadrotor")
    t.env = read_quadrotor_config(e);
  else
    t.env = read_pendulum_config(e);
  e.finish();
  // Construct once so the environment's own checks (e.g. bounds that must be positive) report here, at load.
  try {
    (void)make_environment(t);
  } catch (const std::invalid_argument& err) {
    (env ? *env : node).fail(err.what());
  }
  if (const auto d = node.optional_child("disturbance"))
    t.disturbance = read_disturbance(*d, t.name, disturbance_dim(t));
  node.finish();
  return t;
}

TaskConfig load_task_config(const std::string& path, const std::vector<std::string>& overrides) {
  auto doc = config::load_file(path);
  for (const auto& o : overrides) doc.apply_override(o);
  const TaskConfig t = read_task_config(doc.root().child("task"));
  doc.check_all_used();
  return t;
}

std::unique_ptr<Environment> make_environment(const TaskConfig& task) {
  return std::visit(
      [](const auto& c) -> std::unique_ptr<Environment> {
        using C = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<C, ReachAvoidSigConfig>) return std::make_unique<ReachAvoidSig>(c);
        if constexpr (std::is_same_v<C, ReachAvoidDubinsConfig>) return std::make_unique<ReachAvoidDubins>(c);
        if constexpr (std::is_same_v<C, QuadrotorConfig>) return std::make_unique<Quadrotor>(c);
        if constexpr (std::is_same_v<C, PendulumConfig>) return std::make_unique<Pendulum>(c);
      },
      task.env);
}

std::vector<std::string> start_value_function_names(const TaskConfig& task) {
  if (const auto* s = std::get_if<ReachAvoidSigConfig>(&task.env); s && s->boundary_starts.enabled())
    return {s->boundary_starts.value_function};
  return {};
}

std::unique_ptr<Environment> make_environment(const TaskConfig& task, ValueFunctionCache& value_functions) {
  auto env = make_environment(task);
  if (const auto* s = std::get_if<ReachAvoidSigConfig>(&task.env); s && s->boundary_starts.enabled()) {
    auto& sig = static_cast<ReachAvoidSig&>(*env);
    sig.set_start_value_function(
        value_functions.get(s->boundary_starts.value_function, "task.env.boundary_starts.value_function").get());
  }
  return env;
}

ValueFunctionCache::ValueFunctionCache(ValueFunctionResolver resolver) : resolver_(std::move(resolver)) {
  if (!resolver_) throw std::invalid_argument("ValueFunctionCache: no resolver given");
}

const std::shared_ptr<hj::ValueFunctionSource>& ValueFunctionCache::get(const std::string& name, std::string_view key) {
  if (const auto it = sources_.find(name); it != sources_.end()) return it->second;
  std::shared_ptr<hj::ValueFunctionSource> source;
  try {
    source = resolver_(name);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string(key) + ": value function \"" + name + "\" could not be opened: " + e.what());
  }
  if (!source)
    throw std::runtime_error(std::string(key) + ": value function \"" + name + "\" is not available (solve it with "
                             "hjarl-solver solve, or check the name against the solver's config)");
  return sources_.emplace(name, std::move(source)).first->second;
}

std::unique_ptr<DisturbanceSource> make_disturbance(const TaskConfig& task, ValueFunctionCache& value_functions) {
  return make_disturbance(task, [&](const std::string& name, std::string_view key) -> hj::ValueFunctionSource& {
    return *value_functions.get(name, key);
  });
}

std::unique_ptr<DisturbanceSource> make_disturbance(const TaskConfig& task, const ValueFunctionLookup& lookup) {
  const DisturbanceConfig& c = task.disturbance;
  const auto destinations = [&]() -> std::vector<hj::Rectangle> {
    if (const auto* s = std::get_if<ReachAvoidSigConfig>(&task.env)) return s->destinations;
    if (const auto* d = std::get_if<ReachAvoidDubinsConfig>(&task.env)) return d->destinations;
    return {};
  };
  switch (c.kind) {
    case DisturbanceKind::none:
      return std::make_unique<NoDisturbance>();
    case DisturbanceKind::random:
      return std::make_unique<RandomDisturbance>(c.half_width, c.scale);
    case DisturbanceKind::constant:
      return std::make_unique<ConstantDisturbance>(c.value);
    case DisturbanceKind::external:
      return std::make_unique<ExternalDisturbance>();
    case DisturbanceKind::scripted:
      return std::make_unique<ScriptedAttacker>(destinations(), c.turn_gain);
    case DisturbanceKind::hj_attacker: {
      if (task.name == "reach_avoid_sig") {
        // Looked up in the order value_function_names() lists them (function arguments have no order).
        hj::ValueFunctionSource& v1v1 = lookup(c.value_function_1v1, "task.disturbance.value_function_1v1");
        hj::ValueFunctionSource& v1v0 = lookup(c.value_function_1v0, "task.disturbance.value_function_1v0");
        return std::make_unique<SigHjAttacker>(v1v1, v1v0, destinations(),
                                               std::isnan(c.flat_gradient) ? 1e-2 : c.flat_gradient);
      }
      return std::make_unique<DubinsHjAttacker>(lookup(c.value_function_1v0, "task.disturbance.value_function_1v0"),
                                                destinations(), std::isnan(c.flat_gradient) ? 1e-3 : c.flat_gradient,
                                                c.turn_gain);
    }
    case DisturbanceKind::hj:
    case DisturbanceKind::hj_boltzmann:
    case DisturbanceKind::hj_uniform: {
      const auto names = c.value_function_names();
      return make_hj_disturbance(task, [&](int i) -> hj::ValueFunctionSource& {
        return lookup(names[c.shared_value_function ? 0 : i], "task.disturbance.value_function");
      });
    }
  }
  throw std::logic_error("make_disturbance: unhandled kind");
}

std::unique_ptr<HjDisturbance> make_hj_disturbance(const TaskConfig& task,
                                                   const std::function<hj::ValueFunctionSource&(int level)>& level_source) {
  const DisturbanceConfig& c = task.disturbance;
  if (!is_hj_levels(c.kind))
    throw std::invalid_argument("make_hj_disturbance: kind " + std::string(disturbance_kind_name(c.kind)) +
                                " is not hj, hj_boltzmann or hj_uniform");
  std::vector<HjLevel> levels;
  for (std::size_t i = 0; i < c.levels.size(); ++i) levels.push_back({c.levels[i], &level_source(static_cast<int>(i))});
  std::vector<double> p;
  if (c.kind == DisturbanceKind::hj)
    p = {1.0};
  else if (c.kind == DisturbanceKind::hj_uniform)
    p.assign(levels.size(), 1.0 / static_cast<double>(levels.size()));  // N x 1/N is 1 far inside the 1e-9 check
  else
    p = boltzmann_probabilities(c.energies.empty() ? c.levels : c.energies, c.temperature);
  return std::make_unique<HjDisturbance>(std::string(disturbance_kind_name(c.kind)), std::move(levels), std::move(p));
}

}  // namespace hjarl::sim
