// read_solve_config: the shipped configs, every kind of bad input (a ConfigError naming the key), the memory
// budget, problem_hash, and solve_value_function's metadata.
#include "hjarl/hj/solve_config.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <typeinfo>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "hjarl/common/config.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/hj/solver_settings.hpp"
#include "hjarl/hj/value_function_file.hpp"

namespace hjarl::hj {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using Overrides = std::vector<std::pair<std::string, std::string>>;

const fs::path kConfigs = fs::path(HJARL_SOURCE_DIR) / "configs";

SolveConfig parse(const std::string& yaml, const Overrides& overrides = {}) {
  auto doc = config::load_string(yaml, "test.yaml");
  for (const auto& [key, value] : overrides) doc.set(key, value);
  return read_solve_config(doc);
}

// The message of the ConfigError that parsing throws; any other outcome is a failure shown in the result.
std::string error_of(const std::string& yaml, const Overrides& overrides = {}) {
  try {
    parse(yaml, overrides);
  } catch (const config::ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(not a ConfigError: ") + typeid(e).name() + ": " + e.what() + ")";
  }
  return "(accepted)";
}

SolveConfig load(const fs::path& file) {
  auto doc = config::load_file(file);
  return read_solve_config(doc);
}

const std::string kTiny = R"(
output_dir: out
value_functions:
  - name: vf
    system: sig_1v0
    parameters: {attacker_speed: 1.0}
    grid: {lo: [-1, -1], hi: [1, 1], points: [41, 41]}
    mode: brt
    time: {horizon: 1.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2}
)";

// ------------------------------------------------------------------------------------------------ shipped configs

TEST(ShippedConfigs, EveryConfigParsesWithinItsBudget) {
  int files = 0;
  std::set<std::string> hashes;
  for (const auto& entry : fs::directory_iterator(kConfigs)) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    SCOPED_TRACE(entry.path().string());
    SolveConfig cfg;
    ASSERT_NO_THROW(cfg = load(entry.path()));
    ASSERT_FALSE(cfg.value_functions.empty());
    std::set<std::string> names;
    for (const auto& spec : cfg.value_functions) {
      EXPECT_TRUE(names.insert(spec.name).second) << "duplicate " << spec.name;
      ASSERT_NE(spec.system, nullptr);
      EXPECT_EQ(spec.grid.ndim(), spec.system->state_dim()) << spec.name;
      EXPECT_LE(spec.memory_bytes(), static_cast<std::uint64_t>(cfg.memory_budget_gb * 1073741824.0)) << spec.name;
      EXPECT_GT(spec.time.horizon, 0.0);
      EXPECT_EQ(spec.problem_hash().size(), 64u);
      EXPECT_TRUE(hashes.insert(spec.problem_hash()).second) << spec.name << ": problem hash not unique";
      // Angles the system declares periodic are periodic on the grid.
      const auto periodic = spec.system->periodic_dims();
      for (int d = 0; d < spec.grid.ndim(); ++d) {
        if (periodic[d]) {
          EXPECT_TRUE(spec.grid.periodic(d)) << spec.name << " dimension " << d;
        }
      }
    }
  }
  EXPECT_GE(files, 5);
}

TEST(ShippedConfigs, QuadrotorHas21LevelsOn15To6) {
  const auto cfg = load(kConfigs / "quadrotor.yaml");
  ASSERT_EQ(cfg.value_functions.size(), 21u);
  for (int i = 0; i <= 20; ++i) {
    const auto& spec = cfg.value_functions[i];
    char name[64];
    std::snprintf(name, sizeof name, "quadrotor_level%.2f", 0.1 * i);
    EXPECT_EQ(spec.name, name);
    ASSERT_TRUE(spec.level.has_value());
    EXPECT_NEAR(*spec.level, 0.1 * i, 1e-12);
    EXPECT_EQ(spec.system->name(), "quadrotor_6d");
    EXPECT_EQ(spec.mode, ProblemMode::max_over_time);
    EXPECT_EQ(spec.time.horizon, 2.0);
    EXPECT_EQ(spec.grid.shape(), std::vector<int>(6, 15));
    for (int d = 0; d < 6; ++d) EXPECT_FALSE(spec.grid.periodic(d));
  }
  EXPECT_EQ(cfg.value_functions.front().name, "quadrotor_level0.00");
  EXPECT_EQ(cfg.value_functions.back().name, "quadrotor_level2.00");
  // The level is part of the problem.
  EXPECT_NE(cfg.value_functions[0].problem_hash(), cfg.value_functions[1].problem_hash());
}

