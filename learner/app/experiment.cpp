// hjarl experiment reach-avoid-sig: the paper's SIG game figures and table (issue 6). For each method: train
// (configs/train/sig_<method>.yaml, the same budget and seed for all; a finished run with the same effective config,
// budget and seed is reused, so the experiment is resumable), evaluate at the paper's three defender positions
// against the HJ attacker (capture maps and critic maps; the optimal HJ defender as the reference row), tile the
// maps into grid figures and write REPORT.md and experiment.json. A method whose config is missing or cannot be
// read is listed as not available. Progress on stderr.
//
// hjarl experiment reach-avoid-dubins: the TurtleBot3 game's 7-game protocol (REFERENCE.md 2). For each method:
// train (configs/train/dubins_<method>.yaml, resumable as above), then play the protocol's starts
// (configs/bridge/seven_games.csv) against the HJ attacker in-process in the simulator and, with --robots sim,
// through hjarl-bridge against hjarl-tb3-sim processes over DDS (robot_bridge/scripts/seven_games.sh, real time;
// finished games with the same policy, starts and value function are reused); the starts are checked against the
// 6D 1v1 reach-avoid value (solved on a coarse grid into <out>/value_functions, reused); the optimal HJ defender
// of that value and the bridge's pursuit defender are reference rows. Writes REPORT.md, experiment.json, the games
// (games/) and the trajectory figure.
#include "experiment.hpp"
#include "experiment_quadrotor.hpp"
#include "experiment_runs.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/common/config.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/eval/episodes.hpp"
#include "hjarl/eval/experiment_dubins.hpp"
#include "hjarl/eval/experiment_sig.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/sim/game_attackers.hpp"
#include "hjarl/sim/random.hpp"
#include "hjarl/worker/rollout_worker.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/worker/training.hpp"
#include "progress.hpp"

namespace hjarl::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct SigOptions {
  std::int64_t steps = 10'000'000;
  std::string methods = "hjarl,ppo,rarl,rap";
  std::uint64_t seed = 1;
  std::string out = "results/reach-avoid-sig";
  std::string configs = "configs/train";
  std::string value_functions = "results/value_functions";
  int lattice_points = 39;
  int workers = 0;  // 0: the config's
};

