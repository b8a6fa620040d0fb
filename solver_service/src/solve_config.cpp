#include "hjarl/hj/solve_config.hpp"

#include <cmath>
#include <cstdio>
#include <set>

#include "hjarl/common/sha256.hpp"
#include "hjarl/hj/value_function_file.hpp"

namespace hjarl::hj {

nlohmann::json ValueFunctionSpec::problem_json() const {
  nlohmann::json j;
  j["format_version"] = kValueFunctionFormatVersion;
  j["system"] = system->name();
  j["parameters"] = system->parameters();
  // Absent at revision 1, so the files of systems whose numerics never changed keep their hashes.
  if (const int revision = system->numerics_revision(); revision != 1) j["numerics_revision"] = revision;
  j["grid"] = grid_to_json(grid);
  j["mode"] = to_string(mode);
  j["time"] = {{"horizon", time.horizon},
               {"save_interval", time.save_interval},
               {"keep_slices", time.keep_slices},
               {"convergence_tolerance", time.convergence_tolerance}};
  j["scheme"] = to_json(solver);
  j["level"] = level ? nlohmann::json(*level) : nlohmann::json(nullptr);
  return j;
}

std::string ValueFunctionSpec::problem_hash() const { return canonical_json_hash(problem_json()); }

std::uint64_t ValueFunctionSpec::memory_bytes() const {
  return solver_memory_bytes(grid, solver, time, mode == ProblemMode::reach_avoid && system->has_avoid());
}

namespace {

Grid read_grid(const config::Node& node, const SystemModel& system) {
  GridSpec spec;
  spec.lo = node.get<std::vector<double>>("lo");
  spec.hi = node.get<std::vector<double>>("hi");
  const auto points = node.get<std::vector<std::int64_t>>("points");
  const auto n = static_cast<std::size_t>(system.state_dim());
  if (spec.lo.size() != n || spec.hi.size() != n || points.size() != n)
    node.fail("system " + system.name() + " has " + std::to_string(n) + " states: lo, hi and points need " +
              std::to_string(n) + " entries each");
  for (std::size_t d = 0; d < n; ++d) {
    if (points[d] < 2 || points[d] > 100000)
      node.at("points").fail("dimension " + std::to_string(d) + ": points must be in [2, 100000], got " +
                             std::to_string(points[d]));
    spec.points.push_back(static_cast<int>(points[d]));
  }
  // Grid refuses more than 2^40 nodes; say what such a grid would need, like the memory-budget check does.
  long double nodes = 1;
  for (const int p : spec.points) nodes *= p;
  if (nodes > static_cast<long double>(Index{1} << 40)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.3Lg nodes: one float32 value array alone needs %.2Lf GiB (at most 2^40 nodes)",
                  nodes, nodes * sizeof(float) / (1024.0L * 1024.0L * 1024.0L));
    node.at("points").fail(std::string(buf) + ": coarsen the grid");
  }
  spec.periodic = system.periodic_dims();
  if (node.has("periodic")) {
    spec.periodic = node.get<std::vector<bool>>("periodic");
    if (spec.periodic.size() != n) node.at("periodic").fail("needs " + std::to_string(n) + " entries");
  }
  node.finish();
  try {
    return Grid(spec);
  } catch (const std::invalid_argument& e) {
    node.fail(e.what());
  }
}

SolverSettings read_solver(const std::optional<config::Node>& node) {
  SolverSettings s;
  if (!node) return s;
  if (node->has("accuracy"))
    s = SolverSettings::with_accuracy(node->get_enum("accuracy", {"low", "medium", "high", "very_high"}));
  if (node->has("spatial_scheme"))
    s.spatial_scheme = spatial_scheme_from_string(node->get_enum("spatial_scheme", {"upwind1", "eno2", "weno5"}));
  if (node->has("time_integrator"))
    s.time_integrator = time_integrator_from_string(node->get_enum("time_integrator", {"rk1", "rk2", "rk3"}));
  if (node->has("dissipation"))
    s.dissipation = dissipation_from_string(node->get_enum("dissipation", {"global", "local"}));
  s.cfl = node->get_in_range("cfl", 1e-3, 1.0, s.cfl);
  if (node->has("boundary"))
    s.boundary = boundary_choice_from_string(
        node->get_enum("boundary", {"automatic", "extrapolate_away_from_zero", "constant"}));
  node->finish();
  return s;
}

TimeSettings read_time(const config::Node& node) {
  TimeSettings t;
  t.horizon = node.get_positive("horizon");
  t.save_interval = node.get_in_range("save_interval", 0.0, t.horizon, 0.0);
  t.keep_slices = node.get<bool>("keep_slices", false);
  t.convergence_tolerance = node.get_in_range("convergence_tolerance", 0.0, 1e9, 0.0);
  if (t.convergence_tolerance > 0 && t.save_interval <= 0)
    node.at("convergence_tolerance").fail("needs save_interval > 0 (the interval over which |dV| is checked)");
  if (t.keep_slices && t.save_interval <= 0) node.at("keep_slices").fail("needs save_interval > 0");
  node.finish();
  return t;
}

std::vector<std::optional<double>> read_levels(const config::Node& entry) {
  if (!entry.has("levels")) return {std::nullopt};
  const auto node = entry.at("levels");
  std::vector<std::optional<double>> out;
  if (node.is_sequence()) {
    for (const auto& item : node.items()) out.emplace_back(item.as<double>());
  } else if (node.is_map()) {
    const double from = node.get<double>("from"), to = node.get<double>("to");
    const auto count = node.get_in_range<int>("count", 1, 1000);
    node.finish();
    for (int i = 0; i < count; ++i) out.emplace_back(count == 1 ? from : from + (to - from) * i / (count - 1));
  } else {
    node.fail("expected a list of levels or {from, to, count}");
  }
  if (out.empty()) node.fail("needs at least one level");
  return out;
}

std::string level_name(const std::string& base, double level) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_level%.2f", base.c_str(), level);
  return buf;
}

