#pragma once
// One task of an experiment, read from YAML into typed structs, and the factories that build its environment
// and its disturbance source. Value functions come from a caller-supplied resolver (local files, a snapshot,
// or the DDS client of the solver service: this library does not know which and links no DDS).
//
//   task:
//     name: reach_avoid_sig            # reach_avoid_sig | reach_avoid_dubins | quadrotor | pendulum
//     seed: 1                          # run seed: environment k draws from RandomStream::for_stream(seed, k)
//     env: {attacker_speed: 1.0, ...}  # the environment's keys (read_*_config of its header), all optional
//     disturbance:
//       kind: hj_attacker              # see DisturbanceKind
//       value_function_1v1: sig_1v1    # names the resolver is asked for
//       value_function_1v0: sig_1v0
//
// Disturbance kinds and their keys (every key optional unless marked):
//   none                                            the adversary does nothing (the game's attacker stands still)
//   random       half_width: [..] | scale: 1.0      U(-h, h) per physics step (h = scale x the task's bound)
//   constant     value: [..] (required)             fixed for the episode
//   hj           value_function (required), level   the worst case of one level's value function
//   hj_boltzmann value_function (required), levels, temperature (1.0), energies (default: the levels)
//   hj_uniform   value_function (required), levels  the paper's "random HJ" evaluation
//   hj_attacker  games only: value_function_1v1 and value_function_1v0 (SIG), value_function_1v0 (Dubins);
//                flat_gradient, turn_gain (Dubins)
//   scripted     games only: straight for the destination; turn_gain (Dubins)
//   external     a learned adversary (RARL/RAP): the caller sets the action each step (external_disturbance.hpp)
// Levels: a list [0.0, 0.5] or {from: 0.0, to: 2.0, count: 21}, as in the solver's configs. Level i's value
// function is named `<value_function>_level<level with 2 decimals>` (quadrotor_level0.00 ... quadrotor_level2.00),
// which is how `hjarl-solver solve` names the files of a config with levels; with `shared_value_function: true`
// the one function `<value_function>` serves every level and its disturbance set is scaled to each level.
//
// Every error is a config::ConfigError naming the key path ("task.disturbance.kind: ...").
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/disturbance_source.hpp"
#include "hjarl/sim/environment.hpp"
#include "hjarl/sim/pendulum.hpp"
#include "hjarl/sim/quadrotor.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"

namespace hjarl::sim {

enum class DisturbanceKind { none, random, constant, hj, hj_boltzmann, hj_uniform, hj_attacker, scripted, external };
std::string_view disturbance_kind_name(DisturbanceKind kind);

struct DisturbanceConfig {
  DisturbanceKind kind = DisturbanceKind::none;
  // random
  std::vector<double> half_width;  // empty: scale x the task's disturbance bound
  double scale = 1.0;
  // constant
  std::vector<double> value;
  // hj, hj_boltzmann, hj_uniform
  std::string value_function;
  std::vector<double> levels;          // hj: exactly one
  bool shared_value_function = false;  // one solve for every level (disturbance set scaled per level)
  double temperature = 1.0;            // hj_boltzmann
  std::vector<double> energies;        // hj_boltzmann, one per level; empty: E_i = level_i
  // hj_attacker
  std::string value_function_1v1;  // SIG only
  std::string value_function_1v0;
  double flat_gradient = NAN;  // NaN: the attacker's own default (SIG 1e-2, Dubins 1e-3)
  // hj_attacker (Dubins), scripted (Dubins)
  double turn_gain = 5.0;

  // The value functions this disturbance asks the resolver for, in level order (attackers: 1v1 then 1v0).
  std::vector<std::string> value_function_names() const;
};

using EnvConfig = std::variant<ReachAvoidSigConfig, ReachAvoidDubinsConfig, QuadrotorConfig, PendulumConfig>;

struct TaskConfig {
  std::string name;  // reach_avoid_sig | reach_avoid_dubins | quadrotor | pendulum
  std::uint64_t seed = 0;
  EnvConfig env;
  DisturbanceConfig disturbance;
};

// `<base>_level<level, 2 decimals>`: the name `hjarl-solver solve` gives level `level` of value function `base`.
std::string level_value_function_name(const std::string& base, double level);

// Reads a task section (the map under `task:`); every map read is finished, so unknown keys anywhere in it are
// errors. Checks the disturbance against the task (kinds the task supports, vector sizes against the task's
// disturbance dimension) and names the offending key.
TaskConfig read_task_config(const config::Node& task);
// Loads a file whose root holds `task:` (configs/envs/*.yaml), applies "key=value" overrides
// ("task.seed=3"), reads the task and rejects any other key of the file.
TaskConfig load_task_config(const std::string& path, const std::vector<std::string>& overrides = {});

std::unique_ptr<Environment> make_environment(const TaskConfig& task);

// Answers value-function names; may throw (the message is passed on) or return nullptr (not available).
using ValueFunctionResolver = std::function<std::shared_ptr<hj::ValueFunctionSource>(const std::string& name)>;

// Resolves each name once and holds the sources: the disturbance sources built from it keep references, so
// the cache must outlive them. Every environment of one thread may share one cache (LocalValueFunction is
// safe for sequential use from one thread; see value_function_source.hpp).
class ValueFunctionCache {
 public:
  explicit ValueFunctionCache(ValueFunctionResolver resolver);
  // The named source; `key` (e.g. "task.disturbance.value_function_1v0") goes into the error when the
  // resolver throws or returns nullptr.
  const std::shared_ptr<hj::ValueFunctionSource>& get(const std::string& name, std::string_view key);
  std::size_t size() const { return sources_.size(); }

 private:
  ValueFunctionResolver resolver_;
  std::map<std::string, std::shared_ptr<hj::ValueFunctionSource>, std::less<>> sources_;
};

// The environment of `task` with the value functions its start distribution needs taken from `value_functions`
// (the SIG game's boundary_starts); the cache must outlive the environment. Same as make_environment(task) when
// the task's starts need none.
std::unique_ptr<Environment> make_environment(const TaskConfig& task, ValueFunctionCache& value_functions);
// The value functions the environment's start distribution asks for (SIG with boundary_starts: its value function).
std::vector<std::string> start_value_function_names(const TaskConfig& task);

// The disturbance source of `task` (nullptr-free: kind none gives a NoDisturbance). Not yet bound: pass it to
// Environment::set_disturbance, which checks it against the environment.
std::unique_ptr<DisturbanceSource> make_disturbance(const TaskConfig& task, ValueFunctionCache& value_functions);

// The same with a custom lookup of value functions by (name, config key); VectorEnvironment uses it to hand
// each environment its view of a batched query.
using ValueFunctionLookup = std::function<hj::ValueFunctionSource&(const std::string& name, std::string_view key)>;
std::unique_ptr<DisturbanceSource> make_disturbance(const TaskConfig& task, const ValueFunctionLookup& lookup);

// The hj, hj_boltzmann or hj_uniform source of `task` with level i's value function given by `level_source(i)`
// (i indexes task.disturbance.levels); VectorEnvironment uses it to give each level its own batch.
class HjDisturbance;
std::unique_ptr<HjDisturbance> make_hj_disturbance(const TaskConfig& task,
                                                   const std::function<hj::ValueFunctionSource&(int level)>& level_source);

// The adversary's disturbance dimension of a task (sig 2, dubins 1, quadrotor 3, pendulum 1).
int disturbance_dim(const TaskConfig& task);

}  // namespace hjarl::sim
