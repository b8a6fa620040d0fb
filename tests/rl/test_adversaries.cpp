// RARL and RAP in the learner against independent truth: the adversary update equals PPO written out by hand over
// the batch with reward -r (the protagonist's scaled reward, negated) and the adversary's own critic values; the
// alternation schedule changes exactly one side's parameters and Adam state per update (the other stays bit for
// bit); RAP's adversaries learn only from the steps they acted in; a checkpoint with adversaries restores a learner
// that continues bit for bit; configuration errors name the field.
#include <cmath>
#include <filesystem>
#include <random>

#include <unistd.h>

#include <gtest/gtest.h>

#include "hjarl/nn/serialisation.hpp"
#include "hjarl/rl/learner.hpp"

namespace hjarl::rl {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kObs = 2, kAct = 1, kAdv = 2, kSteps = 4;

LearnerConfig adversarial_config(const std::string& algorithm, int count) {
  LearnerConfig c;
  c.algorithm = algorithm;
  c.run_id = "test";
  c.seed = 11;
  c.num_envs = 3;
  c.num_steps = kSteps;
  c.total_steps = 3 * kSteps * 8;
  c.network.obs_dim = kObs;
  c.network.act_dim = kAct;
  c.network.actor_hidden = {8};
  c.network.critic_hidden = {8};
  c.reward_scale = 0.5;
  c.ppo.num_minibatches = 2;
  c.ppo.update_epochs = 2;
  c.ppo.learning_rate = 1e-2;
  c.receive_timeout = 5ms;
  c.adversary.count = count;
  c.adversary.network = c.network;
  c.adversary.network.act_dim = kAdv;
  c.adversary.network.actor_hidden = {6};
  c.adversary.ppo = c.ppo;
  c.adversary.ppo.learning_rate = 2e-2;
  c.adversary.protagonist_updates = 1;
  c.adversary.adversary_updates = 1;
  return c;
}

// A batch of pseudo-random steps with adversary actions and log-probs; `owner(env)` names the adversary of each
// environment (-1: every step adversary 0 through adversary_index, no per-step indices).
ExperienceBatchData make_batch(const std::string& sender, std::uint64_t seq, std::uint64_t version, std::uint32_t envs,
                               std::uint64_t seed, const std::vector<int>& owner = {}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  ExperienceBatchData b;
  b.sender_id = sender;
  b.run_id = "test";
  b.policy_version = version;
  b.batch_sequence = seq;
  b.env_count = envs;
  b.steps = kSteps;
  b.observation_dim = kObs;
  b.action_dim = kAct;
  const std::size_t n = b.num_samples();
  for (std::size_t i = 0; i < n * kObs; ++i) b.observations.push_back(u(rng));
  for (std::size_t i = 0; i < n; ++i) {
    b.actions.push_back(u(rng));
    b.log_probs.push_back(-1.f + 0.1f * u(rng));
    b.rewards.push_back(u(rng));
    b.values.push_back(u(rng));
    for (int j = 0; j < kAdv; ++j) b.adversary_actions.push_back(u(rng));
    b.adversary_log_probs.push_back(-2.f + 0.1f * u(rng));
  }
  b.terminated.assign(n, 0);
  b.truncated.assign(n, 0);
  b.terminated[0 * kSteps + 1] = 1;
  b.truncated[(envs - 1) * kSteps + 2] = 1;
  for (std::uint8_t t : b.truncated) {
    if (t) {
      for (int i = 0; i < kObs; ++i) b.bootstrap_observations.push_back(u(rng));
    }
  }
  for (std::size_t i = 0; i < envs * kObs; ++i) b.last_observations.push_back(u(rng));
  if (owner.empty()) {
    b.adversary_index = 0;
  } else {
    b.adversary_index = -1;
    for (std::uint32_t e = 0; e < envs; ++e) {
      for (int t = 0; t < kSteps; ++t) b.adversary_indices.push_back(owner[e]);
    }
  }
  b.episodes.push_back({-3.0, 10, "captured", -1.0, owner.empty() ? 0 : owner[0]});
  return b;
}

struct Rig {
  explicit Rig(const LearnerConfig& c) : queue(64), learner(c, weights, queue, stats) {}
  RecordingWeightsPublisher weights;
  InProcessExperienceQueue queue;
  RecordingStatsSink stats;
  Learner learner;
  void send(ExperienceBatchData b) { ASSERT_TRUE(queue.send(std::move(b), 0ms)); }
};

// Adversary PPO by hand, RARL (adversary 0 in every step): -r x reward_scale, V_k(s_t) of the adversary's critic,
// V_k(s'_t) on truncation and at the batch end, GAE, ppo_update.
void reference_adversary_update(nn::ActorCritic<float>& model, PpoOptimiser<float>& optimiser, std::mt19937_64& rng,
                                const LearnerConfig& c, const std::vector<ExperienceBatchData>& ordered,
                                std::int64_t iteration, float reward_sign) {
  const Index E = c.num_envs, T = c.num_steps;
  RolloutBuffer<float> buf(kObs, kAdv, T, E);
  std::vector<std::pair<Index, const float*>> boots;  // column, observation
  Index env = 0;
  for (const auto& b : ordered) {
    std::size_t boot = 0;
    for (Index e = 0; e < b.env_count; ++e, ++env) {
      for (Index t = 0; t < T; ++t) {
        const std::size_t src = static_cast<std::size_t>(e * T + t);
        const Index col = t * E + env;
        for (int i = 0; i < kObs; ++i) buf.obs(i, col) = b.observations[src * kObs + i];
        for (int i = 0; i < kAdv; ++i) buf.actions(i, col) = b.adversary_actions[src * kAdv + i];
        buf.log_probs[col] = b.adversary_log_probs[src];
        buf.rewards[col] = reward_sign * static_cast<float>(b.rewards[src] * c.reward_scale);
        buf.terminated[static_cast<std::size_t>(col)] = b.terminated[src];
        buf.truncated[static_cast<std::size_t>(col)] = b.truncated[src];
        if (b.truncated[src]) {
          boots.push_back({col, b.bootstrap_observations.data() + kObs * boot++});
        } else if (t + 1 == T) {
          boots.push_back({col, b.last_observations.data() + kObs * e});
        }
      }
    }
  }
  nn::ActorCriticWorkspace<float> ws(model, T * E);
  nn::forward_critic(model, ws, buf.obs);
  buf.values = ws.values();
  for (Index col = 0; col + E < T * E; ++col) buf.next_values[col] = buf.values[col + E];
  nn::Matrix<float> bobs(kObs, static_cast<Index>(boots.size()));
  for (std::size_t k = 0; k < boots.size(); ++k) {
    for (int i = 0; i < kObs; ++i) bobs(i, static_cast<Index>(k)) = boots[k].second[i];
  }
  nn::forward_critic(model, ws, bobs);
  for (std::size_t k = 0; k < boots.size(); ++k) buf.next_values[boots[k].first] = ws.values()[static_cast<Index>(k)];
  buf.compute_advantages(c.adversary.ppo.gamma, c.adversary.ppo.gae_lambda);
  PpoWorkspace<float> pws(model, buf.size(), c.adversary.ppo.minibatch_size(buf.size()));
  ppo_update(model, optimiser, buf, c.adversary.ppo, learning_rates(c.adversary.ppo, iteration, c.num_updates()), rng,
             pws);
}

struct Snapshot {
  nn::Bytes protagonist, protagonist_adam, adversary, adversary_adam;
};
Snapshot snapshot(const Learner& l, int k = 0) {
  Snapshot s;
  s.protagonist = nn::save_parameters(l.model());
  s.protagonist_adam = nn::save_adam_state(l.optimiser().actor);
  const nn::Bytes critic = nn::save_adam_state(l.optimiser().critic);
  s.protagonist_adam.insert(s.protagonist_adam.end(), critic.begin(), critic.end());
  s.adversary = nn::save_parameters(l.adversary_model(k));
  s.adversary_adam = nn::save_adam_state(l.adversary_optimiser(k).actor);
  const nn::Bytes acritic = nn::save_adam_state(l.adversary_optimiser(k).critic);
  s.adversary_adam.insert(s.adversary_adam.end(), acritic.begin(), acritic.end());
  return s;
}

TEST(Adversaries, RarlAdversaryUpdateIsPpoOnTheNegatedScaledReward) {
  const LearnerConfig c = adversarial_config("rarl", 1);
  Rig rig(c);
  rig.learner.publish_weights();
  rig.send(make_batch("worker/0", 0, 0, 2, 1));
  rig.send(make_batch("worker/1", 0, 0, 1, 2));
  ASSERT_TRUE(rig.learner.update());  // update 0: the protagonist's
  ASSERT_FALSE(c.trains_protagonist(1));

  nn::ActorCritic<float> model = rig.learner.adversary_model(0);
  PpoOptimiser<float> optimiser = rig.learner.adversary_optimiser(0);
  std::mt19937_64 rng = rig.learner.shuffle_engine();
  nn::ActorCritic<float> model_plus = model;
  PpoOptimiser<float> optimiser_plus = optimiser;
  std::mt19937_64 rng_plus = rng;
  const std::vector<ExperienceBatchData> ordered = {make_batch("worker/0", 1, 1, 2, 3), make_batch("worker/1", 1, 1, 1, 4)};
  rig.send(ordered[1]);  // out of order: the learner sorts by worker
  rig.send(ordered[0]);
  ASSERT_TRUE(rig.learner.update());  // update 1: the adversary's
  reference_adversary_update(model, optimiser, rng, c, ordered, 2, -1.f);
  EXPECT_EQ(nn::save_parameters(rig.learner.adversary_model(0)), nn::save_parameters(model));
  // With reward +r the adversary would have learned something else: the sign matters.
  reference_adversary_update(model_plus, optimiser_plus, rng_plus, c, ordered, 2, +1.f);
  EXPECT_NE(nn::save_parameters(rig.learner.adversary_model(0)), nn::save_parameters(model_plus));

  // Both roles are published with the same version after every update.
  const auto published = rig.weights.published();
  ASSERT_EQ(published.size(), 6u);  // initial + 2 updates, adversary then protagonist each time
  EXPECT_EQ(published[4].role, "adversary/0");
  EXPECT_EQ(published[5].role, "protagonist");
  EXPECT_EQ(published[4].policy_version, 2u);
  EXPECT_EQ(published[5].policy_version, 2u);
  EXPECT_EQ(published[4].parameters, nn::save_parameters(rig.learner.adversary_model(0)));
  // Stats per role.
  const LearnerStatsData& s = rig.learner.last_stats();
  EXPECT_EQ(s.loss("trained_protagonist"), 0.0);
  EXPECT_TRUE(std::isnan(s.loss("policy_loss")));
  EXPECT_TRUE(std::isfinite(s.loss("adversary/0/policy_loss")));
  EXPECT_EQ(s.loss("adversary/0/samples"), 12.0);
  EXPECT_GT(s.loss("adversary/0/minibatch_steps"), 0.0);
  EXPECT_EQ(s.loss("adversary/0/learning_rate"), 2e-2 * (1.0 - 1.0 / 8.0));  // annealed at iteration 2 of 8
}

TEST(Adversaries, AlternationTrainsOneSideAndLeavesTheOtherBitIdentical) {
  LearnerConfig c = adversarial_config("rarl", 1);
  c.adversary.protagonist_updates = 2;
  c.adversary.adversary_updates = 3;
  c.total_steps = 3 * kSteps * 7;
  Rig rig(c);
  rig.learner.publish_weights();
  const std::vector<bool> expected = {true, true, false, false, false, true, true};
  for (std::uint64_t u = 0; u < expected.size(); ++u) {
    EXPECT_EQ(c.trains_protagonist(static_cast<std::int64_t>(u)), expected[u]) << u;
    const Snapshot before = snapshot(rig.learner);
    rig.send(make_batch("worker/0", u, u, 3, 100 + u));
    ASSERT_TRUE(rig.learner.update());
    const Snapshot after = snapshot(rig.learner);
    if (expected[u]) {
      EXPECT_NE(after.protagonist, before.protagonist) << "update " << u;
      EXPECT_NE(after.protagonist_adam, before.protagonist_adam) << "update " << u;
      EXPECT_EQ(after.adversary, before.adversary) << "update " << u;
      EXPECT_EQ(after.adversary_adam, before.adversary_adam) << "update " << u;
    } else {
      EXPECT_EQ(after.protagonist, before.protagonist) << "update " << u;
      EXPECT_EQ(after.protagonist_adam, before.protagonist_adam) << "update " << u;
      EXPECT_NE(after.adversary, before.adversary) << "update " << u;
      EXPECT_NE(after.adversary_adam, before.adversary_adam) << "update " << u;
    }
    EXPECT_EQ(rig.learner.last_stats().loss("trained_protagonist"), expected[u] ? 1.0 : 0.0);
  }
  // Without adversaries every update is the protagonist's.
  LearnerConfig ppo = adversarial_config("ppo", 0);
  for (std::int64_t u = 0; u < 30; ++u) {
    EXPECT_TRUE(ppo.trains_protagonist(u));
    EXPECT_FALSE(ppo.trains_adversaries(u));
  }
  // Simultaneous: both sides in every update.
  LearnerConfig both = adversarial_config("rap", 2);
  both.adversary.simultaneous = true;
  Rig sim(both);
  sim.learner.publish_weights();
  for (std::uint64_t u = 0; u < 2; ++u) {
    EXPECT_TRUE(both.trains_protagonist(static_cast<std::int64_t>(u)));
    EXPECT_TRUE(both.trains_adversaries(static_cast<std::int64_t>(u)));
    const Snapshot before0 = snapshot(sim.learner, 0), before1 = snapshot(sim.learner, 1);
    sim.send(make_batch("worker/0", u, u, 3, 200 + u, {0, 1, 0}));
    ASSERT_TRUE(sim.learner.update());
    const Snapshot after0 = snapshot(sim.learner, 0), after1 = snapshot(sim.learner, 1);
    EXPECT_NE(after0.protagonist, before0.protagonist);
    EXPECT_NE(after0.adversary, before0.adversary);
    EXPECT_NE(after1.adversary, before1.adversary);
    EXPECT_EQ(sim.learner.last_stats().loss("trained_protagonist"), 1.0);
    EXPECT_TRUE(std::isfinite(sim.learner.last_stats().loss("adversary/1/policy_loss")));
  }
}

TEST(Adversaries, RapAdversariesLearnOnlyFromTheirOwnSteps) {
  LearnerConfig c = adversarial_config("rap", 3);
  c.adversary.protagonist_updates = 1;
  c.adversary.adversary_updates = 1;
  // Environments 0 and 1 of worker 0 belong to adversary 0, environment 0 of worker 1 to adversary 1; adversary 2
  // has no episode in this batch.
  const auto batches = [](bool perturb) {
    ExperienceBatchData a = make_batch("worker/0", 1, 1, 2, 3, {0, 0});
    ExperienceBatchData b = make_batch("worker/1", 1, 1, 1, 4, {1});
    if (perturb) {  // change everything adversary 0 saw and did
      for (auto& r : a.rewards) r = -3.f * r + 0.25f;
      for (auto& x : a.adversary_actions) x = 0.5f - x;
      for (auto& x : a.adversary_log_probs) x -= 0.3f;
      for (auto& x : a.observations) x *= 1.5f;
    }
    return std::vector<ExperienceBatchData>{a, b};
  };
  std::vector<nn::Bytes> results[2];
  for (int perturb = 0; perturb < 2; ++perturb) {
    Rig rig(c);
    rig.learner.publish_weights();
    rig.send(make_batch("worker/0", 0, 0, 2, 1, {0, 1}));
    rig.send(make_batch("worker/1", 0, 0, 1, 2, {2}));
    ASSERT_TRUE(rig.learner.update());
    std::vector<nn::Bytes> initial;
    for (int k = 0; k < 3; ++k) initial.push_back(nn::save_parameters(rig.learner.adversary_model(k)));
    for (auto& b : batches(perturb == 1)) rig.send(std::move(b));
    ASSERT_TRUE(rig.learner.update());
    const LearnerStatsData& s = rig.learner.last_stats();
    EXPECT_EQ(s.loss("adversary/0/samples"), 8.0);
    EXPECT_EQ(s.loss("adversary/1/samples"), 4.0);
    EXPECT_EQ(s.loss("adversary/2/samples"), 0.0);
    EXPECT_NE(nn::save_parameters(rig.learner.adversary_model(0)), initial[0]);
    EXPECT_NE(nn::save_parameters(rig.learner.adversary_model(1)), initial[1]);
    EXPECT_EQ(nn::save_parameters(rig.learner.adversary_model(2)), initial[2]);  // no steps, no update
    for (int k = 0; k < 3; ++k) results[perturb].push_back(nn::save_parameters(rig.learner.adversary_model(k)));
  }
  EXPECT_NE(results[1][0], results[0][0]);  // adversary 0 saw the change
  EXPECT_EQ(results[1][1], results[0][1]);  // adversary 1 did not: none of those steps were its own
  EXPECT_EQ(results[1][2], results[0][2]);
}

TEST(Adversaries, BatchesWithoutValidAdversaryDataAreRejected) {
  const LearnerConfig c = adversarial_config("rap", 2);
  Rig rig(c);
  rig.learner.publish_weights();
  ExperienceBatchData no_actions = make_batch("worker/0", 0, 0, 3, 1, {0, 1, 0});
  no_actions.adversary_actions.clear();
  no_actions.adversary_log_probs.clear();
  rig.send(std::move(no_actions));
  rig.send(make_batch("worker/0", 1, 0, 3, 1, {0, 5, 0}));  // adversary 5 of 2
  rig.send(make_batch("worker/0", 2, 0, 3, 1));             // no per-step indices in a population run
  rig.send(make_batch("worker/0", 3, 0, 3, 1, {0, 1, 1}));
  ASSERT_TRUE(rig.learner.update());
  EXPECT_EQ(rig.learner.rejected_batches(), 3u);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hjarl_test_adversaries_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(Adversaries, CheckpointWithAdversariesContinuesBitForBit) {
  LearnerConfig c = adversarial_config("rap", 2);
  c.normalize_observations = true;
  c.normalize_rewards = true;
  c.adversary.protagonist_updates = 1;
  c.adversary.adversary_updates = 2;
  c.checkpoint_dir = fresh_dir("ckpt");
  Rig a(c);
  a.learner.publish_weights();
  for (std::uint64_t u = 0; u < 2; ++u) {  // the protagonist's, then the first of two adversary updates
    a.send(make_batch("worker/0", u, u, 3, 10 + u, {0, 1, 1}));
    ASSERT_TRUE(a.learner.update());
  }
  const fs::path saved = a.learner.save_checkpoint();
  for (int k = 0; k < 2; ++k) {
    for (const char* what : {"parameters", "adam_actor", "adam_critic"}) {
      EXPECT_TRUE(fs::exists(saved / ("adversary_" + std::to_string(k) + "_" + what + ".hjnn"))) << k << what;
    }
  }
  Rig b(c);
  b.learner.resume(c.checkpoint_dir);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(nn::save_parameters(b.learner.adversary_model(k)), nn::save_parameters(a.learner.adversary_model(k)));
  }
  for (std::uint64_t u = 2; u < 5; ++u) {  // adversaries, protagonist, adversaries
    for (Rig* r : {&a, &b}) {
      r->send(make_batch("worker/0", u, u, 3, 10 + u, {1, 0, 1}));
      ASSERT_TRUE(r->learner.update());
    }
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(nn::save_parameters(b.learner.adversary_model(k)), nn::save_parameters(a.learner.adversary_model(k)));
    }
    EXPECT_EQ(nn::save_parameters(b.learner.model()), nn::save_parameters(a.learner.model()));
    EXPECT_EQ(b.learner.last_stats().losses, a.learner.last_stats().losses);
  }
  // A run with another population refuses the checkpoint, naming the key.
  LearnerConfig other = c;
  other.adversary.count = 3;
  Rig d(other);
  try {
    d.learner.resume(c.checkpoint_dir);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("adversaries"), std::string::npos) << e.what();
  }
  fs::remove_all(c.checkpoint_dir);
}

TEST(Adversaries, ConfigErrorsNameTheField) {
  const auto message = [](const LearnerConfig& c) {
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(adversarial_config("rarl", 2)).find("adversary.count"), std::string::npos);
  EXPECT_NE(message(adversarial_config("ppo", 1)).find("adversary.count"), std::string::npos);
  EXPECT_NE(message(adversarial_config("rap", 0)).find("adversary.count"), std::string::npos);
  LearnerConfig c = adversarial_config("rarl", 1);
  c.adversary.adversary_updates = 0;
  EXPECT_NE(message(c).find("adversary.adversary_updates"), std::string::npos);
  c = adversarial_config("rarl", 1);
  c.adversary.network.obs_dim = 5;
  EXPECT_NE(message(c).find("adversary.network.obs_dim"), std::string::npos);
  EXPECT_EQ(message(adversarial_config("rap", 4)), "");
}

}  // namespace
}  // namespace hjarl::rl