std::string format_gib(std::uint64_t bytes) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f GiB", static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0));
  return buf;
}

}  // namespace

SolveConfig read_solve_config(config::Document& doc) {
  const auto root = doc.root();
  SolveConfig cfg;
  cfg.output_dir = root.get<std::string>("output_dir", cfg.output_dir.string());
  cfg.memory_budget_gb = root.get_in_range("memory_budget_gb", 0.001, 1e6, cfg.memory_budget_gb);
  const auto list = root.at("value_functions");
  if (!list.is_sequence() || list.size() == 0) list.fail("expected a non-empty list of value functions");
  std::set<std::string> names;
  for (const auto& entry : list.items()) {
    const auto name = entry.get<std::string>("name");
    if (name.empty() || name.find_first_of("/\\ ") != std::string::npos)
      entry.at("name").fail("must be non-empty without '/', '\\' or spaces (it names files)");
    const auto system_name = entry.get<std::string>("system");
    const auto params = entry.optional_child("parameters");
    const auto levels = read_levels(entry);
    if (levels.front() && !system_has_levels(system_name)) {
      std::string message = "system ";  // appended, not concatenated: GCC 12 warns falsely (-Wrestrict) on a + b + c
      message += system_name;
      message += " has no disturbance levels; remove \"levels\"";
      entry.at("levels").fail(message);
    }
    const auto grid_node = entry.child("grid");
    const auto mode_name = entry.get_enum("mode", {"brs", "brt", "reach_avoid", "max_over_time"});
    const auto time_node = entry.child("time");
    const auto solver_node = entry.optional_child("solver");
    for (const auto& level : levels) {
      ValueFunctionSpec spec;
      spec.name = level ? level_name(name, *level) : name;
      try {
        spec.system = make_system(system_name, params ? &*params : nullptr, level);
      } catch (const std::invalid_argument& e) {
        entry.at("system").fail(e.what());
      }
      spec.level = level;
      spec.grid = read_grid(grid_node, *spec.system);
      spec.mode = problem_mode_from_string(mode_name);
      if (spec.mode == ProblemMode::reach_avoid && !spec.system->has_avoid())
        entry.at("mode").fail("system " + system_name + " has no avoid set; use brt or brs");
      spec.time = read_time(time_node);
      spec.solver = read_solver(solver_node);
      const auto need = spec.memory_bytes();
      const auto budget = static_cast<std::uint64_t>(cfg.memory_budget_gb * 1024.0 * 1024.0 * 1024.0);
      if (need > budget)
        grid_node.fail("solving " + spec.name + " on " + spec.grid.describe() + " needs " + format_gib(need) +
                       " of memory (" + format_gib(spec.grid.bytes_per_array()) +
                       " per value array), over the memory_budget_gb of " + format_gib(budget) +
                       ": coarsen the grid or raise memory_budget_gb");
      if (!names.insert(spec.name).second) entry.at("name").fail("duplicate value-function name " + spec.name);
      cfg.value_functions.push_back(std::move(spec));
    }
    entry.finish();
  }
  doc.check_all_used();
  return cfg;
}