int run_reach_avoid_sig(const SigOptions& o, const std::string& command, const std::atomic<bool>* stop) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out = o.out;
  fs::create_directories(out / "maps");
  json e = experiment_record("reach-avoid-sig", command, o.steps, o.seed, o.value_functions, o.configs);
  e["lattice_points"] = o.lattice_points;
  e["defender_positions"] = json::array();
  for (const auto& p : eval::kPaperDefenderPositions) e["defender_positions"].push_back({p[0], p[1]});
  e["methods"] = json::array();

  if (!fs::is_directory(o.value_functions)) {
    throw std::runtime_error("--value-functions " + o.value_functions +
                             " is not a directory (solve with `hjarl-solver solve -c configs/sig_game.yaml`)");
  }
  eval::SigEvaluationSetup setup;
  setup.resolver = eval::directory_resolver(o.value_functions);
  setup.lattice_points = o.lattice_points;
  bool have_env = false;

  const auto evaluate = [&](json& m, eval::Defender& defender, eval::ExportedPolicy* policy) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string name = m["name"];
    eval::CriticFunction critic;
    if (policy) critic = [policy](std::span<const float> obs) { return policy->value(obs); };
    m["positions"] = json::array();
    for (const auto& p : eval::kPaperDefenderPositions) {
      const std::string tag = eval::position_tag(p);
      std::fprintf(stderr, "reach-avoid-sig: evaluating %s at defender %s\n", name.c_str(), eval::position_label(p).c_str());
      m["positions"].push_back(eval::evaluate_sig_position(defender, policy ? &critic : nullptr,
                                                           policy ? policy->name() : std::string(), setup, p,
                                                           out / "maps" / ("capture_" + name + "_" + tag),
                                                           out / "maps" / ("critic_" + name + "_" + tag), out));
    }
    m["eval_seconds"] = seconds_since(t0);
  };

  std::vector<json> learned;
  for (const std::string& name : split(o.methods)) {
    MethodRun run{"reach-avoid-sig", name, fs::path(o.configs) / ("sig_" + name + ".yaml"), out / "train" / name,
                  "reach_avoid_sig", o.steps, o.seed, o.value_functions, o.workers};
    auto trained = train_or_reuse(run, stop);
    if (trained.stopped) return 130;
    if (trained.config && !have_env) {
      setup.env = std::get<sim::ReachAvoidSigConfig>(trained.config->task.env);
      if (trained.config->task.disturbance.kind == sim::DisturbanceKind::hj_attacker) {
        setup.vf_1v1 = trained.config->task.disturbance.value_function_1v1;
        setup.vf_1v0 = trained.config->task.disturbance.value_function_1v0;
      }
      have_env = true;
    }
    learned.push_back(std::move(trained.record));
  }

  // The reference row first, then the methods in the order asked for.
  json ref = {{"name", "hj_defender"}, {"label", "optimal HJ defender"}, {"reference", true}, {"available", true}};
  {
    auto vf = setup.resolver(setup.vf_1v1);
    eval::HjDefender hj(*vf);
    evaluate(ref, hj, nullptr);
  }
  e["methods"].push_back(ref);
  for (auto& m : learned) {
    if (m["available"].get<bool>()) {
      auto policy = eval::ExportedPolicy::load(fs::path(m["run_dir"].get<std::string>()) / "policy");
      evaluate(m, policy, &policy);
    }
    e["methods"].push_back(m);
  }

  // Figures: capture maps (reference + every method asked for), critic maps (the methods asked for).
  std::vector<std::string> columns;
  for (const auto& p : eval::kPaperDefenderPositions) columns.push_back("defender " + eval::position_label(p));
  std::vector<std::string> capture_rows, critic_rows;
  std::vector<std::vector<fs::path>> capture_cells, critic_cells;
  for (const auto& m : e["methods"]) {
    std::vector<fs::path> cap, cri;
    for (std::size_t k = 0; k < eval::kPaperDefenderPositions.size(); ++k) {
      const json c = m.contains("positions") ? m["positions"][k] : json::object();
      cap.push_back(c.contains("capture_png") ? out / c["capture_png"].get<std::string>() : fs::path());
      cri.push_back(c.contains("critic_png") ? out / c["critic_png"].get<std::string>() : fs::path());
    }
    const std::string label = m["label"].get<std::string>() + (m["available"].get<bool>() ? "" : " (not available)");
    capture_rows.push_back(label);
    capture_cells.push_back(cap);
    if (!m["reference"].get<bool>()) {
      critic_rows.push_back(label);
      critic_cells.push_back(cri);
    }
  }
  const std::string budget = std::to_string(o.steps) + " steps, seed " + std::to_string(o.seed);
  eval::write_grid_png(eval::compose_grid("Capture maps against the HJ attacker (" + budget + ")", capture_rows, columns,
                                          capture_cells),
                       out / "capture_maps.png");
  if (!critic_rows.empty()) {
    eval::write_grid_png(eval::compose_grid("Critic maps with the HJ zero level (" + budget + ")", critic_rows, columns,
                                            critic_cells),
                         out / "critic_maps.png");
    e["figures"]["critic_grid"] = "critic_maps.png";
  }
  e["figures"]["capture_grid"] = "capture_maps.png";
  e["acceptance"] = eval::sig_acceptance(e);
  e["wall_seconds"] = seconds_since(t_start);
  write_text(out / "experiment.json", e.dump(2) + "\n");
  const std::string report = eval::render_sig_report(e);
  write_text(out / "REPORT.md", report);
  std::printf("%s", report.c_str());
  std::fprintf(stderr, "reach-avoid-sig: %s/REPORT.md, experiment.json, capture_maps.png, critic_maps.png (%.1f s)\n",
               out.c_str(), e["wall_seconds"].get<double>());
  return 0;
}

// ---- reach-avoid-dubins ----

struct DubinsOptions {
  std::int64_t steps = 20'000'000;
  std::string methods = "hjarl,ppo,rarl,rap";
  std::uint64_t seed = 1;
  std::string out = "results/reach-avoid-dubins";
  std::string configs = "configs/train";
  std::string value_functions = "results/value_functions";
  std::string solve_config = "configs/dubins_game.yaml";
  std::string starts = "configs/bridge/seven_games.csv";
  std::string robots = "inprocess";  // inprocess | sim
  int check_points = 16;             // 1v1 grid nodes per axis; 0: no check
  int random_starts = 200;           // episodes from random starts against the HJ attacker per row; 0: none
  std::string bin_dir;               // hjarl-bridge / hjarl-tb3-sim; default: this executable's folder
  std::string bridge_script = "robot_bridge/scripts/seven_games.sh";
  int domain = 77;
  int workers = 0;
  std::string references = "hj_defender,pursuit";
  std::string train_dir;         // the methods' runs; default <out>/train (another experiment's: shared, reused)
  std::string sim_flags;         // hjarl-tb3-sim flags (noise, latency) for --robots sim
  int boundary_games = 7;        // --starts near-boundary: how many
  double boundary_margin = 0.05;  // ... with 0 < V_1v1 <= margin
};

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string csv_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

