// hjarl-worker: rollout workers as a DDS participant of a multi-process training run. It reads the same
// experiment config as hjarl-learner, follows the weights on hjarl/weights/protagonist, runs its share of the
// environments and sends experience on hjarl/experience; start as many as you like, on as many machines.
//
//   hjarl-worker --config configs/train/sig_hjarl.yaml --index K [--set KEY=VALUE]
//                [--value-functions local|remote|auto] [--domain N] [--transport ...] [--profiles FILE.xml]
//   hjarl-worker --bench --config configs/train/sig_hjarl.yaml [--envs N] [--steps S]
// --index K takes environments K*E .. K*E+E-1 of the run (E = rollout.num_envs / run.workers), each with its
// own random stream from the run seed. Value functions come from local files (run.value_function_dir), or from
// the service (hjarl-solver serve): `remote` asks it for every query, `auto` downloads small grids.
// --bench measures this machine's sampling throughput with random weights and no network (JSON on stdout).
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/rl/dds_channels.hpp"
#include "hjarl/rl/learner.hpp"
#include "hjarl/service/value_function_client.hpp"
#include "hjarl/worker/rollout_worker.hpp"
#include "hjarl/worker/training.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

hjarl::worker::RolloutWorkerConfig worker_config(const hjarl::worker::TrainConfig& config, int index, int envs) {
  hjarl::worker::RolloutWorkerConfig wc;
  wc.worker_index = index;
  wc.num_envs = envs;
  wc.num_steps = static_cast<int>(config.learner.num_steps);
  wc.run_seed = config.learner.seed;
  wc.run_id = config.learner.run_id;
  wc.observation_clip = config.learner.observation_clip;
  wc.adversaries = config.learner.adversary.count;  // RARL / RAP: the adversary roles to follow
  // Across processes a batch can be lost with its worker: acting again with the old weights after a while
  // lets the others fill the learner's batch.
  wc.resend_after_seconds = config.resend_after_seconds > 0 ? config.resend_after_seconds : 5.0;
  return wc;
}