TEST(ShippedConfigs, SigGameAndDubins) {
  const auto sig = load(kConfigs / "sig_game.yaml");
  const auto it = std::find_if(sig.value_functions.begin(), sig.value_functions.end(),
                               [](const auto& s) { return s.name == "sig_1v1"; });
  ASSERT_NE(it, sig.value_functions.end());
  EXPECT_EQ(it->grid.shape(), std::vector<int>(4, 45));
  EXPECT_EQ(it->time.horizon, 2.5);
  EXPECT_EQ(it->mode, ProblemMode::reach_avoid);
  EXPECT_TRUE(it->system->has_avoid());
  EXPECT_FALSE(it->level.has_value());
  EXPECT_EQ(it->system->parameters().at("defender_speed"), 1.5);

  const auto dubins = load(kConfigs / "dubins_game.yaml");
  ASSERT_EQ(dubins.value_functions.size(), 1u);
  const auto& d = dubins.value_functions[0];
  EXPECT_EQ(d.name, "dubins_1v0");
  EXPECT_EQ(d.grid.shape(), (std::vector<int>{100, 100, 200}));
  EXPECT_FALSE(d.grid.periodic(0));
  EXPECT_FALSE(d.grid.periodic(1));
  EXPECT_TRUE(d.grid.periodic(2));
  EXPECT_NEAR(d.grid.period(2), 2 * M_PI, 1e-12);
  EXPECT_EQ(d.time.horizon, 15.0);
}

// ------------------------------------------------------------------------------------------------ good input

TEST(ReadSolveConfig, TinyConfigAndDefaults) {
  const auto cfg = parse(kTiny);
  EXPECT_EQ(cfg.output_dir, fs::path("out"));
  EXPECT_EQ(cfg.memory_budget_gb, 16.0);
  ASSERT_EQ(cfg.value_functions.size(), 1u);
  const auto& s = cfg.value_functions[0];
  EXPECT_EQ(s.name, "vf");
  EXPECT_EQ(s.system->name(), "sig_1v0");
  EXPECT_EQ(s.grid.shape(), (std::vector<int>{41, 41}));
  EXPECT_EQ(s.mode, ProblemMode::brt);
  EXPECT_EQ(s.time.horizon, 1.0);
  EXPECT_EQ(s.solver.spatial_scheme, SpatialScheme::eno2);
  EXPECT_EQ(s.memory_bytes(), 3u * 41 * 41 * sizeof(float));
  // Levels as a list name each value function after its level.
  const auto q = parse(R"(
value_functions:
  - name: q
    system: quadrotor_6d
    levels: [0.25, 1.5]
    grid: {lo: [-1,-1,-1,-3,-3,-3], hi: [1,1,1,3,3,3], points: [5,5,5,5,5,5]}
    mode: max_over_time
    time: {horizon: 0.5}
)");
  ASSERT_EQ(q.value_functions.size(), 2u);
  EXPECT_EQ(q.value_functions[0].name, "q_level0.25");
  EXPECT_EQ(q.value_functions[1].name, "q_level1.50");
  EXPECT_EQ(q.value_functions[1].level, 1.5);
}

// ------------------------------------------------------------------------------------------------ bad input