ValueFunction solve_value_function(const ValueFunctionSpec& spec,
                                   const std::function<void(const SolveProgress&)>& progress) {
  const SystemModel& sys = *spec.system;
  ReachabilityProblem problem;
  problem.mode = spec.mode;
  problem.target = sample(spec.grid, [&](const double* x) { return sys.target(x); });
  if (spec.mode == ProblemMode::reach_avoid && sys.has_avoid())
    problem.avoid = sample(spec.grid, [&](const double* x) { return sys.avoid(x); });
  auto result = sys.solve(spec.grid, problem, spec.solver, spec.time, progress);

  ValueFunction vf;
  vf.grid = spec.grid;
  vf.values = std::move(result.values);
  vf.slices = std::move(result.slices);
  auto& info = vf.info;
  info.name = spec.name;
  info.system = sys.name();
  info.parameters = sys.parameters();
  info.mode = to_string(spec.mode);
  info.horizon = result.time_reached;
  info.scheme = to_json(spec.solver);
  info.level = spec.level;
  info.slice_times = result.slice_times;
  info.converged = result.converged;
  info.steps = result.steps;
  info.seconds = result.seconds;
  info.problem_hash = spec.problem_hash();
  return vf;
}

double node_updates_per_second(const Grid& grid, const ValueFunctionInfo& info) {
  return info.seconds > 0 ? static_cast<double>(grid.size()) * static_cast<double>(info.steps) / info.seconds : 0.0;
}

SolveOutcome solve_or_reuse(const ValueFunctionSpec& spec, const std::filesystem::path& dir, bool force,
                            const std::function<void(const SolveProgress&)>& progress,
                            const std::function<void(const std::string&)>& notice) {
  const auto stem = dir / spec.name;
  const auto file = value_function_paths(stem).values;
  if (!force) {
    const auto hash = spec.problem_hash();
    std::optional<ValueFunctionInfo> existing;
    try {
      existing = read_value_function_info(stem);
    } catch (const std::exception& e) {
      if (notice) notice(std::string("unreadable metadata, solving again (") + e.what() + ")");
    }
    if (existing && existing->problem_hash == hash) {
      try {
        load_value_function(stem, {.load_slices = false, .expected_problem_hash = hash});
        return {*existing, file, true};
      } catch (const std::exception& e) {
        if (notice) notice(std::string("existing file is damaged, solving again (") + e.what() + ")");
      }
    }
  }
  auto vf = solve_value_function(spec, progress);
  save_value_function(vf, dir);
  return {std::move(vf.info), file, false};
}

std::unique_ptr<SystemModel> system_of(const ValueFunctionInfo& info) {
  return make_system_from_json(info.system, info.parameters, info.level);
}

}  // namespace hjarl::hj
