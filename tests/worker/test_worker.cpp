// The rollout worker against independent truth: batches tagged with the worker, the acting version and a
// sequence; log-probs and values recomputed from the published weights (the Gaussian density written out in
// double); rewards and next observations from Gymnasium's pendulum equations; truncations bootstrapped,
// terminations not; episode summaries equal to the sums of their rewards; bad weights refused; a saved state
// restored into a fresh worker continues bit for bit; the synchronous loop sends one batch per version.
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/worker/rollout_worker.hpp"

namespace hjarl::worker {
namespace {

using namespace std::chrono_literals;

sim::TaskConfig pendulum_task() {
  sim::TaskConfig t;
  t.name = "pendulum";
  t.env = sim::PendulumConfig{};
  return t;
}

sim::ValueFunctionResolver no_value_functions() {
  return [](const std::string&) -> std::shared_ptr<hj::ValueFunctionSource> { return nullptr; };
}

nn::ActorCriticSpec spec_for(int obs, int act) {
  nn::ActorCriticSpec s;
  s.obs_dim = obs;
  s.act_dim = act;
  s.actor_hidden = {16, 16};
  s.critic_hidden = {16, 16};
  return s;
}

struct Policy {
  explicit Policy(int obs = 3, int act = 1, std::uint64_t seed = 3) : model(spec_for(obs, act)), rms(obs) {
    std::mt19937_64 rng(seed);
    nn::orthogonal_init(model, rng, -0.3);
    // A non-trivial mean: the output layer's gain 0.01 would make mu nearly 0 everywhere.
    model.parameters() *= 3.0f;
    model.log_std().setConstant(-0.3f);
    nn::Matrix<double> seen(obs, 50);
    for (nn::Index i = 0; i < seen.size(); ++i) seen.data()[i] = 0.3 + 2.0 * nn::standard_normal(rng);
    rms.update(seen);
  }
  rl::PolicyWeightsMessage message(std::uint64_t version, const std::string& run = "t") const {
    rl::PolicyWeightsMessage m;
    m.run_id = run;
    m.policy_version = version;
    m.parameters = nn::save_parameters(model);
    m.observation_normalizer = rl::save_running_mean_std(rms);
    return m;
  }
  nn::ActorCritic<float> model;
  rl::RunningMeanStd rms;
};

RolloutWorkerConfig worker_config(int index = 1, int envs = 2, int steps = 256) {
  RolloutWorkerConfig c;
  c.worker_index = index;
  c.num_envs = envs;
  c.num_steps = steps;
  c.run_seed = 5;
  c.run_id = "t";
  c.poll = 10ms;
  return c;
}

// Gymnasium's Pendulum-v1 step from the float observation (cos th, sin th, thdot) and the action.
struct PendulumTruth {
  double reward, next_thdot;
};
PendulumTruth pendulum_step(const float* obs, float action) {
  const double th = std::atan2(obs[1], obs[0]), thdot = obs[2];
  const double u = std::clamp(static_cast<double>(action), -2.0, 2.0);
  const double reward = -(th * th + 0.1 * thdot * thdot + 0.001 * u * u);
  const double next = std::clamp(thdot + (3.0 * 10.0 / 2.0 * std::sin(th) + 3.0 * u) * 0.05, -8.0, 8.0);
  return {reward, next};
}

TEST(RolloutWorker, BatchIsTaggedAndMatchesTheWeightsAndThePendulumEquations) {
  Policy policy;
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  weights.publish(policy.message(3));
  RolloutWorker worker(worker_config(), pendulum_task(), no_value_functions(), weights, sink);
  EXPECT_EQ(worker.policy_version(), -1);
  ASSERT_TRUE(worker.follow_weights(0ms));
  EXPECT_EQ(worker.policy_version(), 3);

  rl::ExperienceBatchData b;
  worker.collect(b);
  EXPECT_EQ(b.sender_id, "worker/1");
  EXPECT_EQ(b.run_id, "t");
  EXPECT_EQ(b.policy_version, 3u);
  EXPECT_EQ(b.batch_sequence, 0u);
  EXPECT_EQ(b.env_count, 2u);
  EXPECT_EQ(b.steps, 256u);
  EXPECT_EQ(b.observation_dim, 3u);
  EXPECT_EQ(b.action_dim, 1u);
  EXPECT_EQ(b.check_shape(), "");
  EXPECT_EQ(b.adversary_index, -1);

  nn::ActorCriticWorkspace<float> ws(policy.model, 1);
  const double sigma = std::exp(-0.3);
  std::size_t bootstrap = 0;
  for (std::uint32_t e = 0; e < b.env_count; ++e) {
    double episode_return = 0;
    for (std::uint32_t t = 0; t < b.steps; ++t) {
      const std::size_t i = e * b.steps + t;
      const float* obs = b.observations.data() + 3 * i;
      nn::Vector<float> z(3);
      for (int k = 0; k < 3; ++k) z[k] = obs[k];
      nn::MatrixView<float> zm(z.data(), 3, 1);
      policy.rms.normalise(zm);
      const double mu = nn::mean_action(policy.model, ws, z)[0];
      const double a = b.actions[i];
      const double log_prob = -(a - mu) * (a - mu) / (2 * sigma * sigma) - std::log(sigma) - 0.5 * std::log(2 * std::numbers::pi);
      ASSERT_NEAR(b.log_probs[i], log_prob, 2e-5) << "env " << e << " step " << t;
      ASSERT_NEAR(b.values[i], nn::value(policy.model, ws, z), 1e-5);
      const PendulumTruth truth = pendulum_step(obs, b.actions[i]);
      ASSERT_NEAR(b.rewards[i], truth.reward, 1e-4);
      episode_return += b.rewards[i];
      // Pendulum-v1 is never terminated, and truncated after 200 steps.
      EXPECT_EQ(b.terminated[i], 0);
      ASSERT_EQ(b.truncated[i], t == 199 ? 1 : 0) << "step " << t;
      const float* next = nullptr;
      if (b.truncated[i]) {
        next = b.bootstrap_observations.data() + 3 * bootstrap++;  // the observation the episode ended on
      } else if (t + 1 < b.steps) {
        next = b.observations.data() + 3 * (i + 1);
      } else {
        next = b.last_observations.data() + 3 * e;
      }
      ASSERT_NEAR(next[2], truth.next_thdot, 1e-4) << "step " << t;
      if (t == 199) {
        // The summary of the episode that ended here; the next observation is a fresh start.
        const auto& ep = b.episodes.at(e);
        EXPECT_EQ(ep.length, 200u);
        EXPECT_EQ(ep.outcome, "time_limit");
        EXPECT_EQ(ep.disturbance_level, -1.0);
        EXPECT_NEAR(ep.episode_return, episode_return, 1e-3);
        EXPECT_LE(std::abs(b.observations[3 * (i + 1) + 2]), 1.0f);  // reset: thdot ~ U(-1, 1)
      }
    }
  }
  EXPECT_EQ(bootstrap, 2u);
  EXPECT_EQ(b.episodes.size(), 2u);

  // The next batch starts where this one stopped.
  rl::ExperienceBatchData next;
  worker.collect(next);
  EXPECT_EQ(next.batch_sequence, 1u);
  for (std::uint32_t e = 0; e < 2; ++e) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(next.observations[3 * e * 256 + k], b.last_observations[3 * e + k]);
  }
}

TEST(RolloutWorker, StreamsDependOnTheSeedAndTheGlobalEnvironmentIndex) {
  Policy policy;
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  weights.publish(policy.message(0));
  const auto batch_of = [&](int index) {
    RolloutWorker w(worker_config(index, 2, 32), pendulum_task(), no_value_functions(), weights, sink);
    EXPECT_TRUE(w.follow_weights(0ms));
    rl::ExperienceBatchData b;
    w.collect(b);
    return b;
  };
  const auto a = batch_of(1), again = batch_of(1), other = batch_of(2);
  EXPECT_EQ(a.observations, again.observations);
  EXPECT_EQ(a.actions, again.actions);
  EXPECT_NE(a.observations, other.observations);
  // Environment 1 of worker 1 is the run's environment 3: its first observation is stream 3's reset.
  sim::RandomStream stream = sim::RandomStream::for_stream(5, 3);
  sim::Pendulum env;
  std::vector<float> obs(3);
  env.reset(stream, obs);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.observations[3 * 32 + k], obs[k]);
}