TEST(ReadSolveConfig, MissingGrid) {
  EXPECT_EQ(error_of(kTiny), "(accepted)");
  auto doc_yaml = std::string(R"(
value_functions:
  - name: vf
    system: sig_1v0
    mode: brt
    time: {horizon: 1.0}
)");
  EXPECT_THAT(error_of(doc_yaml), AllOf(StartsWith("test.yaml: "), HasSubstr("value_functions[0].grid"),
                                        HasSubstr("missing required key")));
}

TEST(ReadSolveConfig, WrongNumberOfPointsForTheSystem) {
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].system", "sig_1v1"}}),
              AllOf(HasSubstr("value_functions[0].grid"), HasSubstr("4 states")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.points", "[41, 41, 41]"}}),
              AllOf(HasSubstr("value_functions[0].grid"), HasSubstr("2 states")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.points", "[41, 1]"}}),
              AllOf(HasSubstr("value_functions[0].grid.points"), HasSubstr("dimension 1")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.periodic", "[false]"}}),
              HasSubstr("value_functions[0].grid.periodic"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.hi", "[1, -2]"}}),
              AllOf(HasSubstr("value_functions[0].grid"), HasSubstr("dimension 1")));
}

TEST(ReadSolveConfig, UnknownKeysGetASuggestion) {
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.save_intervall", "0.5"}}),
              AllOf(HasSubstr("value_functions[0].time.save_intervall"), HasSubstr("did you mean \"save_interval\"")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].solvr", "{cfl: 0.5}"}}),
              AllOf(HasSubstr("value_functions[0].solvr"), HasSubstr("did you mean \"solver\"")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].parameters.attacker_sped", "1.2"}}),
              AllOf(HasSubstr("value_functions[0].parameters.attacker_sped"), HasSubstr("did you mean \"attacker_speed\"")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.pionts", "[41, 41]"}}),
              AllOf(HasSubstr("value_functions[0].grid.pionts"), HasSubstr("did you mean \"points\"")));
  EXPECT_THAT(error_of(kTiny, {{"output_dri", "x"}}), AllOf(HasSubstr("output_dri"), HasSubstr("did you mean \"output_dir\"")));
}

TEST(ReadSolveConfig, UnknownSystemListsTheKnownOnes) {
  const auto msg = error_of(kTiny, {{"value_functions[0].system", "sig_1v2"}});
  EXPECT_THAT(msg, AllOf(HasSubstr("value_functions[0].system"), HasSubstr("unknown system"), HasSubstr("sig_1v2")));
  for (const auto& name : system_names()) EXPECT_THAT(msg, HasSubstr(name));
}

TEST(ReadSolveConfig, WrongTypes) {
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.horizon", "soon"}}),
              AllOf(HasSubstr("value_functions[0].time.horizon"), HasSubstr("expected a number")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.points", "[41, many]"}}),
              AllOf(HasSubstr("value_functions[0].grid.points[1]"), HasSubstr("integer")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid.points", "[41, 40.5]"}}),
              HasSubstr("value_functions[0].grid.points[1]"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].grid", "5"}}),
              AllOf(HasSubstr("value_functions[0].grid"), HasSubstr("expected a map")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].parameters.attacker_speed", "fast"}}),
              HasSubstr("value_functions[0].parameters.attacker_speed"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.keep_slices", "yes"}}),
              HasSubstr("value_functions[0].time.keep_slices"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions", "{a: 1}"}}), HasSubstr("value_functions"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions", "[]"}}), AllOf(HasSubstr("value_functions"), HasSubstr("non-empty")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].mode", "brz"}}),
              AllOf(HasSubstr("value_functions[0].mode"), HasSubstr("reach_avoid"), HasSubstr("brz")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].solver.cfl", "1.5"}}), HasSubstr("value_functions[0].solver.cfl"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].solver.spatial_scheme", "eno3"}}),
              AllOf(HasSubstr("value_functions[0].solver.spatial_scheme"), HasSubstr("weno5")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].name", "a/b"}}), HasSubstr("value_functions[0].name"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.convergence_tolerance", "0.01"}}),
              AllOf(HasSubstr("value_functions[0].time.convergence_tolerance"), HasSubstr("save_interval")));
}

