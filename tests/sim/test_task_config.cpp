// TaskConfig: every shipped configs/envs file parses, builds and steps with the value-function names the solver's
// configs produce and the parameters they were solved with; bad keys and values are refused naming the key path.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "hjarl/hj/solve_config.hpp"
#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/sim/game_attackers.hpp"
#include "hjarl/sim/hj_disturbance.hpp"
#include "hjarl/sim/task_config.hpp"
#include "sim_test_support.hpp"

namespace hjarl::sim {
namespace {

using ::testing::HasSubstr;

const std::string kRoot = HJARL_SOURCE_DIR;

// Small in-process solves standing in for the shipped value functions; every quadrotor level is answered by the
// one coarse level-1.0 solve (HjDisturbance scales its disturbance set to each level). Records the names asked.
struct FakeResolver {
  std::vector<std::string> asked;
  ValueFunctionResolver resolver() {
    return [this](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
      asked.push_back(name);
      if (name == "sig_1v1") return std::make_shared<hj::LocalValueFunction>(test::sig_1v1());
      if (name == "sig_1v0") return std::make_shared<hj::LocalValueFunction>(test::sig_1v0());
      if (name == "dubins_1v0") return std::make_shared<hj::LocalValueFunction>(test::dubins_1v0());
      if (name.rfind("quadrotor_level", 0) == 0) return std::make_shared<hj::LocalValueFunction>(test::quadrotor_level1());
      return nullptr;
    };
  }
};

// The names `hjarl-solver solve` gives the value functions of a solver config (without solving).
std::vector<std::string> solver_names(const std::string& file, std::vector<hj::ValueFunctionSpec>* specs = nullptr) {
  auto doc = config::load_file(kRoot + "/configs/" + file);
  auto cfg = hj::read_solve_config(doc);
  std::vector<std::string> names;
  for (const auto& s : cfg.value_functions) names.push_back(s.name);
  if (specs) *specs = std::move(cfg.value_functions);
  return names;
}

std::string env_file(const std::string& name) { return kRoot + "/configs/envs/" + name; }

// Builds, binds and steps a task for a few episodes; returns the number of steps taken.
int run_a_little(const TaskConfig& task, ValueFunctionCache& cache) {
  auto env = make_environment(task);
  auto src = make_disturbance(task, cache);
  env->set_disturbance(src.get());
  std::vector<float> obs(env->spec().observation.dim()), act(env->spec().action.dim(), 0.0f);
  RandomStream rng = RandomStream::for_stream(task.seed, 0);
  int steps = 0;
  for (int episode = 0; episode < 2; ++episode) {
    env->reset(rng, obs);
    for (int t = 0; t < 50; ++t, ++steps) {
      const auto r = env->step(act, obs);
      EXPECT_TRUE(std::isfinite(r.reward));
      for (const float o : obs) EXPECT_TRUE(std::isfinite(o));
      if (r.terminated || r.truncated) break;
    }
  }
  return steps;
}

TEST(TaskConfig, EveryShippedEnvConfigParsesBuildsAndSteps) {
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(kRoot + "/configs/envs")) files.insert(e.path().filename());
  EXPECT_EQ(files, (std::set<std::string>{"dubins_game.yaml", "pendulum.yaml", "quadrotor.yaml", "sig_game.yaml"}));
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    const TaskConfig task = load_task_config(env_file(f));
    FakeResolver fake;
    ValueFunctionCache cache(fake.resolver());
    EXPECT_GT(run_a_little(task, cache), 0);
    EXPECT_EQ(fake.asked, task.disturbance.value_function_names());
  }
}

TEST(TaskConfig, GameValueFunctionNamesAndParametersAreThoseOfTheSolverConfigs) {
  std::vector<hj::ValueFunctionSpec> specs;
  const auto sig = load_task_config(env_file("sig_game.yaml"));
  EXPECT_EQ(sig.disturbance.kind, DisturbanceKind::hj_attacker);
  EXPECT_EQ(sig.disturbance.value_function_names(), solver_names("sig_game.yaml", &specs));
  const auto& sc = std::get<ReachAvoidSigConfig>(sig.env);
  const auto p = specs.at(0).system->parameters();  // sig_1v1
  EXPECT_EQ(p.at("attacker_speed").get<double>(), sc.attacker_speed);
  EXPECT_EQ(p.at("defender_speed").get<double>(), sc.defender_speed);
  EXPECT_EQ(p.at("capture_radius").get<double>(), sc.capture_radius);
  EXPECT_FALSE(sc.defender_box);  // the solve's defender_set: disk
  ASSERT_EQ(sc.destinations.size(), 1u);
  EXPECT_EQ(p.at("destinations")[0][0].get<double>(), sc.destinations[0].x_min);
  EXPECT_EQ(p.at("destinations")[0][3].get<double>(), sc.destinations[0].y_max);

  const auto dub = load_task_config(env_file("dubins_game.yaml"));
  EXPECT_EQ(dub.disturbance.value_function_names(), solver_names("dubins_game.yaml", &specs));
  const auto& dc = std::get<ReachAvoidDubinsConfig>(dub.env);
  const auto q = specs.at(0).system->parameters();
  EXPECT_EQ(q.at("speed").get<double>(), dc.speed);
  EXPECT_EQ(q.at("attacker_max_turn").get<double>(), dc.attacker_max_turn);
  // The arena is the value function's grid: no attacker state is ever clamped onto it.
  EXPECT_EQ(specs.at(0).grid.lo(0), -dc.arena_half_width);
  EXPECT_EQ(specs.at(0).grid.hi(1), dc.arena_half_width);
}

