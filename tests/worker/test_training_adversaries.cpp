// `hjarl train` with RARL and RAP: N updates straight give the same checkpoint files (every network, optimiser and
// worker state), to the bit, as N/2 updates, a stop in the middle of an alternation phase, a resume and N/2 more;
// tiny end-to-end runs of both on the SIG game train both sides, log per-role stats and export the protagonist and
// the adversaries; the configuration's adversary keys are read and checked.
#include <atomic>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "hjarl/nn/serialisation.hpp"
#include "hjarl/worker/training.hpp"

namespace hjarl::worker {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hjarl_test_training_adv_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TrainConfig config_from(const std::string& yaml) { return read_train_config(config::load_string(yaml, "test.yaml")); }

// Pendulum against a learned disturbance torque: 2 workers x 2 envs x 64 steps, episodes straddle batches.
std::string pendulum_yaml(const fs::path& out, int total_updates, const std::string& algorithm = "rarl") {
  return "run: {name: t, seed: 3, workers: 2, checkpoint_every: 0, output_dir: \"" + out.string() +
         "\", total_steps: " + std::to_string(total_updates * 4 * 64) +
         "}\n"
         "algorithm: " + algorithm + "\n"
         "task: {name: pendulum}\n"
         "rollout: {num_envs: 4, num_steps: 64}\n"
         "policy: {actor_hidden: [16, 16], critic_hidden: [16, 16], normalize_observations: true, normalize_rewards: true}\n"
         "ppo: {learning_rate: 3.0e-3, num_minibatches: 4, update_epochs: 3, gamma: 0.9}\n"
         "adversary: {protagonist_updates: 2, adversary_updates: 2, actor_hidden: [8], learning_rate: 1.0e-3}\n";
}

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

TEST(TrainingAdversaries, RarlResumeReproducesTheUninterruptedRunBitForBit) {
  const fs::path straight = fresh_dir("straight"), split = fresh_dir("split");
  const auto a = train_in_process(config_from(pendulum_yaml(straight, 6)), std::nullopt, nullptr, nullptr);
  EXPECT_EQ(a.updates, 6);

  std::atomic<bool> stop{false};
  StopAt stop_at(3, stop);  // after update 3: the first of the second protagonist phase... stopped mid-schedule
  const auto b1 = train_in_process(config_from(pendulum_yaml(split, 6)), std::nullopt, &stop_at, &stop);
  EXPECT_EQ(b1.updates, 3);
  const auto b2 = train_in_process(config_from(pendulum_yaml(split, 6)), split / "checkpoints", nullptr, nullptr);
  EXPECT_EQ(b2.updates, 3);
  for (const char* file : {"parameters.hjnn", "adam_actor.hjnn", "adam_critic.hjnn", "adversary_0_parameters.hjnn",
                           "adversary_0_adam_actor.hjnn", "adversary_0_adam_critic.hjnn", "observation_normalizer.hjnn",
                           "reward_statistics.hjnn", "worker_0.state", "worker_1.state"}) {
    EXPECT_EQ(rl::read_file(b2.checkpoint / file), rl::read_file(a.checkpoint / file)) << file;
  }
  EXPECT_EQ(rl::read_file(b2.policy_dir / "adversaries" / "0" / "policy.hjnn"),
            rl::read_file(a.policy_dir / "adversaries" / "0" / "policy.hjnn"));
  EXPECT_EQ(b2.last_stats.losses, a.last_stats.losses);
  for (const auto& d : {straight, split}) fs::remove_all(d);
}

// The SIG game, defender policy against a learned attacker velocity; 1 worker x 2 envs x 256 steps, 6 updates
// alternating 1 and 1 (so both sides learn).
std::string sig_yaml(const fs::path& out, const std::string& algorithm, const std::string& adversary) {
  return "run: {name: s, seed: 2, workers: 1, checkpoint_every: 0, output_dir: \"" + out.string() +
         "\", total_steps: " + std::to_string(6 * 2 * 256) +
         "}\n"
         "algorithm: " + algorithm + "\n"
         "task: {name: reach_avoid_sig, env: {max_steps: 200, dt: 0.02}}\n"
         "rollout: {num_envs: 2, num_steps: 256}\n"
         "policy: {actor_hidden: [16, 16], critic_hidden: [16, 16]}\n"
         "ppo: {learning_rate: 1.0e-3, num_minibatches: 4, update_epochs: 2, anneal_lr: false}\n"
         "adversary: " + adversary + "\n"
         "evaluation: {episodes: 5}\n";
}

void check_smoke(const TrainResult& r, int adversaries) {
  EXPECT_EQ(r.updates, 6);
  std::ifstream log(r.stats_log);
  std::string line;
  int lines = 0;
  while (std::getline(log, line)) {
    const auto j = nlohmann::json::parse(line);
    const bool protagonist = j["losses"]["trained_protagonist"].get<double>() == 1.0;
    EXPECT_EQ(protagonist, lines % 2 == 0) << line;  // 1 and 1
    EXPECT_EQ(j["losses"].contains("policy_loss"), protagonist);
    for (int k = 0; k < adversaries; ++k) {
      const std::string role = "adversary/" + std::to_string(k) + "/";
      EXPECT_TRUE(j["losses"].contains(role + "episodes")) << line;
      if (!protagonist) {
        EXPECT_TRUE(j["losses"].contains(role + "samples")) << line;
      }
    }
    ++lines;
  }
  EXPECT_EQ(lines, 6);
  EXPECT_TRUE(fs::exists(r.policy_dir / "policy.hjnn"));
  for (int k = 0; k < adversaries; ++k) {
    const fs::path adir = r.policy_dir / "adversaries" / std::to_string(k);
    ASSERT_TRUE(fs::exists(adir / "policy.hjnn"));
    const auto model = nn::load_actor_critic<float>(rl::read_file(adir / "policy.hjnn"));
    EXPECT_EQ(model.act_dim(), 2);  // the attacker's velocity
    std::ifstream in(adir / "manifest.json");
    const auto manifest = nlohmann::json::parse(in);
    EXPECT_EQ(manifest["role"], "adversary/" + std::to_string(k));
    EXPECT_EQ(manifest["disturbance_names"], (std::vector<std::string>{"vx_A", "vy_A"}));
  }
  EXPECT_FALSE(fs::exists(r.policy_dir / "adversaries" / std::to_string(adversaries)));
  ASSERT_TRUE(r.evaluation.has_value());
  EXPECT_EQ(r.evaluation->episodes, 5);
}

TEST(TrainingAdversaries, TinyRarlAndRapRunsOnTheGameTrainBothSides) {
  const fs::path rarl = fresh_dir("rarl"), rap = fresh_dir("rap");
  const TrainConfig rc = config_from(sig_yaml(rarl, "rarl", "{protagonist_updates: 1, adversary_updates: 1}"));
  EXPECT_EQ(rc.task.disturbance.kind, sim::DisturbanceKind::external);  // the algorithm's default
  EXPECT_EQ(rc.learner.adversary.count, 1);
  EXPECT_EQ(rc.learner.adversary.network.act_dim, 2);
  EXPECT_EQ(rc.learner.adversary.network.actor_hidden, (std::vector<std::int64_t>{16, 16}));  // the protagonist's
  const TrainResult rr = train_in_process(rc, std::nullopt, nullptr, nullptr);
  check_smoke(rr, 1);
  // The run's evaluation played the exported protagonist against the exported adversary's mean action.
  {
    const auto protagonist = nn::load_actor_critic<float>(rl::read_file(rr.policy_dir / "policy.hjnn"));
    const auto adversary = nn::load_actor_critic<float>(rl::read_file(rr.policy_dir / "adversaries" / "0" / "policy.hjnn"));
    const auto none = [](const std::string&) -> std::shared_ptr<hj::ValueFunctionSource> { return nullptr; };
    const EvaluationResult against = evaluate_policy(rc.task, none, protagonist, nullptr, 10.0, 5, rc.evaluation.seed, {&adversary});
    EXPECT_EQ(against.return_mean, rr.evaluation->return_mean);
    const EvaluationResult standing = evaluate_policy(rc.task, none, protagonist, nullptr, 10.0, 5, rc.evaluation.seed);
    EXPECT_NE(standing.return_mean, rr.evaluation->return_mean);  // the adversary moved the attacker
  }

  const TrainConfig pc = config_from(sig_yaml(rap, "rap", "{count: 3, protagonist_updates: 1, adversary_updates: 1}"));
  EXPECT_EQ(pc.learner.adversary.count, 3);
  const TrainResult r = train_in_process(pc, std::nullopt, nullptr, nullptr);
  check_smoke(r, 3);
  // Every adversary got episodes over the run (uniform draw over 3).
  std::ifstream log(r.stats_log);
  std::string line;
  std::vector<double> episodes(3, 0.0);
  while (std::getline(log, line)) {
    const auto j = nlohmann::json::parse(line);
    for (int k = 0; k < 3; ++k) episodes[static_cast<std::size_t>(k)] += j["losses"]["adversary/" + std::to_string(k) + "/episodes"].get<double>();
  }
  for (double e : episodes) EXPECT_GT(e, 0.0);
  for (const auto& d : {rarl, rap}) fs::remove_all(d);
}

std::string config_error(const std::string& yaml) {
  try {
    config_from(yaml);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TrainingAdversaries, AdversaryKeysAreCheckedAndDefaulted) {
  const fs::path out = fresh_dir("keys");
  const TrainConfig rap = config_from(pendulum_yaml(out, 2, "rap"));
  EXPECT_EQ(rap.learner.adversary.count, 2);  // RAP's default population
  EXPECT_EQ(rap.learner.adversary.protagonist_updates, 2);
  EXPECT_FALSE(rap.learner.adversary.simultaneous);  // alternating unless asked
  std::string simultaneous = pendulum_yaml(out, 2, "rap");
  simultaneous.replace(simultaneous.find("adversary: {"), 12, "adversary: {simultaneous: true, ");
  EXPECT_TRUE(config_from(simultaneous).learner.adversary.simultaneous);
  EXPECT_EQ(rap.learner.adversary.network.actor_hidden, (std::vector<std::int64_t>{8}));
  EXPECT_EQ(rap.learner.adversary.network.critic_hidden, (std::vector<std::int64_t>{16, 16}));
  EXPECT_EQ(rap.learner.adversary.network.act_dim, 1);
  EXPECT_EQ(rap.learner.adversary.ppo.learning_rate, 1e-3);
  EXPECT_EQ(rap.learner.adversary.ppo.update_epochs, 3);  // the protagonist's PPO settings otherwise
  EXPECT_EQ(rap.learner.ppo.learning_rate, 3e-3);

  std::string yaml = pendulum_yaml(out, 2, "rarl");
  yaml.replace(yaml.find("adversary: {"), 12, "adversary: {count: 2, ");
  EXPECT_NE(config_error(yaml).find("count"), std::string::npos);
  yaml = pendulum_yaml(out, 2, "ppo");
  EXPECT_NE(config_error(yaml).find("adversary"), std::string::npos);
  yaml = pendulum_yaml(out, 2, "rarl");
  yaml.replace(yaml.find("task: {name: pendulum}"), 22, "task: {name: pendulum, disturbance: {kind: random}}");
  EXPECT_NE(config_error(yaml).find("kind"), std::string::npos);
  yaml = pendulum_yaml(out, 2, "rarl");
  yaml.replace(yaml.find("adversary_updates: 2"), 20, "adversary_updates: 0");
  EXPECT_NE(config_error(yaml).find("adversary_updates"), std::string::npos);
  // The repository's configs read.
  for (const char* file : {"configs/train/sig_rarl.yaml", "configs/train/sig_rap.yaml"}) {
    const fs::path path = fs::path(HJARL_SOURCE_DIR) / file;
    const TrainConfig c = read_train_config(config::load_file(path.string()));
    EXPECT_EQ(c.learner.adversary.protagonist_updates, 10) << file;
    EXPECT_EQ(c.learner.adversary.adversary_updates, 10) << file;
    EXPECT_EQ(c.learner.adversary.network.act_dim, 2) << file;
    EXPECT_EQ(c.learner.ppo.update_epochs, 15) << file;
    EXPECT_EQ(c.task.disturbance.kind, sim::DisturbanceKind::external) << file;
  }
}

}  // namespace
}  // namespace hjarl::worker