TEST(ReadSolveConfig, ReachAvoidNeedsAnAvoidSet) {
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].mode", "reach_avoid"}}),
              AllOf(HasSubstr("value_functions[0].mode"), HasSubstr("sig_1v0"), HasSubstr("no avoid set")));
}

TEST(ReadSolveConfig, LevelsOnlyForSystemsWithLevels) {
  const auto msg = error_of(kTiny, {{"value_functions[0].levels", "[0.5, 1.0]"}});
  EXPECT_THAT(msg, AllOf(HasSubstr("value_functions[0]"), HasSubstr("sig_1v0"), HasSubstr("levels")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].levels", "{from: 0, to: 1, count: 0}"}}),
              HasSubstr("value_functions[0].levels.count"));
}

TEST(ReadSolveConfig, GridOverTheMemoryBudgetIsRefusedBeforeAnythingIsAllocated) {
  const std::string quad = R"(
value_functions:
  - name: q
    system: quadrotor_6d
    levels: {from: 0.0, to: 2.0, count: 21}
    grid: {lo: [-1,-1,-1,-3,-3,-3], hi: [1,1,1,3,3,3], points: [40,40,40,40,40,40]}
    mode: max_over_time
    time: {horizon: 2.0}
)";
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  // 40^6 float32 = 15.26 GiB per array; rk2 holds V0, V1 and l: 45.78 GiB.
  const auto msg = error_of(quad);
  EXPECT_THAT(msg, AllOf(HasSubstr("value_functions[0].grid"), HasSubstr("q_level0.00"), HasSubstr("needs 45.78 GiB"),
                         HasSubstr("15.26 GiB"), HasSubstr("memory_budget_gb")));
  // A larger budget accepts it: reading a config never allocates the arrays.
  const auto cfg = parse(quad, {{"memory_budget_gb", "1000"}});
  EXPECT_EQ(cfg.value_functions.size(), 21u);
  EXPECT_EQ(cfg.value_functions[0].memory_bytes(), 3ull * 4096000000ull * 4);
  // rk3 needs a fourth array.
  EXPECT_THAT(error_of(quad, {{"memory_budget_gb", "50"}, {"value_functions[0].solver", "{time_integrator: rk3}"}}),
              HasSubstr("needs 61.04 GiB"));
  // [200]^6: 6.4e13 nodes, 238418.58 GiB per float32 array (beyond what a Grid can index) is refused saying so.
  EXPECT_THAT(error_of(quad, {{"value_functions[0].grid.points", "[200,200,200,200,200,200]"}}),
              AllOf(HasSubstr("value_functions[0].grid"), HasSubstr("needs 238418.58 GiB")));
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 200 * 1024) << "KiB of peak memory grew while reading configs";
}

TEST(ReadSolveConfig, DuplicateNames) {
  const std::string two = kTiny + R"(
  - name: vf
    system: isotropic_2d
    grid: {lo: [-1, -1], hi: [1, 1], points: [21, 21]}
    mode: brs
    time: {horizon: 1.0}
)";
  EXPECT_THAT(error_of(two), AllOf(HasSubstr("value_functions[1].name"), HasSubstr("duplicate"), HasSubstr("vf")));
  const std::string levels = R"(
value_functions:
  - name: q
    system: quadrotor_6d
    levels: [0.5, 0.3, 0.5]
    grid: {lo: [-1,-1,-1,-3,-3,-3], hi: [1,1,1,3,3,3], points: [5,5,5,5,5,5]}
    mode: max_over_time
    time: {horizon: 0.5}
)";
  EXPECT_THAT(error_of(levels), AllOf(HasSubstr("value_functions[0].name"), HasSubstr("q_level0.50")));
}

