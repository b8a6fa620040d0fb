// The learner against independent truth: its update equals a PPO update written out by hand over the same
// experience (environment-major batches laid out time-major, ordered by worker, truncations bootstrapped with
// the critic, terminations not); stale, foreign and malformed batches are dropped and counted; stats are what
// the episodes say; a checkpoint restores a learner that continues bit for bit.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include <gtest/gtest.h>

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/rl/learner.hpp"

namespace hjarl::rl {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kObs = 2, kAct = 1, kSteps = 4;

LearnerConfig small_config() {
  LearnerConfig c;
  c.run_id = "test";
  c.seed = 7;
  c.num_envs = 3;
  c.num_steps = kSteps;
  c.total_steps = 3 * kSteps * 3;  // three updates
  c.network.obs_dim = kObs;
  c.network.act_dim = kAct;
  c.network.actor_hidden = {8};
  c.network.critic_hidden = {8};
  c.reward_scale = 0.5;
  c.ppo.num_minibatches = 2;
  c.ppo.update_epochs = 2;
  c.ppo.learning_rate = 1e-2;
  c.receive_timeout = 5ms;
  return c;
}

// A batch of `envs` environments with pseudo-random contents; flags at fixed places: env 0 terminates at t = 1,
// the last env is truncated at t = 2 (mid-batch) and, for single-env batches, at t = 3 (the last step).
ExperienceBatchData make_batch(const std::string& sender, std::uint64_t seq, std::uint64_t version, std::uint32_t envs,
                               std::uint64_t seed) {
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
  }
  b.terminated.assign(n, 0);
  b.truncated.assign(n, 0);
  b.terminated[0 * kSteps + 1] = 1;
  const std::size_t last = envs - 1;
  b.truncated[last * kSteps + 2] = 1;
  if (envs == 1) {
    b.terminated[1] = 0;
    b.truncated[3] = 1;
  }
  for (std::uint8_t t : b.truncated) {
    if (t) {
      for (int i = 0; i < kObs; ++i) b.bootstrap_observations.push_back(u(rng));
    }
  }
  for (std::size_t i = 0; i < envs * kObs; ++i) b.last_observations.push_back(u(rng));
  b.episodes.push_back({-3.0, 10, "captured", 0.2, -1});
  b.episodes.push_back({-1.0, 20, "attacker_arrived", 0.7, -1});
  return b;
}

// The same update by hand: CleanRL's buffers filled from the batches in worker order.
void reference_update(nn::ActorCritic<float>& model, PpoOptimiser<float>& optimiser, std::mt19937_64& rng,
                      const LearnerConfig& c, const std::vector<ExperienceBatchData>& ordered, std::int64_t iteration) {
  const Index E = c.num_envs, T = c.num_steps;
  RolloutBuffer<float> buf(kObs, kAct, T, E);
  nn::ActorCriticWorkspace<float> ws(model, 1);
  Index env = 0;
  for (const auto& b : ordered) {
    std::size_t boot = 0;
    for (Index e = 0; e < b.env_count; ++e, ++env) {
      for (Index t = 0; t < T; ++t) {
        const std::size_t src = static_cast<std::size_t>(e * T + t);
        const Index col = t * E + env;
        for (int i = 0; i < kObs; ++i) buf.obs(i, col) = b.observations[src * kObs + i];
        buf.actions(0, col) = b.actions[src];
        buf.log_probs[col] = b.log_probs[src];
        buf.values[col] = b.values[src];
        buf.rewards[col] = static_cast<float>(b.rewards[src] * c.reward_scale);
        buf.terminated[static_cast<std::size_t>(col)] = b.terminated[src];
        buf.truncated[static_cast<std::size_t>(col)] = b.truncated[src];
        const float* next_obs = nullptr;
        if (b.truncated[src]) {
          next_obs = b.bootstrap_observations.data() + kObs * boot++;
        } else if (t + 1 == T) {
          next_obs = b.last_observations.data() + kObs * e;
        }
        if (next_obs) {
          nn::Vector<float> o(kObs);
          for (int i = 0; i < kObs; ++i) o[i] = next_obs[i];
          buf.next_values[col] = nn::value(model, ws, o);
        } else if (!b.terminated[src]) {
          buf.next_values[col] = b.values[src + 1];
        }
      }
    }
  }
  buf.compute_advantages(c.ppo.gamma, c.ppo.gae_lambda);
  PpoWorkspace<float> pws(model, buf.size(), c.ppo.minibatch_size(buf.size()));
  ppo_update(model, optimiser, buf, c.ppo, learning_rates(c.ppo, iteration, c.num_updates()), rng, pws);
}