TEST(RolloutWorker, RefusesWeightsOfAnotherRunArchitectureOrWithNaNs) {
  Policy policy;
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  RolloutWorker worker(worker_config(), pendulum_task(), no_value_functions(), weights, sink);
  weights.publish(policy.message(1, "another run"));
  EXPECT_FALSE(worker.follow_weights(0ms));
  EXPECT_EQ(worker.policy_version(), -1);

  Policy wrong(4, 1);
  rl::InProcessWeights weights2;
  weights2.publish(wrong.message(1));
  RolloutWorker worker2(worker_config(), pendulum_task(), no_value_functions(), weights2, sink);
  EXPECT_FALSE(worker2.follow_weights(0ms));

  rl::InProcessWeights weights3;
  RolloutWorker worker3(worker_config(), pendulum_task(), no_value_functions(), weights3, sink);
  weights3.publish(policy.message(1));
  ASSERT_TRUE(worker3.follow_weights(0ms));
  rl::ExperienceBatchData before;
  Policy poisoned = policy;
  poisoned.model.parameters()[5] = NAN;
  weights3.publish(poisoned.message(2));
  EXPECT_FALSE(worker3.follow_weights(0ms));
  EXPECT_EQ(worker3.policy_version(), 1);  // still acting with version 1, whose parameters are intact
  worker3.collect(before);
  for (float lp : before.log_probs) ASSERT_TRUE(std::isfinite(lp));
  EXPECT_EQ(before.policy_version, 1u);
  // The refused version is not taken up again (latest-wins keeps it published); the next good one is.
  EXPECT_FALSE(worker3.follow_weights(20ms));
  weights3.publish(policy.message(3));
  EXPECT_TRUE(worker3.follow_weights(0ms));
  EXPECT_EQ(worker3.policy_version(), 3);
}