TEST(ReadSolveConfig, NegativeOrZeroHorizon) {
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.horizon", "-1.0"}}),
              AllOf(HasSubstr("value_functions[0].time.horizon"), HasSubstr("positive")));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.horizon", "0"}}), HasSubstr("value_functions[0].time.horizon"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.horizon", ".inf"}}), HasSubstr("value_functions[0].time.horizon"));
  EXPECT_THAT(error_of(kTiny, {{"value_functions[0].time.save_interval", "2.0"}}),
              HasSubstr("value_functions[0].time.save_interval"));
}

// ------------------------------------------------------------------------------------------------ problem hash

TEST(ProblemHash, EqualForEqualSpecsDifferentForAnyChange) {
  const auto base = parse(kTiny).value_functions[0].problem_hash();
  EXPECT_EQ(base.size(), 64u);
  EXPECT_EQ(parse(kTiny).value_functions[0].problem_hash(), base);
  // Same problem spelt differently, or with settings that do not change the values.
  for (const Overrides& same : std::vector<Overrides>{
           {{"value_functions[0].name", "other_name"}},
           {{"output_dir", "elsewhere"}},
           {{"memory_budget_gb", "2"}},
           {{"value_functions[0].solver", "{accuracy: medium}"}},
           {{"value_functions[0].solver", "{}"}},
           {{"value_functions[0].parameters", "{}"}},
           {{"value_functions[0].grid.periodic", "[false, false]"}},
           {{"value_functions[0].time.horizon", "1"}},
       }) {
    SCOPED_TRACE(same[0].first + " = " + same[0].second);
    EXPECT_EQ(parse(kTiny, same).value_functions[0].problem_hash(), base);
  }
  std::set<std::string> seen{base};
  for (const Overrides& change : std::vector<Overrides>{
           {{"value_functions[0].parameters.attacker_speed", "1.1"}},
           {{"value_functions[0].parameters.destinations", "[[0.5, 0.8, 0.1, 0.3]]"}},
           {{"value_functions[0].grid.points", "[41, 43]"}},
           {{"value_functions[0].grid.lo", "[-1.1, -1]"}},
           {{"value_functions[0].grid.hi", "[1, 1.0000001]"}},
           {{"value_functions[0].grid.periodic", "[false, true]"}},
           {{"value_functions[0].mode", "brs"}},
           {{"value_functions[0].mode", "max_over_time"}},
           {{"value_functions[0].time.horizon", "1.5"}},
           {{"value_functions[0].time.horizon", "1.0000000001"}},
           {{"value_functions[0].time.save_interval", "0.5"}},
           {{"value_functions[0].solver.spatial_scheme", "weno5"}},
           {{"value_functions[0].solver.time_integrator", "rk3"}},
           {{"value_functions[0].solver.dissipation", "global"}},
           {{"value_functions[0].solver.cfl", "0.5"}},
           {{"value_functions[0].system", "isotropic_2d"}, {"value_functions[0].parameters", "{}"}},
       }) {
    SCOPED_TRACE(change[0].first + " = " + change[0].second);
    const auto h = parse(kTiny, change).value_functions[0].problem_hash();
    EXPECT_NE(h, base);
    EXPECT_TRUE(seen.insert(h).second) << "two different changes gave the same hash";
  }
  // The disturbance level.
  const std::string quad = R"(
value_functions:
  - name: q
    system: quadrotor_6d
    levels: [0.5, 0.6]
    grid: {lo: [-1,-1,-1,-3,-3,-3], hi: [1,1,1,3,3,3], points: [5,5,5,5,5,5]}
    mode: max_over_time
    time: {horizon: 0.5}
)";
  const auto q = parse(quad);
  EXPECT_NE(q.value_functions[0].problem_hash(), q.value_functions[1].problem_hash());
  EXPECT_EQ(parse(quad).value_functions[1].problem_hash(), q.value_functions[1].problem_hash());
}

