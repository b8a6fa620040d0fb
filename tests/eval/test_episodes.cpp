#include <gtest/gtest.h>

#include <cmath>

#include "hjarl/eval/episodes.hpp"
#include "hjarl/sim/pendulum.hpp"

using namespace hjarl;
using namespace hjarl::eval;

namespace {

sim::TaskConfig pendulum_task() {
  sim::TaskConfig t;
  t.name = "pendulum";
  t.env = sim::PendulumConfig{};
  t.disturbance.kind = sim::DisturbanceKind::none;
  return t;
}

sim::ValueFunctionResolver no_value_functions() {
  return [](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    throw std::runtime_error("no value function " + name);
  };
}

// A policy whose mean action is the constant u: every weight 0, the actor's output bias u.
ExportedPolicy constant_policy(float u) {
  nn::ActorCritic<float> m({3, 1, {4}, {4}, nn::Activation::tanh});
  m.parameters().setZero();
  const auto& actor = m.actor();
  m.parameters()[actor.bias_offset(actor.num_layers() - 1)] = u;
  return ExportedPolicy(std::move(m), std::nullopt, 10.0, "constant");
}

double angle_normalize(double x) { return x - 2 * M_PI * std::floor((x + M_PI) / (2 * M_PI)); }

// Gymnasium's pendulum by hand (pendulum.hpp's equations) from (th, thdot) under the constant torque u.
double pendulum_return(double th, double thdot, double u, int steps) {
  double ret = 0;
  for (int k = 0; k < steps; ++k) {
    ret -= angle_normalize(th) * angle_normalize(th) + 0.1 * thdot * thdot + 0.001 * u * u;
    thdot = std::clamp(thdot + (3.0 * 10.0 / 2.0 * std::sin(th) + 3.0 * u) * 0.05, -8.0, 8.0);
    th += thdot * 0.05;
  }
  return ret;
}

}  // namespace

// Pendulum episodes always run the 200-step limit; the returns follow from the initial states (drawn by resets from
// each seed's stream) and the equations integrated by hand; mean and population std over all seeds' episodes.
TEST(Episodes, PendulumStatisticsAgainstHandComputation) {
  const auto task = pendulum_task();
  ExportedPolicy policy = constant_policy(0.5f);
  EpisodesConfig cfg{3, 2, 7};
  const auto r = run_episodes(task, no_value_functions(), policy, cfg, "none");
  ASSERT_EQ(r.episodes.size(), 6u);
  std::vector<double> returns;
  for (std::uint64_t seed = 7; seed < 9; ++seed) {
    sim::Pendulum env;
    sim::RandomStream stream = sim::RandomStream::for_stream(seed, 0);
    std::vector<float> obs(3);
    for (int e = 0; e < 3; ++e) {
      env.reset(stream, obs);  // only for the initial state
      returns.push_back(pendulum_return(env.state()[0], env.state()[1], 0.5, 200));
    }
  }
  double mean = 0;
  for (double x : returns) mean += x / 6;
  double var = 0;
  for (double x : returns) var += (x - mean) * (x - mean) / 6;
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(r.episodes[k].length, 200);
    EXPECT_EQ(r.episodes[k].outcome, "time_limit");
    EXPECT_NEAR(r.episodes[k].episode_return, returns[k], 1e-6 * std::fabs(returns[k]));
  }
  EXPECT_EQ(r.episodes[3].seed, 8u);
  EXPECT_DOUBLE_EQ(r.length.mean, 200.0);
  EXPECT_DOUBLE_EQ(r.length.std, 0.0);
  EXPECT_NEAR(r.episode_return.mean, mean, 1e-6 * std::fabs(mean));
  EXPECT_NEAR(r.episode_return.std, std::sqrt(var), 1e-6 * std::fabs(mean));
  const double seed7 = (returns[0] + returns[1] + returns[2]) / 3;
  EXPECT_NEAR(r.return_per_seed[0].mean, seed7, 1e-6 * std::fabs(seed7));
  const auto j = to_json(r);
  EXPECT_EQ(j.at("outcomes").at("time_limit").get<int>(), 6);
  EXPECT_EQ(j.at("per_episode").size(), 6u);
  EXPECT_NEAR(j.at("return").at("mean").get<double>(), mean, 1e-6 * std::fabs(mean));
}

