// The all-in-one run (learner + worker threads over the in-process channels): N updates straight give the same
// final weights, to the bit, as N/2 updates, a stop, a resume and N/2 more; a tiny end-to-end pendulum run
// writes its stats, checkpoint and exported policy; configuration errors name the key.
#include <atomic>
#include <thread>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "hjarl/nn/serialisation.hpp"
#include "hjarl/worker/rollout_worker.hpp"
#include "hjarl/worker/training.hpp"

namespace hjarl::worker {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hjarl_test_training_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

// Pendulum, 2 workers x 2 envs x 64 steps per update; episodes (200 steps) straddle batches, so a resume must
// restore environments mid-episode; normalisation on, so its statistics must come back too.
std::string pendulum_yaml(const fs::path& out, int total_updates) {
  return "run: {name: t, seed: 3, workers: 2, checkpoint_every: 0, output_dir: \"" + out.string() +
         "\", total_steps: " + std::to_string(total_updates * 4 * 64) +
         "}\n"
         "algorithm: ppo\n"
         "task: {name: pendulum}\n"
         "rollout: {num_envs: 4, num_steps: 64}\n"
         "policy: {actor_hidden: [16, 16], critic_hidden: [16, 16], normalize_observations: true, normalize_rewards: true}\n"
         "ppo: {learning_rate: 3.0e-3, num_minibatches: 4, update_epochs: 3, gamma: 0.9}\n";
}

TrainConfig config_from(const std::string& yaml) { return read_train_config(config::load_string(yaml, "test.yaml")); }

// Raises the stop flag once the learner has published the stats of update `at`.
class StopAt final : public rl::StatsSink {
 public:
  StopAt(std::uint64_t at, std::atomic<bool>& stop) : at_(at), stop_(stop) {}
  void publish(const rl::LearnerStatsData& s) override {
    if (s.update >= at_) stop_ = true;
  }