// A system's numerics_revision enters the hash only when it is not 1: the quadrotor's (2, its Lipschitz
// dissipation bound) makes files solved before it be solved again; every other system's files keep their hashes.
TEST(ProblemHash, NumericsRevisionInvalidatesOnlyTheRevisedSystem) {
  // kTiny's hash before numerics_revision existed (hjarl 9864dad): a change to it re-solves every user's files.
  EXPECT_EQ(parse(kTiny).value_functions[0].problem_hash(),
            "d2d4ff875b39aee09d9e4f1bcfd9851fb79671cc95d734b8b76aa2b29bad6bb7");
  EXPECT_FALSE(parse(kTiny).value_functions[0].problem_json().contains("numerics_revision"));
  const auto q = parse(R"(
value_functions:
  - name: q
    system: quadrotor_6d
    levels: [0.5]
    grid: {lo: [-1,-1,-1,-3,-3,-3], hi: [1,1,1,3,3,3], points: [5,5,5,5,5,5]}
    mode: max_over_time
    time: {horizon: 0.5}
)");
  auto json = q.value_functions[0].problem_json();
  EXPECT_EQ(json.at("numerics_revision"), 2);
  json.erase("numerics_revision");
  EXPECT_NE(canonical_json_hash(json), q.value_functions[0].problem_hash());
}

// ------------------------------------------------------------------------------------------------ solving

TEST(SolveValueFunction, FillsTheMetadata) {
  const auto cfg = parse(kTiny, {{"value_functions[0].time.horizon", "0.5"}, {"value_functions[0].name", "tiny"}});
  const auto& spec = cfg.value_functions[0];
  std::vector<SolveProgress> progress;
  const auto vf = solve_value_function(spec, [&](const SolveProgress& p) { progress.push_back(p); });
  const auto& info = vf.info;
  EXPECT_EQ(info.name, "tiny");
  EXPECT_EQ(info.system, "sig_1v0");
  EXPECT_EQ(info.mode, "brt");
  EXPECT_GT(info.steps, 0);
  EXPECT_EQ(info.problem_hash, spec.problem_hash());
  EXPECT_EQ(info.problem_hash.size(), 64u);
  EXPECT_NEAR(info.horizon, 0.5, 1e-12);
  EXPECT_EQ(info.parameters, spec.system->parameters());
  EXPECT_EQ(info.scheme, to_json(spec.solver));
  EXPECT_FALSE(info.level.has_value());
  EXPECT_FALSE(info.converged);
  EXPECT_GE(info.seconds, 0.0);
  EXPECT_TRUE(info.slice_times.empty());
  EXPECT_TRUE(vf.grid == spec.grid);
  ASSERT_EQ(vf.values.size(), 41u * 41u);
  ASSERT_EQ(static_cast<std::int64_t>(progress.size()), info.steps);
  EXPECT_NEAR(progress.back().time, 0.5, 1e-12);
  for (std::size_t i = 1; i < progress.size(); ++i) EXPECT_GT(progress[i].time, progress[i - 1].time);
  // The metadata rebuilds the system.
  EXPECT_EQ(system_of(info)->parameters(), spec.system->parameters());
  EXPECT_EQ(system_of(info)->name(), "sig_1v0");
  // Sanity of the values: a unit-speed BRT over 0.5 s is about the distance to the destination minus 0.5.
  auto at = [&](double x, double y) {
    const int i = static_cast<int>(std::lround((x + 1) / 0.05)), j = static_cast<int>(std::lround((y + 1) / 0.05));
    return vf.values[i * 41 + j];
  };
  EXPECT_NEAR(at(-0.9, -0.9), std::hypot(1.5, 1.0) - 0.5, 0.05);
  EXPECT_LT(at(0.7, 0.2), -0.09);
  // The metadata survives a save and reload.
  const auto dir = fs::temp_directory_path() / ("hjarl_solve_config_test_" + std::to_string(::getpid()));
  save_value_function(vf, dir);
  const auto loaded = read_value_function_info(dir / "tiny");
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->problem_hash, spec.problem_hash());
  EXPECT_EQ(loaded->steps, info.steps);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hjarl::hj
