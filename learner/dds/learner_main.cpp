// hjarl-learner: the learner as its own DDS participant, for training across processes and machines. Workers
// (hjarl-worker, any number, joining and leaving at any time) get the weights on hjarl/weights/<role> and send
// experience on hjarl/experience; hjarl-monitor shows hjarl/learner/stats. Same config file as `hjarl train`.
//
//   hjarl-learner --config configs/train/sig_hjarl.yaml [--set KEY=VALUE] [--resume DIR] [--out DIR]
//                 [--domain N] [--transport automatic|udp|shm] [--profiles FILE.xml]
// SIGINT/SIGTERM stop it after a checkpoint; the policy is exported at the end either way.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/logs/run_logs.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/rl/dds_channels.hpp"
#include "hjarl/rl/learner.hpp"
#include "hjarl/worker/training.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

// One progress line per update on stderr.
class ProgressLog final : public hjarl::rl::StatsSink {
 public:
  void publish(const hjarl::rl::LearnerStatsData& s) override {
    spdlog::info("update {}  steps {}/{}  {:.0f} steps/s  return {:.2f}  workers {}  stale steps {}", s.update,
                 s.total_steps, s.target_steps, s.steps_per_second, s.episode_return_mean, s.workers_alive,
                 s.stale_steps_dropped);
  }
};

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl-learner"));
  CLI::App app{"hjarl-learner: the learner of a multi-process training run (DDS)"};
  std::string config_path, resume, out, transport = "automatic", profiles;
  std::vector<std::string> overrides;
  int domain = -1;
  app.add_option("--config,-c", config_path, "Experiment YAML (configs/train/*.yaml), the same the workers read")->required();
  app.add_option("--set", overrides, "Override a config key, e.g. --set ppo.learning_rate=1e-4");
  app.add_option("--resume", resume, "Continue from a checkpoint folder or a run's checkpoints/ directory");
  app.add_option("--out,-o", out, "Output folder (run.output_dir)");
  app.add_option("--domain", domain, "DDS domain id (default: HJARL_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  app.add_option("--transport", transport, "automatic, udp or shm")->check(CLI::IsMember({"automatic", "auto", "udp", "shm"}));
  app.add_option("--profiles", profiles, "Fast DDS XML profiles file (deploy/profiles/*.xml)");
  CLI11_PARSE(app, argc, argv);
  try {
    auto doc = hjarl::config::load_file(config_path);
    if (!out.empty()) doc.set("run.output_dir", "\"" + out + "\"");
    for (const auto& o : overrides) doc.apply_override(o);
    const auto config = hjarl::worker::read_train_config(doc);
    std::filesystem::create_directories(config.output_dir);
    auto lc = config.learner;
    lc.checkpoint_dir = config.output_dir / "checkpoints";

    hjarl::dds::ParticipantOptions po;
    po.domain_id = domain;
    po.name = "learner";
    po.transport = hjarl::dds::transport_from_string(transport);
    po.profiles_file = profiles;
    hjarl::dds::Participant participant(po);
    lc.sender_id = participant.sender_id();
    hjarl::rl::DdsWeightsPublisher weights(participant);
    hjarl::rl::DdsExperienceSource experience(participant, lc.run_id);
    hjarl::rl::DdsStatsSink dds_stats(participant);
    hjarl::worker::JsonLinesStatsSink log(config.output_dir / "stats.jsonl", !resume.empty());
    ProgressLog progress;
    hjarl::logs::CsvStatsSink csv(config.output_dir / "stats.csv", !resume.empty());
    hjarl::logs::TensorBoardStatsSink tensorboard(config.output_dir / "tensorboard");
    hjarl::rl::FanOutStatsSink stats({&dds_stats, &log, &progress, &csv, &tensorboard});

    hjarl::rl::Learner learner(lc, weights, experience, stats);
    if (!resume.empty()) learner.resume(resume);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    spdlog::info("run {} ({} on {}): {} updates of {} envs x {} steps; waiting for workers on domain {}", lc.run_id,
                 lc.algorithm, config.task.name, lc.num_updates(), lc.num_envs, lc.num_steps, participant.domain_id());
    const auto updates = learner.run([] { return g_stop.load(); });
    const auto policy_dir = config.output_dir / "policy";
    hjarl::worker::export_policy(policy_dir, config, learner);
    std::printf("updates:    %lld in this process (%lld in all)\n", static_cast<long long>(updates),
                static_cast<long long>(learner.updates()));
    std::printf("checkpoints: %s\n", lc.checkpoint_dir.string().c_str());
    std::printf("stats log:  %s (and stats.csv, %s)\n", (config.output_dir / "stats.jsonl").string().c_str(),
                tensorboard.path().string().c_str());
    std::printf("policy:     %s\n", policy_dir.string().c_str());
    return g_stop ? 130 : 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