TEST(RolloutWorker, RestoredStateContinuesBitForBit) {
  Policy policy;
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  weights.publish(policy.message(0));
  RolloutWorker a(worker_config(0, 3, 150), pendulum_task(), no_value_functions(), weights, sink);
  ASSERT_TRUE(a.follow_weights(0ms));
  rl::ExperienceBatchData first;
  a.collect(first);  // 150 steps: every episode is mid-way (200 steps long)
  a.collect(first);  // 300: one ended, the next is 100 steps in
  const nn::Bytes state = a.save_state();

  RolloutWorker b(worker_config(0, 3, 150), pendulum_task(), no_value_functions(), weights, sink);
  b.restore_state(state);
  ASSERT_TRUE(b.follow_weights(0ms));
  rl::ExperienceBatchData next_a, next_b;
  a.collect(next_a);
  b.collect(next_b);
  EXPECT_EQ(next_b.batch_sequence, next_a.batch_sequence);
  EXPECT_EQ(next_b.observations, next_a.observations);
  EXPECT_EQ(next_b.actions, next_a.actions);
  EXPECT_EQ(next_b.log_probs, next_a.log_probs);
  EXPECT_EQ(next_b.rewards, next_a.rewards);
  EXPECT_EQ(next_b.bootstrap_observations, next_a.bootstrap_observations);
  ASSERT_EQ(next_b.episodes.size(), next_a.episodes.size());
  for (std::size_t k = 0; k < next_a.episodes.size(); ++k) {
    EXPECT_EQ(next_b.episodes[k].episode_return, next_a.episodes[k].episode_return);  // replayed returns too
  }

  nn::Bytes corrupt = state;
  corrupt[corrupt.size() / 2] ^= 0x40;
  EXPECT_THROW(b.restore_state(corrupt), std::runtime_error);
  RolloutWorker c(worker_config(0, 2, 150), pendulum_task(), no_value_functions(), weights, sink);
  EXPECT_THROW(c.restore_state(state), std::runtime_error);  // saved for 3 environments
}

