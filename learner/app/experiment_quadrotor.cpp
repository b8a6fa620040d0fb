#include "experiment_quadrotor.hpp"

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "experiment_runs.hpp"
#include "hjarl/common/config.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/eval/episodes.hpp"
#include "hjarl/eval/experiment_quadrotor.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/hj/solve_config.hpp"

namespace hjarl::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Solves (or reuses) every value function of the solver config into `dir`, with a progress line every 10 s.
json solve_value_functions(const QuadrotorOptions& o) {
  auto doc = config::load_file(o.solve_config);
  const auto config = hj::read_solve_config(doc);
  json solved = json::array();
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < config.value_functions.size(); ++k) {
    const auto& spec = config.value_functions[k];
    auto last = std::chrono::steady_clock::now();
    const auto outcome = hj::solve_or_reuse(
        spec, o.value_functions, false,
        [&](const hj::SolveProgress& p) {
          if (seconds_since(last) < 10.0) return;
          last = std::chrono::steady_clock::now();
          std::fprintf(stderr, "quadrotor: solving %s (%zu of %zu): t = %.2f / %.2f s, %.0f s so far\n",
                       spec.name.c_str(), k + 1, config.value_functions.size(), p.time, p.horizon, seconds_since(t0));
        },
        [](const std::string& notice) { std::fprintf(stderr, "quadrotor: %s\n", notice.c_str()); });
    solved.push_back({{"name", spec.name}, {"reused", outcome.reused}, {"seconds", outcome.info.seconds}});
  }
  std::fprintf(stderr, "quadrotor: %zu value functions ready in %s (%.0f s)\n", config.value_functions.size(),
               o.value_functions.c_str(), seconds_since(t0));
  return solved;
}

// One value-function source per name for the whole evaluation (single-threaded): the 21 quadrotor tables are
// 0.3 GB each and take a second each to build.
sim::ValueFunctionResolver memoised(sim::ValueFunctionResolver inner) {
  auto cache = std::make_shared<std::map<std::string, std::shared_ptr<hj::ValueFunctionSource>>>();
  return [inner = std::move(inner), cache](const std::string& name) {
    auto& slot = (*cache)[name];
    if (!slot) slot = inner(name);
    return slot;
  };
}

// The evaluation task: the HJARL config's task (its HJ value function and levels define "random HJ") for every
// method, so all are flown in the same environment.
sim::TaskConfig evaluation_task(const QuadrotorOptions& o) {
  const fs::path path = fs::path(o.configs) / "quadrotor_hjarl.yaml";
  if (!fs::exists(path))
    throw std::runtime_error("the evaluation task is " + path.string() + "'s task (its HJ levels define random HJ): missing");
  auto doc = config::load_file(path);
  doc.set("run.value_function_dir", "\"" + o.value_functions + "\"");
  const auto config = worker::read_train_config(doc);
  if (config.task.name != "quadrotor") throw std::runtime_error(path.string() + ": task is not quadrotor");
  return config.task;
}

}  // namespace