TEST(TaskConfig, QuadrotorAsksForTheSolversTwentyOneLevelsWithBoltzmannWeights) {
  std::vector<hj::ValueFunctionSpec> specs;
  const auto task = load_task_config(env_file("quadrotor.yaml"));
  const auto names = task.disturbance.value_function_names();
  EXPECT_EQ(names, solver_names("quadrotor.yaml", &specs));
  ASSERT_EQ(names.size(), 21u);
  EXPECT_EQ(names.front(), "quadrotor_level0.00");
  EXPECT_EQ(names[3], "quadrotor_level0.30");
  EXPECT_EQ(names.back(), "quadrotor_level2.00");
  for (std::size_t i = 0; i < specs.size(); ++i) EXPECT_EQ(*specs[i].level, task.disturbance.levels[i]);
  // The environment's disturbance bound is the top level's box: 2 x the solve's torque bound (roll, pitch, yaw).
  const auto& qc = std::get<QuadrotorConfig>(task.env);
  const auto tb = specs.at(0).system->parameters().at("torque_bound");
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(qc.disturbance_bound[i], 2.0 * tb[i].get<double>(), 1e-15);
  EXPECT_EQ(qc.params.ixx, specs.at(0).system->parameters().at("ixx").get<double>());

  FakeResolver fake;
  ValueFunctionCache cache(fake.resolver());
  auto src = make_disturbance(task, cache);
  auto* hj = dynamic_cast<HjDisturbance*>(src.get());
  ASSERT_NE(hj, nullptr);
  EXPECT_EQ(hj->name(), "hj_boltzmann");
  // p(i) ~ exp(-level_i / 1): neighbouring levels 0.1 apart differ by the factor e^0.1.
  const auto& pr = hj->probabilities();
  double sum = 0;
  for (std::size_t i = 0; i < pr.size(); ++i) sum += pr[i];
  EXPECT_NEAR(sum, 1.0, 1e-12);
  for (std::size_t i = 1; i < pr.size(); ++i) EXPECT_NEAR(pr[i - 1] / pr[i], std::exp(0.1), 1e-9);
  EXPECT_NEAR(pr[0], (1 - std::exp(-0.1)) / (1 - std::exp(-2.1)), 1e-12);  // geometric series
}

TEST(TaskConfig, DisturbanceKindsBuildTheirSources) {
  const auto read = [](const std::string& yaml) {
    return read_task_config(config::load_string(yaml, "test").root().child("task"));
  };
  FakeResolver fake;
  ValueFunctionCache cache(fake.resolver());
  const auto make = [&](const TaskConfig& t) { return make_disturbance(t, cache); };

  auto t = read("task: {name: quadrotor, disturbance: {kind: random, half_width: [6.36e-3, 6.36e-3, 0]}}");
  EXPECT_EQ(make(t)->name(), "random");
  EXPECT_EQ(t.disturbance.half_width, (std::vector<double>{6.36e-3, 6.36e-3, 0.0}));
  t = read("task: {name: quadrotor, disturbance: {kind: constant, value: [0.003, 0.003, 0]}}");
  EXPECT_EQ(make(t)->name(), "constant");
  t = read("task: {name: quadrotor, disturbance: {kind: hj, value_function: quadrotor, level: 1.0}}");
  EXPECT_EQ(t.disturbance.value_function_names(), (std::vector<std::string>{"quadrotor_level1.00"}));
  EXPECT_EQ(make(t)->level(), 1.0);
  t = read("task: {name: quadrotor, disturbance: {kind: hj_uniform, value_function: quadrotor, levels: [0.5, 1.5]}}");
  auto u = make(t);
  EXPECT_EQ(dynamic_cast<HjDisturbance&>(*u).probabilities(), (std::vector<double>{0.5, 0.5}));
  t = read("task: {name: reach_avoid_sig, disturbance: {kind: scripted}}");
  EXPECT_EQ(make(t)->name(), "scripted");
  t = read("task: {name: reach_avoid_dubins, disturbance: {kind: external}}");
  EXPECT_NE(dynamic_cast<ExternalDisturbance*>(make(t).get()), nullptr);
  t = read("task: {name: pendulum}");
  EXPECT_EQ(make(t)->name(), "none");
  EXPECT_EQ(t.seed, 0u);
  // Overrides reach the task (as a CLI --set would).
  const auto o = load_task_config(env_file("sig_game.yaml"), {"task.seed=42", "task.env.max_steps=7"});
  EXPECT_EQ(o.seed, 42u);
  EXPECT_EQ(std::get<ReachAvoidSigConfig>(o.env).max_steps, 7);
}