struct Rig {
  explicit Rig(LearnerConfig c = small_config()) : queue(64), learner(c, weights, queue, stats) {}
  RecordingWeightsPublisher weights;
  InProcessExperienceQueue queue;
  RecordingStatsSink stats;
  Learner learner;
  void send(ExperienceBatchData b) { ASSERT_TRUE(queue.send(std::move(b), 0ms)); }
};

TEST(Learner, UpdateEqualsPpoOverTheBatchesInWorkerOrder) {
  Rig rig;
  const LearnerConfig c = rig.learner.config();
  // Worker 1 delivers first: the learner must still lay worker 0's environments first.
  const auto b1 = make_batch("worker/1", 0, 0, 1, 11);
  const auto b0 = make_batch("worker/0", 0, 0, 2, 10);
  rig.send(b1);
  rig.send(b0);
  rig.learner.publish_weights();
  ASSERT_TRUE(rig.learner.update());

  nn::ActorCritic<float> model(c.network);
  std::mt19937_64 rng(c.seed);
  nn::orthogonal_init(model, rng, c.log_std_init);
  PpoOptimiser<float> optimiser(model, c.ppo);
  reference_update(model, optimiser, rng, c, {b0, b1}, 1);

  const auto got = rig.learner.model().parameters();
  const auto want = model.parameters();
  ASSERT_EQ(got.size(), want.size());
  for (Index i = 0; i < got.size(); ++i) {
    // Batched versus single-observation critic evaluations of the bootstraps may round differently.
    EXPECT_NEAR(got[i], want[i], 1e-5) << "parameter " << i;
  }
  // And the swapped order is a different update (the order matters, so the check above has teeth).
  nn::ActorCritic<float> swapped(c.network);
  std::mt19937_64 rng2(c.seed);
  nn::orthogonal_init(swapped, rng2, c.log_std_init);
  PpoOptimiser<float> opt2(swapped, c.ppo);
  reference_update(swapped, opt2, rng2, c, {b1, b0}, 1);
  EXPECT_GT((swapped.parameters() - got).cwiseAbs().maxCoeff(), 1e-4);

  // Weights: version 0 then 1, the latter the updated parameters.
  const auto published = rig.weights.published();
  ASSERT_EQ(published.size(), 2u);
  EXPECT_EQ(published[0].policy_version, 0u);
  EXPECT_EQ(published[1].policy_version, 1u);
  EXPECT_EQ(published[1].role, "protagonist");
  EXPECT_EQ(published[1].run_id, "test");
  EXPECT_EQ(published[1].parameters, nn::save_parameters(rig.learner.model()));
  EXPECT_TRUE(published[1].observation_normalizer.empty());  // not normalising
}