 private:
  std::uint64_t at_;
  std::atomic<bool>& stop_;
};

TEST(Training, ResumeReproducesTheUninterruptedRunBitForBit) {
  const fs::path straight = fresh_dir("straight"), split = fresh_dir("split");
  const auto a = train_in_process(config_from(pendulum_yaml(straight, 6)), std::nullopt, nullptr, nullptr);
  EXPECT_EQ(a.updates, 6);

  std::atomic<bool> stop{false};
  StopAt stop_at(3, stop);
  const auto b1 = train_in_process(config_from(pendulum_yaml(split, 6)), std::nullopt, &stop_at, &stop);
  EXPECT_EQ(b1.updates, 3);  // stopped, then checkpointed at exit
  EXPECT_EQ(b1.checkpoint.filename(), "update_00000003");
  for (int w = 0; w < 2; ++w) EXPECT_TRUE(fs::exists(b1.checkpoint / ("worker_" + std::to_string(w) + ".state")));
  const auto b2 = train_in_process(config_from(pendulum_yaml(split, 6)), split / "checkpoints", nullptr, nullptr);
  EXPECT_EQ(b2.updates, 3);
  EXPECT_EQ(b2.last_stats.total_steps, a.last_stats.total_steps);

  for (const char* file : {"parameters.hjnn", "adam_actor.hjnn", "adam_critic.hjnn", "observation_normalizer.hjnn",
                           "reward_statistics.hjnn", "worker_0.state", "worker_1.state"}) {
    EXPECT_EQ(rl::read_file(b2.checkpoint / file), rl::read_file(a.checkpoint / file)) << file;
  }
  EXPECT_EQ(rl::read_file(b2.policy_dir / "policy.hjnn"), rl::read_file(a.policy_dir / "policy.hjnn"));
  // The losses of the last update too: the same minibatches of the same experience.
  EXPECT_EQ(b2.last_stats.losses, a.last_stats.losses);

  // A different seed is a different run (so the equalities above are not vacuous).
  std::string other = pendulum_yaml(fresh_dir("other"), 6);
  other.replace(other.find("seed: 3"), 7, "seed: 4");
  const auto c = train_in_process(config_from(other), std::nullopt, nullptr, nullptr);
  EXPECT_NE(rl::read_file(c.policy_dir / "policy.hjnn"), rl::read_file(a.policy_dir / "policy.hjnn"));

  // A fresh run into a folder with checkpoints is refused unless told to overwrite.
  try {
    train_in_process(config_from(pendulum_yaml(straight, 6)), std::nullopt, nullptr, nullptr);
    FAIL() << "a second fresh run mixed its checkpoints with the first's";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  TrainConfig again = config_from(pendulum_yaml(straight, 6));
  again.overwrite = true;
  const auto a2 = train_in_process(again, std::nullopt, nullptr, nullptr);
  EXPECT_EQ(rl::read_file(a2.policy_dir / "policy.hjnn"), rl::read_file(b2.policy_dir / "policy.hjnn"));
  for (const auto& d : {straight, split}) fs::remove_all(d);
}

TEST(Training, TinyPendulumRunWritesStatsCheckpointAndPolicy) {
  const fs::path out = fresh_dir("smoke");
  std::string yaml = pendulum_yaml(out, 5);
  yaml += "evaluation: {episodes: 3, seed: 9}\n";
  rl::RecordingStatsSink progress;
  const auto r = train_in_process(config_from(yaml), std::nullopt, &progress, nullptr);
  EXPECT_EQ(r.updates, 5);
  EXPECT_LT(r.wall_seconds, 10.0);

  const auto samples = progress.samples();
  ASSERT_EQ(samples.size(), 5u);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_EQ(samples[k].update, k + 1);
    EXPECT_EQ(samples[k].policy_version, k + 1);
    EXPECT_EQ(samples[k].total_steps, (k + 1) * 256);
    EXPECT_EQ(samples[k].stale_steps_dropped, 0u);  // synchronous workers never act off-policy
    EXPECT_EQ(samples[k].policy_lag_mean, 0.0);
    EXPECT_EQ(samples[k].workers_alive, 2u);
    EXPECT_EQ(samples[k].algorithm, "ppo");
    EXPECT_EQ(samples[k].timing("batches"), 2.0);  // one batch per worker per update
  }
  // 256 steps per update of 200-step episodes: episodes end from update 1 (steps 200) on.
  EXPECT_EQ(samples[0].episodes, 0u);  // each env has made 64 steps
  std::uint64_t episodes = 0;
  for (const auto& s : samples) episodes += s.episodes;
  EXPECT_EQ(episodes, 4u);  // 4 envs x 320 steps: one episode each

  std::ifstream log(r.stats_log);
  std::string line;
  int lines = 0;
  while (std::getline(log, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j.at("update").get<int>(), ++lines);
    EXPECT_TRUE(j.at("losses").contains("approx_kl"));
    EXPECT_TRUE(j.at("timings").contains("update_seconds"));
  }
  EXPECT_EQ(lines, 5);

  // The exported policy is the checkpoint's network, with its normaliser and a manifest.
  EXPECT_EQ(rl::read_file(r.policy_dir / "policy.hjnn"), rl::read_file(r.checkpoint / "parameters.hjnn"));
  EXPECT_EQ(rl::read_file(r.policy_dir / "observation_normalizer.hjnn"),
            rl::read_file(r.checkpoint / "observation_normalizer.hjnn"));
  const auto model = nn::load_actor_critic<float>(rl::read_file(r.policy_dir / "policy.hjnn"));
  EXPECT_EQ(model.obs_dim(), 3);
  std::ifstream manifest_file(r.policy_dir / "manifest.json");
  const auto manifest = nlohmann::json::parse(manifest_file);
  EXPECT_EQ(manifest.at("task"), "pendulum");
  EXPECT_EQ(manifest.at("policy_version"), 5);
  EXPECT_EQ(manifest.at("action_high"), std::vector<double>{2.0});

  ASSERT_TRUE(r.evaluation.has_value());
  EXPECT_EQ(r.evaluation->episodes, 3);
  EXPECT_EQ(r.evaluation->length_mean, 200.0);
  EXPECT_LT(r.evaluation->return_mean, 0.0);  // Pendulum's rewards are never positive
  ASSERT_EQ(r.evaluation->per_episode.size(), 3u);
  double mean = 0;
  for (const auto& e : r.evaluation->per_episode) {
    EXPECT_EQ(e.initial_state.size(), 2u);  // (th, thdot)
    EXPECT_LE(std::abs(e.initial_state[1]), 1.0);  // reset: thdot ~ U(-1, 1)
    mean += e.episode_return / 3;
  }
  EXPECT_NEAR(mean, r.evaluation->return_mean, 1e-9);
  std::ifstream eval_log(r.evaluation_log);
  int eval_lines = 0;
  while (std::getline(eval_log, line)) ++eval_lines;
  EXPECT_EQ(eval_lines, 3);
  fs::remove_all(out);
}

std::string config_error(const std::string& yaml) {
  try {
    config_from(yaml);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Training, ConfigErrorsNameTheKey) {
  const std::string base = pendulum_yaml("/tmp/unused", 2);
  EXPECT_NE(config_error(base + "extra: 1\n").find("extra"), std::string::npos);
  std::string bad = base;
  bad.replace(bad.find("num_envs: 4"), 11, "num_envs: 3");
  EXPECT_NE(config_error(bad).find("rollout.num_envs"), std::string::npos) << config_error(bad);
  bad = base;
  bad.replace(bad.find("algorithm: ppo"), 14, "algorithm: ppo_random");
  bad.replace(bad.find("task: {name: pendulum}"), 22, "task: {name: pendulum, disturbance: {kind: none}}");
  EXPECT_NE(config_error(bad).find("task.disturbance.kind"), std::string::npos) << config_error(bad);
  bad = base;
  bad.replace(bad.find("task: {name: pendulum}"), 22, "task: {name: pendulum, seed: 2}");
  EXPECT_NE(config_error(bad).find("run.seed"), std::string::npos) << config_error(bad);
  bad = base;
  bad.replace(bad.find("algorithm: ppo"), 14, "algorithm: hjarl");
  EXPECT_NE(config_error(bad).find("explicit task.disturbance"), std::string::npos) << config_error(bad);
  bad = base;
  bad.replace(bad.find("learning_rate: 3.0e-3"), 21, "learning_rate: 2.0");
  EXPECT_NE(config_error(bad).find("ppo.learning_rate"), std::string::npos) << config_error(bad);
  // ppo_random's default disturbance is random; hjarl on the game defaults to the HJ attacker.
  bad = base;
  bad.replace(bad.find("algorithm: ppo"), 14, "algorithm: ppo_random");
  EXPECT_EQ(config_from(bad).task.disturbance.kind, sim::DisturbanceKind::random);
}

TEST(Training, HjarlLevelHistogramBinsAreCentredOnTheLevels) {
  const std::string yaml =
      "run: {name: q, total_steps: 100000}\n"
      "algorithm: hjarl\n"
      "task: {name: quadrotor, disturbance: {kind: hj_boltzmann, value_function: quadrotor, temperature: 0.5,\n"
      "       levels: {from: 0.0, to: 2.0, count: 21}}}\n"
      "rollout: {num_envs: 4, num_steps: 512}\n";
  const TrainConfig c = config_from(yaml);
  EXPECT_EQ(c.task.disturbance.kind, sim::DisturbanceKind::hj_boltzmann);
  ASSERT_EQ(c.learner.level_edges.size(), 22u);  // 21 bins, one per level
  EXPECT_NEAR(c.learner.level_edges.front(), -0.05, 1e-12);
  EXPECT_NEAR(c.learner.level_edges[1], 0.05, 1e-12);
  EXPECT_NEAR(c.learner.level_edges.back(), 2.05, 1e-12);
  EXPECT_EQ(c.learner.network.obs_dim, 17);  // the quadrotor's observation (REFERENCE.md 3)
  EXPECT_EQ(c.learner.network.act_dim, 4);
  // hjarl against no HJ source is not HJARL.
  std::string wrong = yaml;
  const auto from = wrong.find("disturbance: {"), to = wrong.find("}}}") + 2;
  wrong.replace(from, to - from, "disturbance: {kind: random}");
  try {
    config_from(wrong);
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("task.disturbance.kind"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hjarl::worker

namespace hjarl::worker {
namespace {

// Workers may leave: the learner needs num_envs x num_steps steps of its version and does not care who sends
// them. When worker 1 stops for good, worker 0 (resend_after_seconds) acts again with the weights it has and
// fills the batch, so training goes on; the experience lost is only the part worker 1 never sent.
TEST(Training, ALearnerKeepsTrainingWhenAWorkerLeaves) {
  using namespace std::chrono_literals;
  sim::TaskConfig task;
  task.name = "pendulum";
  task.env = sim::PendulumConfig{};
  rl::InProcessWeights weights;
  rl::InProcessExperienceQueue queue(8);
  rl::RecordingStatsSink stats;
  rl::LearnerConfig lc;
  lc.run_id = "leave";
  lc.num_envs = 2;
  lc.num_steps = 32;
  lc.total_steps = 6 * 2 * 32;
  lc.network.obs_dim = 3;
  lc.network.act_dim = 1;
  lc.network.actor_hidden = {8};
  lc.network.critic_hidden = {8};
  lc.receive_timeout = 10ms;
  rl::Learner learner(lc, weights, queue, stats);

  std::vector<std::unique_ptr<RolloutWorker>> workers;
  for (int w = 0; w < 2; ++w) {
    RolloutWorkerConfig wc;
    wc.worker_index = w;
    wc.num_envs = 1;
    wc.num_steps = 32;
    wc.run_id = "leave";
    wc.poll = 5ms;
    wc.resend_after_seconds = w == 0 ? 0.2 : 0.0;
    workers.push_back(std::make_unique<RolloutWorker>(wc, task, [](const std::string&) { return nullptr; }, weights, queue));
  }
  std::atomic<bool> stop0{false}, stop1{false};
  std::thread t0([&] { workers[0]->run(stop0); });
  std::thread t1([&] { workers[1]->run(stop1); });
  learner.publish_weights();
  ASSERT_TRUE(learner.update());
  ASSERT_TRUE(learner.update());
  stop1 = true;  // worker 1 leaves
  t1.join();
  const auto t_leave = std::chrono::steady_clock::now();
  while (!learner.done()) ASSERT_TRUE(learner.update());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_leave).count(), 20.0);
  stop0 = true;
  weights.close();
  queue.close();
  t0.join();

  const auto samples = stats.samples();
  ASSERT_EQ(samples.size(), 6u);
  EXPECT_EQ(samples.back().total_steps, 6u * 64);
  // After worker 1 left, every update was made of worker 0's batches alone.
  EXPECT_EQ(samples.back().timing("batches"), 2.0);
  EXPECT_GE(workers[0]->batches_sent(), 8u);
}

}  // namespace
}  // namespace hjarl::worker