// The error of reading `yaml` (a document with a `task:` map), checked for every key of the document.
std::string error_of(const std::string& yaml) {
  try {
    auto doc = config::load_string(yaml, "test");
    (void)read_task_config(doc.root().child("task"));
    doc.check_all_used();
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TaskConfig, BadKeysAndValuesAreRefusedNamingTheKey) {
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, env: {attacker_sped: 1.0}}"),
              AllOf(HasSubstr("task.env.attacker_sped"), HasSubstr("attacker_speed")));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, sed: 3}"), HasSubstr("task.sed"));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, seed: abc}"), HasSubstr("task.seed"));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, seed: -1}"), HasSubstr("task.seed"));
  EXPECT_THAT(error_of("task: {name: cartpole}"), AllOf(HasSubstr("task.name"), HasSubstr("cartpole")));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, env: {defender_speed: -1.5}}"), HasSubstr("task.env.defender_speed"));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, env: {defender_action: triangle}}"),
              HasSubstr("task.env.defender_action"));
  EXPECT_THAT(error_of("task: {name: quadrotor, env: {integrator: {kind: euler}}}"),
              HasSubstr("task.env.integrator.kind"));
  EXPECT_THAT(error_of("task: {name: quadrotor, env: {integrator: {knd: rk4}}}"), HasSubstr("task.env.integrator.knd"));
  EXPECT_THAT(error_of("task: {name: pendulum, disturbance: {kind: gust}}"), HasSubstr("task.disturbance.kind"));
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: hj_attacker, value_function_1v0: x}}"),
              AllOf(HasSubstr("task.disturbance.kind"), HasSubstr("quadrotor")));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, disturbance: {kind: hj, value_function: sig_1v1, level: 1}}"),
              AllOf(HasSubstr("task.disturbance.kind"), HasSubstr("hj_attacker")));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig, disturbance: {kind: hj_attacker, value_function_1v0: sig_1v0}}"),
              AllOf(HasSubstr("task.disturbance.value_function_1v1"), HasSubstr("missing")));
  EXPECT_THAT(error_of("task: {name: reach_avoid_dubins, disturbance: {kind: hj_attacker, value_function_1v0: d, "
                       "value_function_1v1: e}}"),
              HasSubstr("task.disturbance.value_function_1v1"));  // Dubins has no 1v1 function: unknown key
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: constant, value: [0.003, 0.003]}}"),
              AllOf(HasSubstr("task.disturbance.value"), HasSubstr("expected 3")));
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: random, half_width: [1, -1, 0]}}"),
              HasSubstr("task.disturbance.half_width"));
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: hj_boltzmann, value_function: q, levels: [1], levls: [1]}}"),
              HasSubstr("task.disturbance.levls"));
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: hj_boltzmann, value_function: q, levels: [0, 1], "
                       "energies: [1]}}"),
              HasSubstr("task.disturbance.energies"));
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: hj_boltzmann, value_function: q, levels: [0, 1], "
                       "temperature: 0}}"),
              HasSubstr("task.disturbance.temperature"));
  EXPECT_THAT(error_of("task: {name: quadrotor, disturbance: {kind: hj_uniform, value_function: q, "
                       "levels: {from: 0, to: 2, count: 21, cnt: 21}}}"),
              HasSubstr("task.disturbance.levels.cnt"));
  EXPECT_THAT(error_of("task: {name: reach_avoid_sig}\nalgorithm: ppo"), HasSubstr("algorithm"));
}

TEST(TaskConfig, MissingValueFunctionsAreReportedWithTheirKeyAndName) {
  const auto task = load_task_config(env_file("sig_game.yaml"));
  ValueFunctionCache none([](const std::string&) { return std::shared_ptr<hj::ValueFunctionSource>(); });
  try {
    (void)make_disturbance(task, none);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("task.disturbance.value_function_1v1"), HasSubstr("\"sig_1v1\"")));
  }
  ValueFunctionCache throwing([](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    throw std::runtime_error("no file " + name + ".npy");
  });
  try {
    (void)make_disturbance(task, throwing);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("task.disturbance.value_function_1v1"), HasSubstr("no file sig_1v1.npy")));
  }
}

TEST(TaskConfig, TheCacheResolvesEachNameOnce) {
  FakeResolver fake;
  ValueFunctionCache cache(fake.resolver());
  const auto task = load_task_config(env_file("sig_game.yaml"));
  auto a = make_disturbance(task, cache);
  auto b = make_disturbance(task, cache);
  EXPECT_EQ(fake.asked, (std::vector<std::string>{"sig_1v1", "sig_1v0"}));
  EXPECT_EQ(cache.size(), 2u);
}

}  // namespace
}  // namespace hjarl::sim