json outcome_rates(const eval::EpisodesResult& r) {
  json j = {{"episodes", static_cast<int>(r.episodes.size())}, {"captured", 0.0}, {"attacker_arrived", 0.0},
            {"time_limit", 0.0}};
  for (const auto& [name, count] : r.outcomes) j[name] = static_cast<double>(count) / std::max<std::size_t>(1, r.episodes.size());
  return j;
}

std::vector<eval::PlayedGame> read_games_file(const fs::path& p) {
  std::vector<eval::PlayedGame> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(eval::game_from_bridge_record(json::parse(line)));
  }
  return out;
}

json games_summary(const std::vector<eval::PlayedGame>& games, const fs::path& file, const fs::path& base) {
  json j;
  j["captures"] = eval::count_captures(games);
  j["games"] = json::array();
  for (const auto& g : games) j["games"].push_back(eval::to_json(g, false));
  j["file"] = file.lexically_relative(base).string();
  return j;
}

int run_reach_avoid_dubins(const DubinsOptions& o, const std::string& command, const std::atomic<bool>* stop) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out = o.out;
  if (o.robots != "inprocess" && o.robots != "sim")
    throw std::invalid_argument("--robots " + o.robots + ": expected inprocess or sim");
  fs::create_directories(out / "games");
  json e = experiment_record("reach-avoid-dubins", command, o.steps, o.seed, o.value_functions, o.configs);
  e["robots"] = o.robots;
  e["random_starts"] = o.random_starts;
  // "near-boundary": the starts are drawn after the 1v1 value is known (below); a file is read now, so that a bad
  // one fails before any training.
  const bool near_boundary = o.starts == "near-boundary";
  if (near_boundary && o.check_points <= 0)
    throw std::invalid_argument("--starts near-boundary draws its starts on the 1v1 value: it needs --check-points > 0");
  std::string starts_file = o.starts;
  std::vector<eval::ProtocolStart> starts;
  if (!near_boundary) starts = eval::read_protocol_starts(starts_file);
  e["sim_flags"] = o.sim_flags;
  const auto resolver = worker::file_value_function_resolver(o.value_functions, o.solve_config);

  // Train (or reuse) every method.
  sim::ReachAvoidDubinsConfig game;
  std::string vf_1v0 = "dubins_1v0";
  bool have_env = false;
  std::vector<json> learned;
  for (const std::string& name : split(o.methods)) {
    MethodRun run{"reach-avoid-dubins", name, fs::path(o.configs) / ("dubins_" + name + ".yaml"),
                  (o.train_dir.empty() ? out / "train" : fs::path(o.train_dir)) / name, "reach_avoid_dubins", o.steps,
                  o.seed, o.value_functions, o.workers};
    auto trained = train_or_reuse(run, stop);
    if (trained.stopped) return 130;
    if (trained.config) {
      if (!have_env) {
        game = std::get<sim::ReachAvoidDubinsConfig>(trained.config->task.env);
        have_env = true;
      }
      if (trained.config->task.disturbance.kind == sim::DisturbanceKind::hj_attacker)
        vf_1v0 = trained.config->task.disturbance.value_function_1v0;
    }
    learned.push_back(std::move(trained.record));
  }
  if (!have_env) {
    std::fprintf(stderr, "reach-avoid-dubins: no training config could be read; the game's defaults are played\n");
  }
  e["value_function_1v0"] = vf_1v0;
  e["game"] = {{"speed", game.speed},         {"attacker_max_turn", game.attacker_max_turn},
               {"defender_max_turn", game.defender_max_turn}, {"capture_radius", game.capture_radius},
               {"dt", game.dt},               {"max_steps", game.max_steps}, {"arena_half_width", game.arena_half_width}};

  // The HJ check of the starts: the 6D 1v1 reach-avoid value on a coarse grid.
  std::shared_ptr<hj::ValueFunctionSource> vf_1v1;
  if (o.check_points > 0) {
    const auto spec = eval::dubins_1v1_spec(game, o.check_points, "dubins_1v1_" + std::to_string(o.check_points));
    std::fprintf(stderr, "reach-avoid-dubins: HJ check of the starts: %s (%d^6 nodes, %.1f GB) into %s\n",
                 spec.name.c_str(), o.check_points, static_cast<double>(spec.memory_bytes()) / 1e9,
                 (out / "value_functions").c_str());
    auto last = std::chrono::steady_clock::now();
    const auto outcome = hj::solve_or_reuse(
        spec, out / "value_functions", false,
        [&](const hj::SolveProgress& p) {
          if (seconds_since(last) < 10.0) return;
          last = std::chrono::steady_clock::now();
          std::fprintf(stderr, "reach-avoid-dubins: %s: t = %.2f / %.2f s\n", spec.name.c_str(), p.time, p.horizon);
        },
        [](const std::string& notice) { std::fprintf(stderr, "reach-avoid-dubins: %s\n", notice.c_str()); });
    vf_1v1 = std::make_shared<hj::LocalValueFunction>(hj::load_value_function(outcome.file));
    if (near_boundary) {
      // Starts from the training's distribution (the run seed's stream 1) that the 1v1 value puts just outside the
      // attacker's reach-avoid set (0 < V <= margin): games the defender can win, but only by playing well.
      sim::ReachAvoidDubins env(game);
      sim::RandomStream stream = sim::RandomStream::for_stream(o.seed, 1);
      std::array<float, 6> obs{};
      std::string csv = "# game,xA,yA,thA,xD,yD,thD: drawn by hjarl experiment reach-avoid-dubins --starts near-boundary "
                        "(0 < V_1v1 <= " + csv_number(o.boundary_margin) + ", seed " + std::to_string(o.seed) + ")\n";
      for (int tries = 0; static_cast<int>(starts.size()) < o.boundary_games && tries < 1000000; tries += 256) {
        std::vector<eval::ProtocolStart> batch(256);
        for (auto& b : batch) {
          env.reset(stream, obs);
          std::copy(env.state().begin(), env.state().end(), b.state.begin());
        }
        const auto v = eval::values_at(*vf_1v1, batch);
        for (std::size_t k = 0; k < batch.size() && static_cast<int>(starts.size()) < o.boundary_games; ++k) {
          if (!(v[k] > 0 && v[k] <= o.boundary_margin)) continue;
          batch[k].game = static_cast<int>(starts.size()) + 1;
          starts.push_back(batch[k]);
          csv += std::to_string(batch[k].game);
          for (double x : batch[k].state) csv += "," + csv_number(x);
          csv += "\n";
        }
      }
      if (static_cast<int>(starts.size()) < o.boundary_games)
        throw std::runtime_error("--starts near-boundary: found only " + std::to_string(starts.size()) +
                                 " starts with 0 < V_1v1 <= " + csv_number(o.boundary_margin));
      starts_file = (out / "starts_near_boundary.csv").string();
      write_text(starts_file, csv);
      std::fprintf(stderr, "reach-avoid-dubins: %zu starts near the reach-avoid boundary in %s\n", starts.size(),
                   starts_file.c_str());
    }
    const auto values = eval::values_at(*vf_1v1, starts);
    json check = {{"value_function", (out / "value_functions" / spec.name).lexically_relative(out).string()},
                  {"points", o.check_points}, {"horizon", game.max_steps * game.dt},
                  {"solve_seconds", outcome.info.seconds}, {"reused", outcome.reused}, {"values", values},
                  {"outside", json::array()}};
    bool all = true;
    for (double v : values) {
      check["outside"].push_back(v > 0);
      all = all && v > 0;
    }
    check["all_outside"] = all;
    if (o.random_starts > 0) {
      // The random starts the rows play below (eval::run_episodes: seed 0's stream draws every initial state in
      // turn; the HJ attacker draws nothing), and how many of them the 1v1 value gives the defender.
      sim::ReachAvoidDubins env(game);
      sim::RandomStream stream = sim::RandomStream::for_stream(0, 0);
      std::array<float, 6> obs{};
      std::vector<eval::ProtocolStart> random;
      for (int k = 0; k < o.random_starts; ++k) {
        env.reset(stream, obs);
        eval::ProtocolStart p;
        std::copy(env.state().begin(), env.state().end(), p.state.begin());
        random.push_back(p);
      }
      const auto v = eval::values_at(*vf_1v1, random);
      check["random_starts_outside"] =
          static_cast<double>(std::count_if(v.begin(), v.end(), [](double x) { return x > 0; })) / o.random_starts;
    }
    e["hj_check"] = check;
    for (std::size_t k = 0; k < starts.size(); ++k)
      std::fprintf(stderr, "reach-avoid-dubins: start %d: V_1v1 = %+.3f (%s)\n", starts[k].game, values[k],
                   values[k] > 0 ? "outside the reach-avoid set" : "INSIDE the reach-avoid set: the attacker wins");
  }

  e["starts_file"] = starts_file;
  e["starts"] = json::array();
  for (const auto& st : starts) e["starts"].push_back(st.state);
  const std::string starts_sha = file_sha256(starts_file);

  // Rows: references first, then the methods.
  std::vector<json> rows;
  for (const std::string& r : split(o.references)) {
    if (r == "hj_defender") {
      json m = {{"name", "hj_defender"}, {"label", "optimal HJ defender (1v1 value)"}, {"reference", true},
                {"available", vf_1v1 != nullptr}};
      if (!vf_1v1) m["reason"] = "no 1v1 value function (--check-points 0)";
      rows.push_back(m);
    } else if (r == "pursuit") {
      rows.push_back({{"name", "pursuit"}, {"label", "pursuit (rehearsal)"}, {"reference", true}, {"available", true}});
    } else {
      throw std::invalid_argument("--references " + r + ": expected hj_defender or pursuit");
    }
  }
  for (auto& m : learned) rows.push_back(m);

  auto vf_attacker = resolver(vf_1v0);
  sim::TaskConfig task;
  task.name = "reach_avoid_dubins";
  task.env = game;
  task.disturbance.kind = sim::DisturbanceKind::hj_attacker;
  task.disturbance.value_function_1v0 = vf_1v0;
  const fs::path bin_dir = o.bin_dir.empty() ? fs::read_symlink("/proc/self/exe").parent_path() : fs::path(o.bin_dir);
  const fs::path vf_1v0_stem = fs::path(o.value_functions) / vf_1v0;
  const std::string vf_1v0_sha = file_sha256(fs::path(o.value_functions) / (vf_1v0 + ".json"));

  for (auto& m : rows) {
    if (!m["available"].get<bool>()) continue;
    const std::string name = m["name"];
    std::unique_ptr<eval::Defender> defender;
    std::string bridge_defender;  // what hjarl-bridge --defender gets; empty: not playable on the robots
    std::string defender_sha;
    if (name == "hj_defender") {
      defender = std::make_unique<eval::DubinsHjDefender>(*vf_1v1);
    } else if (name == "pursuit") {
      defender = std::make_unique<eval::DubinsPursuitDefender>();
      bridge_defender = "pursuit";
      defender_sha = "pursuit";
    } else {
      const fs::path policy_dir = fs::path(m["run_dir"].get<std::string>()) / "policy";
      defender = std::make_unique<eval::ExportedPolicy>(eval::ExportedPolicy::load(policy_dir));
      bridge_defender = policy_dir.string();
      defender_sha = file_sha256(policy_dir / "manifest.json");
    }
    // In-process: the protocol's games in the training's environment.
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<eval::PlayedGame> games;
    {
      sim::DubinsHjAttacker attacker(*vf_attacker, game.destinations);
      for (const auto& s : starts) games.push_back(eval::play_dubins_game(game, *defender, attacker, s));
    }
    const fs::path file = out / "games" / (name + "_inprocess.jsonl");
    {
      std::string text;
      for (const auto& g : games) text += eval::to_json(g).dump() + "\n";
      write_text(file, text);
    }
    m["inprocess"] = games_summary(games, file, out);
    std::fprintf(stderr, "reach-avoid-dubins: %s in-process: %d/%zu captured\n", name.c_str(), eval::count_captures(games),
                 games.size());
    if (o.random_starts > 0) {
      eval::EpisodesConfig ec;
      ec.episodes = o.random_starts;
      ec.seeds = 1;
      ec.first_seed = 0;
      m["hj_random_starts"] = outcome_rates(eval::run_episodes(task, resolver, *defender, ec, "hj_attacker"));
    }
    m["eval_seconds"] = seconds_since(t0);

    if (o.robots != "sim") continue;
    if (bridge_defender.empty()) {
      m["sim_note"] = "not a bridge defender";
      continue;
    }
    const fs::path robot_dir = out / "robots" / name;
    const json stamp = {{"defender", defender_sha}, {"starts_sha256", starts_sha}, {"value_function_sha256", vf_1v0_sha},
                        {"game", e["game"]}, {"sim_flags", o.sim_flags}};
    const json old = read_json_file(robot_dir / "stamp.json");
    std::vector<eval::PlayedGame> robot_games;
    bool reused = false;
    if (old.is_object() && old.value("stamp", json()) == stamp) {
      robot_games = read_games_file(robot_dir / "games.jsonl");
      reused = robot_games.size() == starts.size();
    }
    json sim_json;
    if (reused) {
      std::fprintf(stderr, "reach-avoid-dubins: %s on the simulated robots: reusing %s\n", name.c_str(), robot_dir.c_str());
      sim_json["seconds"] = old.value("seconds", 0.0);
    } else {
      fs::remove(robot_dir / "stamp.json");
      fs::create_directories(robot_dir);
      const auto& d0 = game.destinations.at(0);
      std::string cmd = "HJARL_SEVEN_GAMES_POSITIONS=" + shell_quote(starts_file) +
                        " HJARL_SEVEN_GAMES_SIM_FLAGS=" + shell_quote(o.sim_flags) +
                        " HJARL_SEVEN_GAMES_DOMAIN=" + std::to_string(o.domain) + " bash " + shell_quote(o.bridge_script) +
                        " " + shell_quote(bin_dir.string()) + " " + shell_quote(robot_dir.string()) +
                        " --defender " + shell_quote(bridge_defender) + " --attacker hj --value-function " +
                        shell_quote(vf_1v0_stem.string()) + " --turn-rate " + csv_number(game.defender_max_turn) +
                        " --attacker-turn-rate " + csv_number(game.attacker_max_turn) + " --speed " +
                        csv_number(game.speed) + " --capture-radius " + csv_number(game.capture_radius) +
                        " --time-limit " + csv_number(game.max_steps * game.dt) + " --destination " +
                        csv_number(d0.x_min) + "," + csv_number(d0.x_max) + "," + csv_number(d0.y_min) + "," +
                        csv_number(d0.y_max) + " > " + shell_quote((robot_dir / "seven_games.out").string()) + " 2> " +
                        shell_quote((robot_dir / "seven_games.err").string());
      std::fprintf(stderr, "reach-avoid-dubins: %s on the simulated robots (%zu games, real time, domain %d)\n",
                   name.c_str(), starts.size(), o.domain);
      const auto t1 = std::chrono::steady_clock::now();
      const int rc = std::system(cmd.c_str());
      if (stop && *stop) return 130;
      if (rc != 0)
        throw std::runtime_error(o.bridge_script + " failed (status " + std::to_string(rc) + "; see " +
                                 (robot_dir / "seven_games.err").string() + ")");
      robot_games = read_games_file(robot_dir / "games.jsonl");
      if (robot_games.size() != starts.size())
        throw std::runtime_error("the simulated robots played " + std::to_string(robot_games.size()) + " of " +
                                 std::to_string(starts.size()) + " games (see " + robot_dir.string() + ")");
      sim_json["seconds"] = seconds_since(t1);
      write_text(robot_dir / "stamp.json", json{{"stamp", stamp}, {"seconds", sim_json["seconds"]}}.dump(2) + "\n");
    }
    // The bridge numbers its games from 1 in each process (one process per game): the protocol's numbers instead.
    for (std::size_t k = 0; k < robot_games.size(); ++k) robot_games[k].game = starts[k].game;
    const json summary = games_summary(robot_games, robot_dir / "games.jsonl", out);
    for (const auto& [key, value] : summary.items()) sim_json[key] = value;
    sim_json["reused"] = reused;
    m["sim"] = sim_json;
    std::fprintf(stderr, "reach-avoid-dubins: %s on the simulated robots: %d/%zu captured\n", name.c_str(),
                 eval::count_captures(robot_games), robot_games.size());
  }

  // Figure: one column per row, in-process above, the simulated robots below.
  std::vector<std::string> columns;
  std::vector<std::vector<fs::path>> cells(o.robots == "sim" ? 2 : 1);
  for (const auto& m : rows) {
    columns.push_back(m["label"].get<std::string>());
    const std::string name = m["name"];
    for (std::size_t r = 0; r < cells.size(); ++r) {
      const char* where = r == 0 ? "inprocess" : "sim";
      if (!m.contains(where)) {
        cells[r].push_back({});
        continue;
      }
      std::vector<eval::PlayedGame> games = read_games_file(out / m[where]["file"].get<std::string>());
      if (r == 1)
        for (std::size_t k = 0; k < games.size() && k < starts.size(); ++k) games[k].game = starts[k].game;
      const fs::path png = out / "figures" / ("trajectories_" + name + "_" + where + ".png");
      eval::write_png(eval::draw_dubins_games(m["label"].get<std::string>() + (r == 0 ? ", in-process" : ", robots"),
                                              game, games),
                      png);
      cells[r].push_back(png);
    }
  }
  std::vector<std::string> row_labels{"in-process"};
  if (cells.size() > 1) row_labels.push_back("robots (sim)");
  eval::GridLayout layout;
  layout.tile_width = 380;
  layout.tile_height = 410;
  layout.label_width = 150;
  eval::write_grid_png(eval::compose_grid("7-game protocol against the HJ attacker (" + std::to_string(o.steps) +
                                              " steps, seed " + std::to_string(o.seed) + ")",
                                          row_labels, columns, cells, layout),
                       out / "trajectories.png");
  e["figures"]["trajectories"] = "trajectories.png";
  e["methods"] = rows;
  e["wall_seconds"] = seconds_since(t_start);
  write_text(out / "experiment.json", e.dump(2) + "\n");
  const std::string report = eval::render_dubins_report(e);
  write_text(out / "REPORT.md", report);
  std::printf("%s", report.c_str());
  std::fprintf(stderr, "reach-avoid-dubins: %s/REPORT.md, experiment.json, trajectories.png (%.1f s)\n", out.c_str(),
               e["wall_seconds"].get<double>());
  return 0;
}