int run_quadrotor_experiment(const QuadrotorOptions& o, const std::string& command, const std::atomic<bool>* stop) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out = o.out;
  fs::create_directories(out / "episodes");
  json e = experiment_record("quadrotor", command, o.steps, o.seed, o.value_functions, o.configs);
  e["solve_config"] = o.solve_config;
  e["episodes"] = o.episodes;
  e["eval_seeds"] = o.eval_seeds;
  e["first_eval_seed"] = o.first_eval_seed;
  e["disturbances"] = json::array();
  for (const char* d : eval::kQuadrotorDisturbances) e["disturbances"].push_back(d);

  const sim::TaskConfig task = evaluation_task(o);
  e["value_function_solves"] = solve_value_functions(o);
  if (stop && *stop) return 130;

  std::vector<json> methods;
  for (const std::string& name : split(o.methods)) {
    MethodRun run{"quadrotor", name, fs::path(o.configs) / ("quadrotor_" + name + ".yaml"), out / "train" / name,
                  "quadrotor", o.steps, o.seed, o.value_functions, o.workers};
    auto trained = train_or_reuse(run, stop);
    if (trained.stopped) return 130;
    methods.push_back(std::move(trained.record));
  }

  // Evaluation: every available method under every disturbance, reusing finished evaluations of the same policy.
  const auto resolver = memoised(eval::directory_resolver(o.value_functions));
  const std::string task_sha = sha256_hex(json(e["disturbances"]).dump() + std::to_string(o.episodes) + "x" +
                                          std::to_string(o.eval_seeds) + "@" + std::to_string(o.first_eval_seed));
  for (auto& m : methods) {
    if (!m.value("available", false)) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path policy_dir = fs::path(m["run_dir"].get<std::string>()) / "policy";
    const json manifest = read_json_file(policy_dir / "manifest.json");
    const std::string policy_sha = manifest.is_object() ? manifest.value("parameters_sha256", std::string()) : "";
    auto policy = eval::ExportedPolicy::load(policy_dir);
    m["results"] = json::object();
    for (const char* d : eval::kQuadrotorDisturbances) {
      const std::string name = m["name"].get<std::string>();
      const fs::path file = out / "episodes" / (name + "_" + d + ".json");
      const sim::TaskConfig flown = eval::with_evaluation_disturbance(task, d);
      const json stamp = {{"policy_sha256", policy_sha}, {"protocol_sha256", task_sha}, {"config_sha256", m["config_sha256"]},
                          {"value_functions", value_function_fingerprint(flown, o.value_functions)}};
      json result = read_json_file(file);
      if (!(result.is_object() && result.value("stamp", json()) == stamp && !policy_sha.empty())) {
        std::fprintf(stderr, "quadrotor: evaluating %s under %s (%d episodes x %d seeds)\n", name.c_str(), d,
                     o.episodes, o.eval_seeds);
        eval::EpisodesConfig ec;
        ec.episodes = o.episodes;
        ec.seeds = o.eval_seeds;
        ec.first_seed = o.first_eval_seed;
        const auto r = eval::run_episodes(flown, resolver, policy, ec, d);
        result = eval::to_json(r);
        result["stamp"] = stamp;
        write_text(file, result.dump(2) + "\n");
        if (stop && *stop) return 130;
      }
      json cell = {{"length_mean", result["length"]["mean"]}, {"length_std", result["length"]["std"]},
                   {"episodes", result["length"]["n"]}, {"return_mean", result["return"]["mean"]},
                   {"outcomes", result.value("outcomes", json::object())},
                   {"file", file.lexically_relative(out).string()}};
      cell["length_per_seed"] = json::array();
      for (const auto& ps : result.value("per_seed", json::array())) cell["length_per_seed"].push_back(ps["length"]["mean"]);
      m["results"][d] = cell;
    }
    m["eval_seconds"] = seconds_since(t0);
  }
  e["methods"] = methods;

  std::vector<eval::LearningCurve> curves;
  for (const auto& m : methods) {
    if (!m.value("available", false)) continue;
    try {
      curves.push_back(eval::read_learning_curve(fs::path(m["run_dir"].get<std::string>()) / "stats.jsonl",
                                                 m["label"].get<std::string>()));
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "quadrotor: no learning curve for %s: %s\n", m["name"].get<std::string>().c_str(), ex.what());
    }
  }
  if (!curves.empty()) {
    const std::string title = "Quadrotor training episodes (" + std::to_string(o.steps) + " steps, seed " +
                              std::to_string(o.seed) + ")";
    eval::write_learning_curves_png(curves, title, out / "learning_curves.png");
    e["figures"]["learning_curves"] = "learning_curves.png";
  }
  e["acceptance"] = eval::quadrotor_acceptance(e);
  e["wall_seconds"] = seconds_since(t_start);
  write_text(out / "experiment.json", e.dump(2) + "\n");
  const std::string report = eval::render_quadrotor_report(e);
  write_text(out / "REPORT.md", report);
  std::printf("%s", report.c_str());
  std::fprintf(stderr, "quadrotor: %s/REPORT.md, experiment.json, learning_curves.png (%.1f s)\n", out.c_str(),
               e["wall_seconds"].get<double>());
  return 0;
}

CLI::App* add_quadrotor_command(CLI::App& experiment, QuadrotorOptions& o) {
  CLI::App* c = experiment.add_subcommand(
      "quadrotor", "Quadrotor: solve the 21 HJ levels, train the methods, fly them under random-HJ, random and "
                   "constant disturbances, REPORT.md beside the paper's table and learning curves");
  c->add_option("--steps", o.steps, "environment steps per method")->capture_default_str();
  c->add_option("--methods", o.methods, "comma-separated: hjarl, ppo, rarl, rap (configs/train/quadrotor_<method>.yaml)")
      ->capture_default_str();
  c->add_option("--seed", o.seed, "run seed of every method")->capture_default_str();
  c->add_option("--out", o.out, "experiment folder (train/, episodes/, figures, REPORT.md, experiment.json)")
      ->capture_default_str();
  c->add_option("--configs", o.configs, "folder of the training configs quadrotor_<method>.yaml")->capture_default_str();
  c->add_option("--value-functions", o.value_functions, "folder of the quadrotor levels (solved when missing)")
      ->capture_default_str();
  c->add_option("--solve-config", o.solve_config, "solver config of the levels")->capture_default_str();
  c->add_option("--episodes", o.episodes, "episodes per evaluation seed")->capture_default_str()->check(CLI::Range(1, 10000));
  c->add_option("--eval-seeds", o.eval_seeds, "evaluation seeds")->capture_default_str()->check(CLI::Range(1, 1000));
  c->add_option("--first-eval-seed", o.first_eval_seed, "the first evaluation seed")->capture_default_str();
  c->add_option("--workers", o.workers, "rollout worker threads (default: the config's)");
  return c;
}

std::string quadrotor_command_line(const QuadrotorOptions& o) {
  std::string c = "hjarl experiment quadrotor --steps " + std::to_string(o.steps) + " --methods " + o.methods +
                  " --seed " + std::to_string(o.seed) + " --out " + o.out;
  const QuadrotorOptions d;
  if (o.episodes != d.episodes) c += " --episodes " + std::to_string(o.episodes);
  if (o.eval_seeds != d.eval_seeds) c += " --eval-seeds " + std::to_string(o.eval_seeds);
  if (o.value_functions != d.value_functions) c += " --value-functions " + o.value_functions;
  if (o.solve_config != d.solve_config) c += " --solve-config " + o.solve_config;
  return c;
}

}  // namespace hjarl::app