TEST(Episodes, NamedDisturbances) {
  sim::TaskConfig quad;
  quad.name = "quadrotor";
  quad.env = sim::QuadrotorConfig{};
  quad.disturbance.kind = sim::DisturbanceKind::hj_boltzmann;
  quad.disturbance.value_function = "quadrotor";
  quad.disturbance.levels = {0.0, 1.0, 2.0};
  const auto random = with_evaluation_disturbance(quad, "random");
  EXPECT_EQ(random.disturbance.kind, sim::DisturbanceKind::random);
  EXPECT_EQ(random.disturbance.half_width, (std::vector<double>{1.2 * 5.3e-3, 1.2 * 5.3e-3, 0.0}));
  const auto constant = with_evaluation_disturbance(quad, "constant");
  EXPECT_EQ(constant.disturbance.value, (std::vector<double>{0.003, 0.003, 0.0}));
  const auto hj = with_evaluation_disturbance(quad, "hj_random_level");
  EXPECT_EQ(hj.disturbance.kind, sim::DisturbanceKind::hj_uniform);
  EXPECT_EQ(hj.disturbance.levels, quad.disturbance.levels);
  EXPECT_EQ(hj.disturbance.value_function, "quadrotor");
  EXPECT_EQ(with_evaluation_disturbance(quad, "none").disturbance.kind, sim::DisturbanceKind::none);
  EXPECT_EQ(with_evaluation_disturbance(quad, "task").disturbance.kind, sim::DisturbanceKind::hj_boltzmann);

  const auto message = [](const sim::TaskConfig& t, const char* name, std::vector<double> v = {}) {
    try {
      with_evaluation_disturbance(t, name, v);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(quad, "gusty").find("unknown disturbance \"gusty\""), std::string::npos);
  EXPECT_NE(message(pendulum_task(), "constant").find("needs a value"), std::string::npos);
  EXPECT_NE(message(pendulum_task(), "hj_random_level").find("HJ value function"), std::string::npos);
  EXPECT_NE(message(quad, "constant", {1.0}).find("3-dimensional"), std::string::npos);
  EXPECT_EQ(with_evaluation_disturbance(pendulum_task(), "constant", {0.25}).disturbance.value, std::vector<double>{0.25});
}

// A constant disturbance torque changes the hand-computed returns exactly as the equations say.
TEST(Episodes, ConstantDisturbanceEntersTheDynamics) {
  const auto task = with_evaluation_disturbance(pendulum_task(), "constant", {0.4});
  ExportedPolicy policy = constant_policy(-0.2f);
  const auto r = run_episodes(task, no_value_functions(), policy, {1, 1, 3}, "constant");
  sim::Pendulum env;
  sim::RandomStream stream = sim::RandomStream::for_stream(3, 0);
  std::vector<float> obs(3);
  env.reset(stream, obs);
  // u + d = -0.2 + 0.4 in the dynamics, u alone in the reward.
  double th = env.state()[0], thdot = env.state()[1], ret = 0;
  const double u = static_cast<double>(-0.2f);
  for (int k = 0; k < 200; ++k) {
    ret -= angle_normalize(th) * angle_normalize(th) + 0.1 * thdot * thdot + 0.001 * u * u;
    thdot = std::clamp(thdot + (15.0 * std::sin(th) + 3.0 * (u + 0.4)) * 0.05, -8.0, 8.0);
    th += thdot * 0.05;
  }
  EXPECT_NEAR(r.episodes.at(0).episode_return, ret, 1e-6 * std::fabs(ret));
}