TEST(Learner, StaleForeignAndMalformedBatchesAreDroppedAndCounted) {
  LearnerConfig c = small_config();
  c.level_edges = {0.0, 0.5, 1.0};
  Rig rig(c);
  rig.learner.publish_weights();
  rig.send(make_batch("worker/0", 0, 0, 2, 1));
  rig.send(make_batch("worker/1", 0, 0, 1, 2));
  ASSERT_TRUE(rig.learner.update());
  EXPECT_EQ(rig.learner.version(), 1u);

  // Version 0 experience arriving after the update is off-policy now.
  rig.send(make_batch("worker/2", 0, 0, 2, 3));
  auto foreign = make_batch("worker/3", 0, 1, 1, 4);
  foreign.run_id = "another run";
  rig.send(foreign);
  auto future = make_batch("worker/3", 1, 9, 1, 5);  // from a version the learner never published
  rig.send(future);
  auto broken = make_batch("worker/3", 2, 1, 1, 6);
  broken.values.pop_back();
  rig.send(broken);
  auto short_batch = make_batch("worker/3", 3, 1, 1, 7);
  short_batch.steps = 2;  // not num_steps
  rig.send(short_batch);
  rig.send(make_batch("worker/0", 1, 1, 2, 8));
  rig.send(make_batch("worker/1", 1, 1, 1, 9));
  rig.send(make_batch("worker/2", 1, 1, 1, 10));  // surplus: the batch is already full
  ASSERT_TRUE(rig.learner.update());
  EXPECT_EQ(rig.learner.version(), 2u);
  EXPECT_EQ(rig.learner.stale_steps_dropped(), 2u * kSteps);
  EXPECT_EQ(rig.learner.rejected_batches(), 4u);
  EXPECT_EQ(rig.learner.total_steps(), 2 * 3 * kSteps);
  // The surplus batch is still queued (the batch filled before it was read): by the next update it is stale.
  rig.send(make_batch("worker/0", 2, 2, 2, 11));
  rig.send(make_batch("worker/1", 2, 2, 1, 12));
  ASSERT_TRUE(rig.learner.update());
  EXPECT_EQ(rig.learner.stale_steps_dropped(), 3u * kSteps);

  const auto samples = rig.stats.samples();
  ASSERT_EQ(samples.size(), 3u);
  const LearnerStatsData& s = samples[1];
  EXPECT_EQ(s.update, 2u);
  EXPECT_EQ(s.policy_version, 2u);
  EXPECT_EQ(s.total_steps, 2u * 3 * kSteps);
  EXPECT_EQ(s.target_steps, 3u * 3 * kSteps);
  EXPECT_EQ(s.stale_steps_dropped, 2u * kSteps);
  // Episodes of every used or stale batch received since update 1: three batches, two episodes each.
  EXPECT_EQ(s.episodes, 6u);
  EXPECT_DOUBLE_EQ(s.episode_return_mean, -2.0);
  EXPECT_DOUBLE_EQ(s.episode_length_mean, 15.0);
  EXPECT_DOUBLE_EQ(s.outcome_rate("captured"), 0.5);
  EXPECT_DOUBLE_EQ(s.outcome_rate("attacker_arrived"), 0.5);
  EXPECT_EQ(s.level_counts, (std::vector<std::uint64_t>{3, 3}));  // levels 0.2 and 0.7
  // Lag over the batches received: the stale one lagged by one version, the two used ones by none.
  EXPECT_NEAR(s.policy_lag_mean, 1.0 / 3.0, 1e-12);
  EXPECT_EQ(s.workers_alive, 3u);  // worker/3's batches were all rejected
  EXPECT_FALSE(std::isnan(s.loss("approx_kl")));
  EXPECT_GE(s.timing("update_seconds"), 0.0);
  EXPECT_TRUE(rig.learner.done());
}

TEST(Learner, UpdateReturnsFalseWhenStoppedWhileWaiting) {
  Rig rig;
  rig.learner.publish_weights();
  int asked = 0;
  EXPECT_FALSE(rig.learner.update([&] { return ++asked > 3; }));
  EXPECT_EQ(rig.learner.version(), 0u);
}

