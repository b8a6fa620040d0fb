// hjarl_rl: one full PPO update with the paper's game settings (2048 steps x 4 envs = 8192 samples,
// minibatches of 64, 15 epochs, 64-64 tanh, no KL early stop so that every epoch runs), GAE over that batch, and
// the learner's whole update (receiving the experience batches, laying them out, bootstrapping, GAE, PPO,
// publishing the weights) with the same settings.
//   build/bin/bench_rl
#include <random>

#include <benchmark/benchmark.h>

#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/rl/learner.hpp"
#include "hjarl/rl/ppo.hpp"

namespace {

using namespace hjarl;

rl::RolloutBuffer<float> random_batch(const nn::ActorCritic<float>& model, nn::Index num_steps, nn::Index num_envs) {
  rl::RolloutBuffer<float> buffer(model.obs_dim(), model.act_dim(), num_steps, num_envs);
  std::mt19937_64 rng(5);
  nn::ActorCriticWorkspace<float> ws(model, 1);
  nn::Vector<float> action(model.act_dim()), log_prob(1);
  for (nn::Index i = 0; i < buffer.size(); ++i) {
    for (nn::Index d = 0; d < model.obs_dim(); ++d) buffer.obs(d, i) = static_cast<float>(nn::standard_normal(rng));
    nn::forward(model, ws, buffer.obs.col(i));
    nn::sample_gaussian(ws.mean().col(0), model.log_std(), rng, action);
    buffer.actions.col(i) = action;
    nn::gaussian_log_prob(ws.mean(), model.log_std(), action, log_prob);
    buffer.log_probs[i] = log_prob[0];
    buffer.values[i] = ws.values()[0];
    buffer.rewards[i] = static_cast<float>(nn::standard_normal(rng));
    buffer.next_values[i] = buffer.values[i];
    buffer.terminated[static_cast<std::size_t>(i)] = (i % 997) == 0;
  }
  buffer.compute_advantages(0.99, 0.95);
  return buffer;
}

void BM_PpoUpdatePaperGame(benchmark::State& state) {
  nn::ActorCriticSpec spec;
  spec.obs_dim = state.range(0);
  spec.act_dim = 2;
  nn::ActorCritic<float> model(spec);
  std::mt19937_64 rng(1);
  nn::orthogonal_init(model, rng);
  const auto buffer = random_batch(model, 2048, 4);
  rl::PpoConfig config;
  config.num_minibatches = 128;
  config.update_epochs = 15;
  config.target_kl = 0.0;
  rl::PpoOptimiser<float> optimiser(model, config);
  rl::PpoWorkspace<float> ws(model, buffer.size(), config.minibatch_size(buffer.size()));
  const nn::ActorCritic<float> initial = model;
  for (auto _ : state) {
    state.PauseTiming();
    model = initial;  // every iteration updates the same policy (the copy is outside the timing)
    state.ResumeTiming();
    const auto stats = rl::ppo_update(model, optimiser, buffer, config, {3e-4, 3e-4}, rng, ws);
    benchmark::DoNotOptimize(stats.policy_loss);
  }
  // Samples processed by the optimiser: batch x epochs.
  state.SetItemsProcessed(state.iterations() * buffer.size() * config.update_epochs);
}
BENCHMARK(BM_PpoUpdatePaperGame)->Arg(4)->Arg(6)->Unit(benchmark::kMillisecond);

void BM_Gae8192(benchmark::State& state) {
  nn::ActorCriticSpec spec;
  spec.obs_dim = 4;
  spec.act_dim = 2;
  nn::ActorCritic<float> model(spec);
  auto buffer = random_batch(model, 2048, 4);
  for (auto _ : state) {
    buffer.compute_advantages(0.99, 0.95);
    benchmark::DoNotOptimize(buffer.advantages.data());
  }
  state.SetItemsProcessed(state.iterations() * buffer.size());
}
BENCHMARK(BM_Gae8192)->Unit(benchmark::kMicrosecond);

// Hands the learner the same four one-environment batches (2048 steps each) of whatever version it is at.
class ReplayedExperience final : public rl::ExperienceSource {
 public:
  ReplayedExperience() {
    std::mt19937_64 rng(3);
    for (int w = 0; w < 4; ++w) {
      rl::ExperienceBatchData b;
      b.sender_id = "worker/" + std::to_string(w);
      b.run_id = "bench";
      b.env_count = 1;
      b.steps = 2048;
      b.observation_dim = 4;
      b.action_dim = 2;
      const std::size_t n = b.num_samples();
      for (std::size_t i = 0; i < 4 * n; ++i) b.observations.push_back(static_cast<float>(nn::standard_normal(rng)));
      for (std::size_t i = 0; i < 2 * n; ++i) b.actions.push_back(static_cast<float>(nn::standard_normal(rng)));
      b.log_probs.assign(n, -2.8f);
      b.values.assign(n, 0.0f);
      for (std::size_t i = 0; i < n; ++i) b.rewards.push_back(static_cast<float>(nn::standard_normal(rng)));
      b.terminated.assign(n, 0);
      b.truncated.assign(n, 0);
      b.terminated[997] = 1;
      b.truncated[1999] = 1;
      b.bootstrap_observations.assign(4, 0.5f);
      b.last_observations.assign(4, 0.1f);
      batches_.push_back(std::move(b));
    }
  }
  const rl::Learner* learner = nullptr;
  std::optional<rl::ExperienceBatchData> receive(std::chrono::milliseconds) override {
    rl::ExperienceBatchData b = batches_[next_++ % batches_.size()];
    b.policy_version = learner->version();
    return b;
  }

 private:
  std::vector<rl::ExperienceBatchData> batches_;
  std::size_t next_ = 0;
};

struct NullWeights final : rl::WeightsPublisher {
  void publish(const rl::PolicyWeightsMessage&) override {}
};
struct NullStats final : rl::StatsSink {
  void publish(const rl::LearnerStatsData&) override {}
};

void BM_LearnerUpdatePaperGame(benchmark::State& state) {
  rl::LearnerConfig c;
  c.run_id = "bench";
  c.num_envs = 4;
  c.num_steps = 2048;
  c.total_steps = std::int64_t{1} << 40;
  c.network.obs_dim = 4;
  c.network.act_dim = 2;
  c.ppo.num_minibatches = 128;
  c.ppo.update_epochs = 15;
  c.ppo.target_kl = 0.0;
  c.normalize_observations = state.range(0) != 0;
  ReplayedExperience experience;
  NullWeights weights;
  NullStats stats;
  rl::Learner learner(c, weights, experience, stats);
  experience.learner = &learner;
  for (auto _ : state) {
    const bool updated = learner.update();
    benchmark::DoNotOptimize(updated);
  }
  state.SetItemsProcessed(state.iterations() * c.steps_per_update() * c.ppo.update_epochs);
}
BENCHMARK(BM_LearnerUpdatePaperGame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
