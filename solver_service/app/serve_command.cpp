// hjarl-solver serve: the value-function service (catalog, batched queries, snapshots) until SIGINT/SIGTERM.
#include <csignal>
#include <filesystem>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/service/value_function_service.hpp"
#include "solver_commands.hpp"

namespace hjarl::solver_app {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void request_stop(int) { g_stop = 1; }

}  // namespace

void add_dds_options(CLI::App& cmd, DdsCliOptions& options) {
  cmd.add_option("--domain", options.domain, "DDS domain id (default: HJARL_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  cmd.add_option("--transport", options.transport, "automatic (shared memory on one host, UDP across), udp or shm")
      ->check(CLI::IsMember({"automatic", "auto", "udp", "shm"}));
  cmd.add_option("--profiles", options.profiles, "Fast DDS XML profiles file (deploy/profiles/*.xml)");
  cmd.add_option("--timeout", options.timeout_seconds, "Seconds to wait for the service and for each reply")
      ->check(CLI::PositiveNumber);
}

std::unique_ptr<dds::Participant> make_participant(const DdsCliOptions& options, const std::string& name) {
  dds::ParticipantOptions p;
  p.domain_id = options.domain;
  p.name = name;
  p.transport = dds::transport_from_string(options.transport);
  p.profiles_file = options.profiles;
  return std::make_unique<dds::Participant>(p);
}

void add_serve_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("serve", "Serve value functions over DDS: catalog, batched queries, snapshots");
  auto dir = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  auto dds_options = std::make_shared<DdsCliOptions>();
  auto chunk_kib = std::make_shared<int>(256);
  cmd->add_option("--chunk-kib", *chunk_kib, "Snapshot chunk size in KiB")->check(CLI::Range(1, 4096));
  cmd->add_option("--dir,-d", *dir, "Folder of value functions (served: every one in it)")->required();
  cmd->add_option("--config,-c", *config, "Solve this config's value functions into --dir first (reusing solved ones)");
  cmd->add_option("--set", *overrides, "Override a config key");
  add_dds_options(*cmd, *dds_options);
  cmd->callback([=] {
    guarded([&] {
      if (!config->empty()) {
        auto doc = config::load_file(*config);
        for (const auto& o : *overrides) doc.apply_override(o);
        const auto cfg = hj::read_solve_config(doc);
        std::filesystem::create_directories(*dir);
        for (const auto& spec : cfg.value_functions) {
          const auto outcome = hj::solve_or_reuse(spec, *dir, false, {},
                                                  [&](const std::string& why) { spdlog::warn("{}: {}", spec.name, why); });
          spdlog::info("{}: {} {}", spec.name, outcome.reused ? "reusing" : "solved into", outcome.file.string());
        }
      } else if (!overrides->empty()) {
        throw std::invalid_argument("serve: --set needs --config");
      }
      auto value_functions = service::load_value_functions(*dir);
      if (value_functions.empty())
        throw std::invalid_argument("serve: no value functions in " + *dir + " (give --config to solve some)");
      auto participant = make_participant(*dds_options, "solver");
      service::ValueFunctionService svc(*participant, std::move(value_functions),
                                       {.snapshot_chunk_bytes = static_cast<std::size_t>(*chunk_kib) << 10});
      dds::Writer<msg::Heartbeat> heartbeat_writer(*participant, dds::topics::kHeartbeat, dds::TopicKind::status);
      std::signal(SIGINT, request_stop);
      std::signal(SIGTERM, request_stop);
      // Scripts and tests wait for this line: the service is ready once it is printed.
      std::cout << nlohmann::json{{"serving", svc.names()},
                                  {"domain", participant->domain_id()},
                                  {"participant", participant->sender_id()}}
                       .dump()
                << std::endl;
      spdlog::info("serving {} value function(s) on domain {}; Ctrl-C stops", svc.names().size(),
                   participant->domain_id());
      msg::Heartbeat hb;
      hb.schema_version(msg::SCHEMA_VERSION);
      hb.sender_id(participant->sender_id());
      hb.role("solver");
      hb.state("ready");
      auto last_beat = dds::Clock::now() - std::chrono::seconds(1);
      auto last_report = dds::Clock::now();
      std::uint64_t reported_queries = 0;
      while (!g_stop) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        const auto now = dds::Clock::now();
        if (now - last_beat >= std::chrono::seconds(1)) {
          hb.sequence_number(hb.sequence_number() + 1);
          hb.unix_time_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::system_clock::now().time_since_epoch()).count());
          heartbeat_writer.write(hb);
          last_beat = now;
        }
        const auto& c = svc.counters();
        if (now - last_report >= std::chrono::seconds(10) && c.queries != reported_queries) {
          spdlog::info("{} queries ({} refused), {} states, {} snapshots", c.queries.load(), c.query_errors.load(),
                       c.states.load(), c.snapshots.load());
          reported_queries = c.queries;
          last_report = now;
        }
      }
      spdlog::info("stopping");
      hb.state("stopping");
      heartbeat_writer.write(hb);
      svc.stop();
    });
  });
}

}  // namespace hjarl::solver_app