TEST(Learner, ConfigErrorsNameTheField) {
  LearnerConfig c = small_config();
  c.algorithm = "a2c";
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("LearnerConfig.algorithm"), std::string::npos);
  }
  c = small_config();
  c.total_steps = 5;  // less than one update
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(Learner, LogStdScheduleCapsTheLogStdOnTheLinearCeiling) {
  LearnerConfig c = small_config();
  c.log_std_init = 0.0;
  c.log_std_final = -3.0;  // three updates: ceilings -1, -2, -3
  c.validate();
  EXPECT_DOUBLE_EQ(c.log_std_ceiling(0), 0.0);
  EXPECT_DOUBLE_EQ(c.log_std_ceiling(1), -1.0);
  EXPECT_DOUBLE_EQ(c.log_std_ceiling(3), -3.0);
  EXPECT_DOUBLE_EQ(c.log_std_ceiling(10), -3.0);  // flat after the last update
  EXPECT_TRUE(std::isinf(small_config().log_std_ceiling(2)));  // off by default
  Rig rig(c);
  rig.learner.publish_weights();
  for (int u = 1; u <= 3; ++u) {
    rig.send(make_batch("worker/0", static_cast<std::uint64_t>(u - 1), static_cast<std::uint64_t>(u - 1), 3, 20 + u));
    ASSERT_TRUE(rig.learner.update());
    const auto log_std = rig.learner.model().log_std();
    // A learning rate of 1e-2 moves the log-std by about 1e-2 per step: the cap, not the gradient, sets it here.
    for (Index i = 0; i < log_std.size(); ++i) EXPECT_FLOAT_EQ(log_std[i], static_cast<float>(-u)) << "update " << u;
  }
  c.log_std_final = 0.5;  // above the initial value: not a falling ceiling
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hjarl_test_learner_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(Learner, CheckpointRestoresALearnerThatContinuesBitForBit) {
  LearnerConfig c = small_config();
  c.normalize_observations = true;
  c.normalize_rewards = true;
  c.checkpoint_dir = fresh_dir("ckpt");
  Rig a(c);
  a.learner.publish_weights();
  a.send(make_batch("worker/0", 0, 0, 2, 1));
  a.send(make_batch("worker/1", 0, 0, 1, 2));
  ASSERT_TRUE(a.learner.update());
  const fs::path saved = a.learner.save_checkpoint();
  EXPECT_EQ(saved.filename(), "update_00000001");
  const auto written = fs::last_write_time(saved / "state.json");
  EXPECT_EQ(a.learner.save_checkpoint(), saved);  // a second call for the same update keeps the folder as it is
  EXPECT_EQ(fs::last_write_time(saved / "state.json"), written);
  for (const char* f : {"parameters.hjnn", "adam_actor.hjnn", "adam_critic.hjnn", "observation_normalizer.hjnn",
                        "reward_statistics.hjnn", "state.json"}) {
    EXPECT_TRUE(fs::exists(saved / f)) << f;
  }
  std::ifstream latest(c.checkpoint_dir / "latest");
  std::string name;
  latest >> name;
  EXPECT_EQ(name, "update_00000001");

  Rig b(c);
  b.learner.resume(c.checkpoint_dir);
  EXPECT_EQ(b.learner.version(), 1u);
  EXPECT_EQ(b.learner.total_steps(), 3 * kSteps);
  EXPECT_EQ(nn::save_parameters(b.learner.model()), nn::save_parameters(a.learner.model()));
  EXPECT_EQ(save_running_mean_std(b.learner.observation_statistics()),
            save_running_mean_std(a.learner.observation_statistics()));
  // The same next batch gives the same next weights, to the bit (Adam moments, statistics, reward returns and
  // the shuffling engine all came back).
  for (Rig* r : {&a, &b}) {
    r->send(make_batch("worker/0", 1, 1, 2, 3));
    r->send(make_batch("worker/1", 1, 1, 1, 4));
    ASSERT_TRUE(r->learner.update());
  }
  EXPECT_EQ(nn::save_parameters(b.learner.model()), nn::save_parameters(a.learner.model()));
  EXPECT_EQ(b.weights.published().back().observation_normalizer, a.weights.published().back().observation_normalizer);

  // Two more checkpoints: only keep_checkpoints (2) folders stay.
  a.learner.save_checkpoint();
  a.send(make_batch("worker/0", 2, 2, 2, 5));
  a.send(make_batch("worker/1", 2, 2, 1, 6));
  ASSERT_TRUE(a.learner.update());
  a.learner.save_checkpoint();
  EXPECT_FALSE(fs::exists(c.checkpoint_dir / "update_00000001"));
  EXPECT_TRUE(fs::exists(c.checkpoint_dir / "update_00000002"));
  EXPECT_TRUE(fs::exists(c.checkpoint_dir / "update_00000003"));

  // A run of another shape refuses the checkpoint and says which key differs.
  LearnerConfig other = c;
  other.num_steps = 8;
  other.total_steps = 3 * 8 * 3;
  Rig d(other);
  try {
    d.learner.resume(c.checkpoint_dir);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("num_steps"), std::string::npos) << e.what();
  }
  EXPECT_THROW(d.learner.resume(fresh_dir("missing")), std::runtime_error);
  fs::remove_all(c.checkpoint_dir);
}

}  // namespace
}  // namespace hjarl::rl
