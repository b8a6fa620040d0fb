// The rollout worker with learned adversaries (RARL, RAP; task disturbance `external`) against independent truth:
// adversary log-probs recomputed from the published adversary weights (the Gaussian density in double), the
// adversary's action driving the pendulum's disturbance torque (clip(a, -1, 1) x the bound, Gymnasium's equation
// plus d); RAP's per-episode draw is uniform, fixed within an episode, reproducible from the seed and different
// across seeds; a saved state with adversaries continues bit for bit.
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/worker/rollout_worker.hpp"

namespace hjarl::worker {
namespace {

using namespace std::chrono_literals;

sim::TaskConfig pendulum_task(int max_steps = 200) {
  sim::TaskConfig t;
  t.name = "pendulum";
  sim::PendulumConfig p;
  p.max_steps = max_steps;
  t.env = p;
  t.disturbance.kind = sim::DisturbanceKind::external;
  return t;
}

sim::ValueFunctionResolver no_value_functions() {
  return [](const std::string&) -> std::shared_ptr<hj::ValueFunctionSource> { return nullptr; };
}

nn::ActorCritic<float> network(int act, std::uint64_t seed, float log_std) {
  nn::ActorCriticSpec s;
  s.obs_dim = 3;
  s.act_dim = act;
  s.actor_hidden = {16};
  s.critic_hidden = {16};
  nn::ActorCritic<float> m(s);
  std::mt19937_64 rng(seed);
  nn::orthogonal_init(m, rng, log_std);
  m.parameters() *= 3.0f;  // a mean that is not ~0 everywhere
  m.log_std().setConstant(log_std);
  return m;
}

rl::PolicyWeightsMessage message(const nn::ActorCritic<float>& m, std::uint64_t version, const std::string& role) {
  rl::PolicyWeightsMessage w;
  w.run_id = "t";
  w.policy_version = version;
  w.role = role;
  w.parameters = nn::save_parameters(m);
  return w;
}

RolloutWorkerConfig worker_config(int adversaries, int envs, int steps, std::uint64_t seed = 5) {
  RolloutWorkerConfig c;
  c.worker_index = 0;
  c.num_envs = envs;
  c.num_steps = steps;
  c.run_seed = seed;
  c.run_id = "t";
  c.poll = 10ms;
  c.adversaries = adversaries;
  return c;
}

// Publishes a protagonist and K adversaries at `version`.
struct Weights {
  Weights(int k, std::uint64_t version) : protagonist(network(1, 3, -0.3f)) {
    for (int i = 0; i < k; ++i) adversaries.push_back(network(1, 10 + i, -0.5f - 0.2f * i));
    for (int i = 0; i < k; ++i) channel.publish(message(adversaries[i], version, rl::adversary_role(i)));
    channel.publish(message(protagonist, version, std::string(rl::kProtagonistRole)));
  }
  nn::ActorCritic<float> protagonist;
  std::vector<nn::ActorCritic<float>> adversaries;
  rl::InProcessWeights channel;
};

TEST(AdversaryWorker, AdversaryLogProbsComeFromItsWeightsAndItsActionDrivesTheDisturbance) {
  Weights w(2, 4);
  rl::RecordingExperienceSink sink;
  RolloutWorker worker(worker_config(2, 3, 300, 9), pendulum_task(100), no_value_functions(), w.channel, sink);
  EXPECT_EQ(worker.num_adversaries(), 2);
  ASSERT_TRUE(worker.follow_weights(0ms));
  EXPECT_EQ(worker.policy_version(), 4);
  rl::ExperienceBatchData b;
  worker.collect(b);
  EXPECT_EQ(b.check_shape(), "");
  ASSERT_EQ(b.adversary_actions.size(), b.num_samples());  // the pendulum's disturbance is one torque
  ASSERT_EQ(b.adversary_log_probs.size(), b.num_samples());
  ASSERT_EQ(b.adversary_indices.size(), b.num_samples());
  EXPECT_EQ(b.adversary_index, -1);  // several adversaries act in a RAP batch

  std::vector<nn::ActorCriticWorkspace<float>> ws;
  for (const auto& m : w.adversaries) ws.emplace_back(m, 1);
  int clipped = 0;
  std::map<int, int> used;
  for (std::uint32_t e = 0; e < b.env_count; ++e) {
    for (std::uint32_t t = 0; t < b.steps; ++t) {
      const std::size_t i = e * b.steps + t;
      const float* obs = b.observations.data() + 3 * i;
      const int k = b.adversary_indices[i];
      ASSERT_TRUE(k == 0 || k == 1);
      ++used[k];
      nn::Vector<float> z(3);
      for (int j = 0; j < 3; ++j) z[j] = obs[j];
      const double mu = nn::mean_action(w.adversaries[static_cast<std::size_t>(k)], ws[static_cast<std::size_t>(k)], z)[0];
      const double sigma = std::exp(static_cast<double>(w.adversaries[static_cast<std::size_t>(k)].log_std()[0]));
      const double a = b.adversary_actions[i];
      const double log_prob = -(a - mu) * (a - mu) / (2 * sigma * sigma) - std::log(sigma) - 0.5 * std::log(2 * std::numbers::pi);
      ASSERT_NEAR(b.adversary_log_probs[i], log_prob, 2e-5) << "env " << e << " step " << t;
      // Gymnasium's pendulum with u + d, d = clip(a_adv, -1, 1) x 2 (the task's disturbance bound).
      if (b.truncated[i] || t + 1 == b.steps) continue;
      const double th = std::atan2(obs[1], obs[0]), thdot = obs[2];
      const double u = std::clamp(static_cast<double>(b.actions[i]), -2.0, 2.0);
      const double d = std::clamp(a, -1.0, 1.0) * 2.0;
      clipped += std::abs(a) > 1.0;
      const double next = std::clamp(thdot + (15.0 * std::sin(th) + 3.0 * (u + d)) * 0.05, -8.0, 8.0);
      ASSERT_NEAR(b.observations[3 * (i + 1) + 2], next, 1e-4) << "env " << e << " step " << t;
    }
  }
  EXPECT_GT(clipped, 0);  // the clip was exercised
  EXPECT_GT(used[0], 0);
  EXPECT_GT(used[1], 0);
  // Episode summaries name their adversary.
  ASSERT_EQ(b.episodes.size(), 9u);
  for (const auto& ep : b.episodes) EXPECT_TRUE(ep.adversary_index == 0 || ep.adversary_index == 1);

  // RARL: one adversary, batch-level index 0, no per-step indices.
  Weights w1(1, 0);
  RolloutWorker rarl(worker_config(0, 2, 50), pendulum_task(), no_value_functions(), w1.channel, sink);
  EXPECT_EQ(rarl.num_adversaries(), 1);  // external disturbance: at least one adversary
  ASSERT_TRUE(rarl.follow_weights(0ms));
  rarl.collect(b);
  EXPECT_EQ(b.adversary_index, 0);
  EXPECT_TRUE(b.adversary_indices.empty());
  EXPECT_EQ(b.adversary_log_probs.size(), b.num_samples());
}

TEST(AdversaryWorker, WaitsForTheAdversariesOfTheProtagonistsVersion) {
  nn::ActorCritic<float> p = network(1, 3, -0.3f), a = network(1, 4, -0.3f);
  rl::InProcessWeights channel;
  rl::RecordingExperienceSink sink;
  RolloutWorker worker(worker_config(1, 1, 10), pendulum_task(), no_value_functions(), channel, sink);
  channel.publish(message(p, 0, std::string(rl::kProtagonistRole)));
  EXPECT_FALSE(worker.follow_weights(0ms));  // no adversary yet
  EXPECT_EQ(worker.policy_version(), -1);
  channel.publish(message(a, 0, rl::adversary_role(0)));
  EXPECT_TRUE(worker.follow_weights(0ms));  // the protagonist's weights waited
  EXPECT_EQ(worker.policy_version(), 0);
  ASSERT_NE(worker.adversary_model(0), nullptr);
  EXPECT_EQ(nn::save_parameters(*worker.adversary_model(0)), nn::save_parameters(a));
  // A task without an external disturbance refuses adversaries.
  sim::TaskConfig none = pendulum_task();
  none.disturbance.kind = sim::DisturbanceKind::none;
  EXPECT_THROW(RolloutWorker(worker_config(1, 1, 10), none, no_value_functions(), channel, sink), std::invalid_argument);
}

// The adversary of each episode, per environment, over `batches` batches.
std::vector<int> episode_draws(std::uint64_t seed, int k, int batches, std::vector<std::int32_t>* steps = nullptr) {
  Weights w(k, 0);
  rl::RecordingExperienceSink sink;
  RolloutWorker worker(worker_config(k, 4, 200, seed), pendulum_task(10), no_value_functions(), w.channel, sink);
  EXPECT_TRUE(worker.follow_weights(0ms));
  std::vector<int> draws;
  for (int i = 0; i < batches; ++i) {
    rl::ExperienceBatchData b;
    worker.collect(b);
    for (std::uint32_t e = 0; e < b.env_count; ++e) {
      // Fixed within an episode: it changes only after a step that ended one.
      for (std::uint32_t t = 1; t < b.steps; ++t) {
        const std::size_t j = e * b.steps + t;
        if (!b.truncated[j - 1] && !b.terminated[j - 1]) {
          EXPECT_EQ(b.adversary_indices[j], b.adversary_indices[j - 1]);
        }
      }
    }
    for (const auto& ep : b.episodes) draws.push_back(ep.adversary_index);
    if (steps) steps->insert(steps->end(), b.adversary_indices.begin(), b.adversary_indices.end());
  }
  return draws;
}

TEST(AdversaryWorker, RapDrawsTheEpisodesAdversaryUniformlyAndReproducibly) {
  constexpr int K = 3;
  std::vector<std::int32_t> steps_a, steps_b;
  const std::vector<int> a = episode_draws(21, K, 8, &steps_a);
  ASSERT_EQ(a.size(), 8u * 4u * 20u);  // 10-step episodes
  std::vector<int> counts(K, 0);
  for (int k : a) {
    ASSERT_GE(k, 0);
    ASSERT_LT(k, K);
    ++counts[static_cast<std::size_t>(k)];
  }
  // Uniform: Pearson's chi-square with 2 degrees of freedom below its 0.999 quantile (13.8).
  const double expected = static_cast<double>(a.size()) / K;
  double chi2 = 0;
  for (int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 13.8) << counts[0] << " " << counts[1] << " " << counts[2];
  // Reproducible from the seed (the environment's stream), different for another seed.
  EXPECT_EQ(episode_draws(21, K, 8, &steps_b), a);
  EXPECT_EQ(steps_b, steps_a);
  EXPECT_NE(episode_draws(22, K, 8), a);
}

TEST(AdversaryWorker, RestoredStateWithAdversariesContinuesBitForBit) {
  Weights w(2, 0);
  rl::RecordingExperienceSink sink;
  RolloutWorker a(worker_config(2, 3, 150), pendulum_task(), no_value_functions(), w.channel, sink);
  ASSERT_TRUE(a.follow_weights(0ms));
  rl::ExperienceBatchData first;
  a.collect(first);
  a.collect(first);  // 300 steps: every environment is 100 steps into its second episode
  const nn::Bytes state = a.save_state();

  RolloutWorker b(worker_config(2, 3, 150), pendulum_task(), no_value_functions(), w.channel, sink);
  b.restore_state(state);
  ASSERT_TRUE(b.follow_weights(0ms));
  for (int e = 0; e < 3; ++e) EXPECT_EQ(b.episode_adversary(e), a.episode_adversary(e));
  rl::ExperienceBatchData next_a, next_b;
  a.collect(next_a);
  b.collect(next_b);
  EXPECT_EQ(next_b.observations, next_a.observations);  // replayed with the adversary's torques
  EXPECT_EQ(next_b.actions, next_a.actions);
  EXPECT_EQ(next_b.adversary_actions, next_a.adversary_actions);
  EXPECT_EQ(next_b.adversary_log_probs, next_a.adversary_log_probs);
  EXPECT_EQ(next_b.adversary_indices, next_a.adversary_indices);
  EXPECT_EQ(next_b.rewards, next_a.rewards);
  ASSERT_EQ(next_b.episodes.size(), next_a.episodes.size());
  for (std::size_t k = 0; k < next_a.episodes.size(); ++k) {
    EXPECT_EQ(next_b.episodes[k].episode_return, next_a.episodes[k].episode_return);
    EXPECT_EQ(next_b.episodes[k].adversary_index, next_a.episodes[k].adversary_index);
  }
}

}  // namespace
}  // namespace hjarl::worker