class Commands final : public ExperimentCommands {
 public:
  explicit Commands(CLI::App& app) {
    experiment_ = app.add_subcommand("experiment", "Reproduce one of the paper's experiments: train, evaluate, report");
    experiment_->require_subcommand(1);
    sig_ = experiment_->add_subcommand(
        "reach-avoid-sig", "SIG reach-avoid game: train the methods, capture and critic maps at the paper's defender "
                           "positions, REPORT.md beside the authors' numbers");
    sig_->add_option("--steps", o_.steps, "environment steps per method")->capture_default_str();
    sig_->add_option("--methods", o_.methods, "comma-separated: hjarl, ppo, rarl, rap (configs/train/sig_<method>.yaml)")
        ->capture_default_str();
    sig_->add_option("--seed", o_.seed, "run seed of every method")->capture_default_str();
    sig_->add_option("--out", o_.out, "experiment folder (train/, maps/, figures, REPORT.md, experiment.json)")
        ->capture_default_str();
    sig_->add_option("--configs", o_.configs, "folder of the training configs sig_<method>.yaml")->capture_default_str();
    sig_->add_option("--value-functions", o_.value_functions, "folder of sig_1v1 / sig_1v0")->capture_default_str();
    sig_->add_option("--lattice-points", o_.lattice_points, "attacker starts per axis (39: the paper's lattice)")
        ->capture_default_str()
        ->check(CLI::Range(2, 401));
    sig_->add_option("--workers", o_.workers, "rollout worker threads (default: the config's)");

    dubins_ = experiment_->add_subcommand(
        "reach-avoid-dubins", "TurtleBot3 Dubins game: train the methods, play the 7-game protocol against the HJ "
                              "attacker (in-process, or --robots sim: hjarl-bridge and hjarl-tb3-sim over DDS), "
                              "REPORT.md beside the authors' 6/7, 4/7, 5/7");
    dubins_->add_option("--steps", d_.steps, "environment steps per method")->capture_default_str();
    dubins_->add_option("--methods", d_.methods, "comma-separated: hjarl, ppo, rarl, rap (configs/train/dubins_<method>.yaml)")
        ->capture_default_str();
    dubins_->add_option("--seed", d_.seed, "run seed of every method")->capture_default_str();
    dubins_->add_option("--out", d_.out, "experiment folder (train/, games/, robots/, figures, REPORT.md, experiment.json)")
        ->capture_default_str();
    dubins_->add_option("--configs", d_.configs, "folder of the training configs dubins_<method>.yaml")->capture_default_str();
    dubins_->add_option("--value-functions", d_.value_functions, "folder of dubins_1v0 (solved when missing)")
        ->capture_default_str();
    dubins_->add_option("--solve-config", d_.solve_config, "solver config that makes dubins_1v0")->capture_default_str();
    dubins_->add_option("--starts", d_.starts, "protocol start states (game,xA,yA,thA,xD,yD,thD), or near-boundary: "
                                               "random starts just outside the 1v1 reach-avoid set (a probe of the "
                                               "coarse value's boundary: 16^6 puts one node in the destination)")
        ->capture_default_str();
    dubins_->add_option("--boundary-games", d_.boundary_games, "--starts near-boundary: number of starts")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000));
    dubins_->add_option("--boundary-margin", d_.boundary_margin, "--starts near-boundary: 0 < V_1v1 <= this")
        ->capture_default_str();
    dubins_->add_option("--train-dir", d_.train_dir, "folder of the methods' training runs (default: <out>/train; "
                                                     "another experiment's to share its runs)");
    dubins_->add_option("--sim-flags", d_.sim_flags, "hjarl-tb3-sim flags for --robots sim, e.g. \"--noise-xy 0.005 "
                                                     "--noise-yaw 0.01 --latency 0.05\"");
    dubins_->add_option("--robots", d_.robots, "inprocess (the simulator in this process) | sim (hjarl-bridge and "
                                               "hjarl-tb3-sim processes over DDS, real time)")
        ->capture_default_str()
        ->check(CLI::IsMember({"inprocess", "sim"}));
    dubins_->add_option("--check-points", d_.check_points, "nodes per axis of the 6D 1v1 value that checks the starts "
                                                           "(0: no check, no HJ defender row)")
        ->capture_default_str()
        ->check(CLI::Range(0, 40));
    dubins_->add_option("--random-starts", d_.random_starts, "also play N random starts against the HJ attacker per row")
        ->capture_default_str();
    dubins_->add_option("--references", d_.references, "reference rows: hj_defender, pursuit (empty: none)")
        ->capture_default_str();
    dubins_->add_option("--bin-dir", d_.bin_dir, "folder of hjarl-bridge and hjarl-tb3-sim (default: this program's)");
    dubins_->add_option("--bridge-script", d_.bridge_script, "the protocol script for --robots sim")->capture_default_str();
    dubins_->add_option("--domain", d_.domain, "DDS domain of the simulated robots (isolated)")->capture_default_str()
        ->check(CLI::Range(0, 232));
    dubins_->add_option("--workers", d_.workers, "rollout worker threads (default: the config's)");

    quadrotor_ = add_quadrotor_command(*experiment_, q_);
  }
  bool parsed() const override { return experiment_->parsed(); }
  int run(const std::atomic<bool>* stop) const override {
    try {
      if (sig_->parsed()) {
        std::string command = "hjarl experiment reach-avoid-sig --steps " + std::to_string(o_.steps) + " --methods " +
                              o_.methods + " --seed " + std::to_string(o_.seed) + " --out " + o_.out;
        if (o_.lattice_points != 39) command += " --lattice-points " + std::to_string(o_.lattice_points);
        return run_reach_avoid_sig(o_, command, stop);
      }
      if (dubins_->parsed()) {
        std::string command = "hjarl experiment reach-avoid-dubins --steps " + std::to_string(d_.steps) + " --methods " +
                              d_.methods + " --seed " + std::to_string(d_.seed) + " --robots " + d_.robots + " --out " +
                              d_.out;
        if (d_.starts != DubinsOptions{}.starts) command += " --starts " + d_.starts;
        if (d_.check_points != DubinsOptions{}.check_points) command += " --check-points " + std::to_string(d_.check_points);
        if (!d_.sim_flags.empty()) command += " --sim-flags \"" + d_.sim_flags + "\"";
        if (!d_.train_dir.empty()) command += " --train-dir " + d_.train_dir;
        return run_reach_avoid_dubins(d_, command, stop);
      }
      if (quadrotor_->parsed()) return run_quadrotor_experiment(q_, quadrotor_command_line(q_), stop);
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "hjarl experiment: %s\n", ex.what());
      return 1;
    }
    return 2;
  }

 private:
  SigOptions o_;
  DubinsOptions d_;
  QuadrotorOptions q_;
  CLI::App* experiment_ = nullptr;
  CLI::App* quadrotor_ = nullptr;
  CLI::App* sig_ = nullptr;
  CLI::App* dubins_ = nullptr;
};

}  // namespace

std::unique_ptr<ExperimentCommands> add_experiment_commands(CLI::App& app) { return std::make_unique<Commands>(app); }

}  // namespace hjarl::app
