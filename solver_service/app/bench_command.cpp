// hjarl-solver bench: the solver and interpolation on the shipped problems, figures as JSON lines.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/interpolation.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/dds/request_reply.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/service/value_function_client.hpp"
#include "hjarl/service/value_function_service.hpp"
#include "solver_commands.hpp"

namespace hjarl::solver_app {

namespace {

struct RemoteBenchOptions {
  std::string name;
  std::vector<int> batches{1, 64, 1024};
  double seconds = 2.0;  // per batch size and measurement
  int in_flight = 4;     // requests in flight for the throughput figure
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

// Round trips through the client (what a worker pays per query) and pipelined throughput (several requests
// in flight on one requester), for each batch size. The service is whatever `hjarl-solver serve` runs.
void bench_remote(const RemoteBenchOptions& o, const DdsCliOptions& dds_options) {
  auto participant = make_participant(dds_options, "hjarl-bench");
  service::ClientOptions client_options;
  client_options.mode = service::AccessMode::remote;
  client_options.timeout = std::chrono::milliseconds(static_cast<int>(dds_options.timeout_seconds * 1000));
  service::ValueFunctionClient client(participant.get(), client_options);
  auto remote = client.open(o.name);
  const auto& grid = remote->grid();
  const int nd = grid.ndim();
  std::mt19937_64 rng(1);
  for (int batch : o.batches) {
    if (batch < 1 || batch > hj::kMaxQueryBatch) throw std::invalid_argument("--batches: " + std::to_string(batch) + " is not a batch size from 1 to " + std::to_string(hj::kMaxQueryBatch));
    std::vector<double> states(static_cast<std::size_t>(batch) * nd);
    for (int i = 0; i < batch; ++i)
      for (int d = 0; d < nd; ++d)
        states[i * nd + d] = std::uniform_real_distribution<double>(grid.lo(d), grid.hi(d))(rng);
    hj::ValueQueryResult result;
    for (int i = 0; i < 20; ++i) remote->query(states, {}, result);  // warm-up: discovery, allocations
    std::vector<double> round_trips_us;
    const auto until = dds::Clock::now() + std::chrono::duration_cast<dds::Clock::duration>(std::chrono::duration<double>(o.seconds));
    while (dds::Clock::now() < until) {
      const auto t0 = dds::Clock::now();
      remote->query(states, {}, result);
      round_trips_us.push_back(std::chrono::duration<double, std::micro>(dds::Clock::now() - t0).count());
    }
    // Throughput: keep `in_flight` requests outstanding on a raw requester.
    dds::Requester<msg::ValueQueryRequest, msg::ValueQueryReply> requester(*participant, dds::topics::kValueQueryService);
    if (!requester.wait_for_service(std::chrono::seconds(5))) throw std::runtime_error("bench: the service vanished");
    msg::ValueQueryRequest request;
    request.schema_version(msg::SCHEMA_VERSION);
    request.sender_id(participant->sender_id());
    request.name(o.name);
    request.state_dim(static_cast<std::uint32_t>(nd));
    request.states(states);
    msg::ValueQueryReply reply;
    std::vector<dds::SampleIdentity> pending;
    std::uint64_t answered = 0;
    const auto t0 = dds::Clock::now();
    const auto stop_at = t0 + std::chrono::duration_cast<dds::Clock::duration>(std::chrono::duration<double>(o.seconds));
    while (static_cast<int>(pending.size()) < o.in_flight)
      if (const auto id = requester.send(request)) pending.push_back(*id);
    while (!pending.empty()) {
      const int k = requester.receive_any(pending, reply, std::chrono::seconds(5));
      if (k < 0) throw std::runtime_error("bench: a reply did not come back within 5 s");
      if (reply.status() != service::kOk) throw std::runtime_error("bench: " + reply.error());
      pending.erase(pending.begin() + k);
      ++answered;
      if (dds::Clock::now() < stop_at)
        if (const auto id = requester.send(request)) pending.push_back(*id);
    }
    const double elapsed = std::chrono::duration<double>(dds::Clock::now() - t0).count();
    nlohmann::json line{{"name", o.name},
                        {"transport", dds_options.transport},
                        {"batch", batch},
                        {"round_trips", round_trips_us.size()},
                        {"p50_us", percentile(round_trips_us, 0.5)},
                        {"p99_us", percentile(round_trips_us, 0.99)},
                        {"states_per_s_sequential", batch * 1e6 / percentile(round_trips_us, 0.5)},
                        {"states_per_s_pipelined", static_cast<double>(answered) * batch / elapsed},
                        {"in_flight", o.in_flight}};
    std::cout << line.dump() << std::endl;
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "Time the solves of a config and value+gradient queries (JSON lines)");
  auto config = std::make_shared<std::string>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  auto queries = std::make_shared<int>(2000000);
  auto remote = std::make_shared<RemoteBenchOptions>();
  auto dds_options = std::make_shared<DdsCliOptions>();
  cmd->add_option("--config,-c", *config, "YAML config whose value functions are solved and timed");
  cmd->add_option("--set", *overrides, "Override a config key");
  cmd->add_option("--queries", *queries, "Interpolation queries per value function (0: skip)");
  cmd->add_option("--remote", remote->name, "Time round trips to the service (hjarl-solver serve) for this value function");
  cmd->add_option("--batches", remote->batches, "Batch sizes for --remote")->delimiter(',');
  cmd->add_option("--seconds", remote->seconds, "Seconds per batch size and measurement (--remote)")->check(CLI::PositiveNumber);
  cmd->add_option("--in-flight", remote->in_flight, "Requests in flight for the throughput figure (--remote)")
      ->check(CLI::Range(1, 64));
  add_dds_options(*cmd, *dds_options);
  cmd->callback([=] {
    try {
      if (remote->name.empty() == config->empty())
        throw std::invalid_argument("bench: give exactly one of --config (solver) and --remote NAME (service)");
      if (!remote->name.empty()) {
        bench_remote(*remote, *dds_options);
        return;
      }
      auto doc = config::load_file(*config);
      for (const auto& o : *overrides) doc.apply_override(o);
      const auto cfg = hj::read_solve_config(doc);
      double total = 0;
      for (const auto& spec : cfg.value_functions) {
        const auto vf = hj::solve_value_function(spec);
        total += vf.info.seconds;
        nlohmann::json line{{"name", spec.name},
                            {"grid", spec.grid.shape()},
                            {"scheme", hj::to_json(spec.solver)},
                            {"threads", omp_get_max_threads()},
                            {"seconds", vf.info.seconds},
                            {"steps", vf.info.steps},
                            {"node_updates_per_s", hj::node_updates_per_second(spec.grid, vf.info)}};
        if (*queries > 0) {
          const hj::ValueInterpolator interp(vf.grid, vf.values);
          const int nd = vf.grid.ndim();
          std::mt19937_64 rng(1);
          std::vector<double> states(static_cast<std::size_t>(*queries) * nd);
          for (int i = 0; i < *queries; ++i)
            for (int d = 0; d < nd; ++d)
              states[i * nd + d] = std::uniform_real_distribution<double>(vf.grid.lo(d), vf.grid.hi(d))(rng);
          float sink = 0;
          const auto t0 = std::chrono::steady_clock::now();
          for (int i = 0; i < *queries; ++i) {
            const auto r = interp.evaluate(&states[i * nd]);
            sink += r.value + r.gradient[0];
          }
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          line["query_ns_random_state"] = s / *queries * 1e9;
          line["query_checksum"] = sink;
          std::vector<float> value(*queries), gradient(static_cast<std::size_t>(*queries) * nd);
          const auto t1 = std::chrono::steady_clock::now();
          interp.evaluate_batch(states.data(), *queries, value.data(), gradient.data(), nullptr,
                                hj::StateLocality::scattered);
          const double sb = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
          line["query_ns_random_state_scattered_batch"] = sb / *queries * 1e9;
        }
        std::cout << line.dump() << std::endl;
      }
      std::cout << nlohmann::json{{"total_solve_seconds", total}}.dump() << std::endl;
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      std::exit(1);
    }
  });
}

}  // namespace hjarl::solver_app