TEST(RolloutWorker, TerminatedGameStepsAreNotBootstrapped) {
  sim::TaskConfig task;
  task.name = "reach_avoid_sig";
  task.env = sim::ReachAvoidSigConfig{};
  task.disturbance.kind = sim::DisturbanceKind::scripted;  // straight for the destination
  Policy policy(4, 2);
  policy.model.parameters() *= 0.0f;  // the defender stays put (mu = 0), up to the noise
  policy.model.log_std().setConstant(-6.0f);
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  weights.publish(policy.message(0));
  RolloutWorker worker(worker_config(0, 2, 1000), task, no_value_functions(), weights, sink);
  ASSERT_TRUE(worker.follow_weights(0ms));
  rl::ExperienceBatchData b;
  worker.collect(b);
  EXPECT_EQ(b.check_shape(), "");
  std::size_t terminated = 0;
  for (auto t : b.terminated) terminated += t;
  ASSERT_GE(terminated, 2u);  // a straight-line attacker arrives well within 1000 steps (5 s)
  std::size_t ended = 0;
  for (const auto& ep : b.episodes) {
    EXPECT_TRUE(ep.outcome == "attacker_arrived" || ep.outcome == "captured") << ep.outcome;
    ++ended;
  }
  EXPECT_EQ(ended, terminated);
  EXPECT_TRUE(b.bootstrap_observations.empty());  // no time limit was reached
}

TEST(RolloutWorker, MissingValueFunctionsSayHowToSolveThem) {
  sim::TaskConfig task;
  task.name = "reach_avoid_sig";
  task.env = sim::ReachAvoidSigConfig{};
  task.disturbance.kind = sim::DisturbanceKind::hj_attacker;
  task.disturbance.value_function_1v1 = "sig_1v1";
  task.disturbance.value_function_1v0 = "sig_1v0";
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  try {
    RolloutWorker worker(worker_config(), task, file_value_function_resolver("/nonexistent/vf", "configs/sig_game.yaml"),
                         weights, sink);
    FAIL() << "built a worker without value functions";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sig_1v1"), std::string::npos) << what;
    EXPECT_NE(what.find("hjarl-solver solve -c configs/sig_game.yaml"), std::string::npos) << what;
  }
}

TEST(RolloutWorker, SynchronousLoopSendsOneBatchPerVersion) {
  Policy policy;
  rl::InProcessWeights weights;
  rl::InProcessExperienceQueue queue(8);
  RolloutWorker worker(worker_config(0, 1, 16), pendulum_task(), no_value_functions(), weights, queue);
  std::atomic<bool> stop{false};
  std::thread thread([&] { worker.run(stop); });
  weights.publish(policy.message(0));
  auto b0 = queue.receive(5s);
  ASSERT_TRUE(b0.has_value());
  EXPECT_EQ(b0->policy_version, 0u);
  EXPECT_FALSE(queue.receive(100ms).has_value());  // waits for a newer version instead of acting off-policy
  weights.publish(policy.message(1));
  auto b1 = queue.receive(5s);
  ASSERT_TRUE(b1.has_value());
  EXPECT_EQ(b1->policy_version, 1u);
  EXPECT_EQ(b1->batch_sequence, 1u);
  // The state at the start of version 1's batch is kept for checkpoints.
  const auto snapshot = worker.state_at_version(1, 1s);
  ASSERT_TRUE(snapshot.has_value());
  EXPECT_FALSE(worker.state_at_version(7, 20ms).has_value());
  stop = true;
  weights.close();
  queue.close();
  thread.join();
}

}  // namespace
}  // namespace hjarl::worker