// Sampling throughput: the learner's initial (random) weights, published once in-process, and collect() timed.
int bench(const hjarl::worker::TrainConfig& config, int envs, int steps) {
  hjarl::rl::InProcessWeights weights;
  hjarl::rl::RecordingExperienceSink sink;
  hjarl::rl::InProcessExperienceQueue unused(1);
  hjarl::rl::RecordingStatsSink stats;
  auto lc = config.learner;
  lc.num_envs = envs;
  lc.checkpoint_dir.clear();
  hjarl::rl::Learner learner(lc, weights, unused, stats);
  learner.publish_weights();
  auto wc = worker_config(config, 0, envs);
  wc.num_steps = steps;
  hjarl::worker::RolloutWorker worker(wc, config.task,
                                      hjarl::worker::file_value_function_resolver(config.value_function_dir, config.solve_config),
                                      weights, sink);
  if (!worker.follow_weights(std::chrono::milliseconds(1000))) throw std::runtime_error("bench: no weights");
  hjarl::rl::ExperienceBatchData batch;
  worker.collect(batch);  // warm-up: buffers, caches
  const auto t0 = std::chrono::steady_clock::now();
  int batches = 0;
  do {
    worker.collect(batch);
    ++batches;
  } while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double total = static_cast<double>(batches) * envs * steps;
  std::cout << nlohmann::json{{"task", config.task.name}, {"algorithm", config.learner.algorithm}, {"envs", envs},
                              {"steps_per_batch", steps}, {"batches", batches}, {"seconds", seconds},
                              {"env_steps_per_second", total / seconds}}
                   .dump()
            << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl-worker"));
  CLI::App app{"hjarl-worker: rollout workers of a multi-process training run (DDS)"};
  std::string config_path, transport = "automatic", profiles, vf_mode = "local";
  std::vector<std::string> overrides;
  int domain = -1, index = 0, envs = 0, steps = 0;
  bool bench_mode = false;
  app.add_option("--config,-c", config_path, "Experiment YAML, the same the learner reads")->required();
  app.add_option("--set", overrides, "Override a config key");
  app.add_option("--index", index, "Which worker of the run this is (0 .. run.workers - 1)")->check(CLI::NonNegativeNumber);
  app.add_option("--value-functions", vf_mode, "local (files), remote (every query to the service) or auto")
      ->check(CLI::IsMember({"local", "remote", "auto"}));
  app.add_option("--domain", domain, "DDS domain id (default: HJARL_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  app.add_option("--transport", transport, "automatic, udp or shm")->check(CLI::IsMember({"automatic", "auto", "udp", "shm"}));
  app.add_option("--profiles", profiles, "Fast DDS XML profiles file (deploy/profiles/*.xml)");
  app.add_flag("--bench", bench_mode, "Measure local sampling throughput (no network) and exit");
  app.add_option("--envs", envs, "--bench: environments (default: the config's per-worker count)")->check(CLI::PositiveNumber);
  app.add_option("--steps", steps, "--bench: steps per environment per batch (default: rollout.num_steps)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    auto doc = hjarl::config::load_file(config_path);
    for (const auto& o : overrides) doc.apply_override(o);
    const auto config = hjarl::worker::read_train_config(doc);
    if (bench_mode)
      return bench(config, envs > 0 ? envs : config.envs_per_worker(), steps > 0 ? steps : static_cast<int>(config.learner.num_steps));
    if (index >= config.workers)
      throw std::invalid_argument("--index " + std::to_string(index) + ": the run has run.workers = " +
                                  std::to_string(config.workers) + " workers (0 .. " + std::to_string(config.workers - 1) + ")");

    hjarl::dds::ParticipantOptions po;
    po.domain_id = domain;
    po.name = "worker";
    po.transport = hjarl::dds::transport_from_string(transport);
    po.profiles_file = profiles;
    hjarl::dds::Participant participant(po);
    hjarl::rl::DdsWeightsSubscriber weights(participant, config.learner.run_id);
    hjarl::rl::DdsExperienceSink experience(participant);

    std::unique_ptr<hjarl::service::ValueFunctionClient> client;
    hjarl::sim::ValueFunctionResolver resolver;
    if (vf_mode == "local") {
      resolver = hjarl::worker::file_value_function_resolver(config.value_function_dir, config.solve_config);
    } else {
      hjarl::service::ClientOptions co;
      co.mode = hjarl::service::access_mode_from_string(vf_mode);
      client = std::make_unique<hjarl::service::ValueFunctionClient>(&participant, co);
      resolver = [&client](const std::string& name) -> std::shared_ptr<hjarl::hj::ValueFunctionSource> {
        spdlog::info("value function {}: from the service", name);
        return client->open(name);
      };
    }
    hjarl::worker::RolloutWorker worker(worker_config(config, index, config.envs_per_worker()), config.task, resolver,
                                        weights, experience);

    hjarl::dds::Writer<hjarl::msg::Heartbeat> heartbeat(participant, hjarl::dds::topics::kHeartbeat,
                                                        hjarl::dds::TopicKind::status);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    spdlog::info("worker {} of run {}: {} envs x {} steps per batch; waiting for the learner's weights on domain {}",
                 index, config.learner.run_id, config.envs_per_worker(), config.learner.num_steps, participant.domain_id());
    std::atomic<bool> stop{false};
    std::exception_ptr failure;
    std::thread loop([&] {
      try {
        worker.run(stop);
      } catch (...) {
        failure = std::current_exception();
        g_stop = true;
      }
    });
    hjarl::msg::Heartbeat hb;
    hb.schema_version(hjarl::msg::SCHEMA_VERSION);
    hb.sender_id(participant.sender_id());
    hb.role("worker");
    while (!g_stop) {
      hb.sequence_number(hb.sequence_number() + 1);
      hb.state(worker.policy_version() < 0 ? "starting" : "busy");
      hb.unix_time_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch()).count());
      heartbeat.write(hb);
      for (int i = 0; i < 10 && !g_stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    stop = true;
    loop.join();
    if (failure) std::rethrow_exception(failure);
    spdlog::info("worker {}: {} batches sent, last policy version {}", index, worker.batches_sent(), worker.policy_version());
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
