// hjarl-solver bench: the solver and interpolation on the shipped problems, figures as JSON lines.
#include <chrono>
#include <iostream>
#include <random>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/interpolation.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "solver_commands.hpp"

namespace hjarl::solver_app {

void add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "Time the solves of a config and value+gradient queries (JSON lines)");
  auto config = std::make_shared<std::string>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  auto queries = std::make_shared<int>(2000000);
  cmd->add_option("--config,-c", *config, "YAML config whose value functions are solved and timed")->required();
  cmd->add_option("--set", *overrides, "Override a config key");
  cmd->add_option("--queries", *queries, "Interpolation queries per value function (0: skip)");
  cmd->callback([=] {
    try {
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
