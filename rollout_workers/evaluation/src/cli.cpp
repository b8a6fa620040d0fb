// The evaluator's command line (cli.hpp): `hjarl eval ...` and `hjarl-eval ...`. Only parses the command line,
// builds hjarl_eval's objects and prints: progress on stderr, results as JSON on stdout (and in the --out files).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "hjarl/eval/cli.hpp"

#include "hjarl/common/config.hpp"
#include "hjarl/eval/capture_map.hpp"
#include "hjarl/eval/critic_map.hpp"
#include "hjarl/eval/episodes.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/game_attackers.hpp"

namespace hjarl::eval {

namespace fs = std::filesystem;

namespace {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::vector<double> parse_numbers(const std::string& text, const std::string& flag, std::size_t expected) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = NAN;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v)) {
      throw UsageError(flag + ": \"" + item + "\" is not a finite number (in \"" + text + "\")");
    }
    out.push_back(v);
  }
  if (expected && out.size() != expected) {
    throw UsageError(flag + ": expected " + std::to_string(expected) + " comma-separated numbers, got \"" + text + "\"");
  }
  return out;
}

void write_json(const nlohmann::json& j, const fs::path& path) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << j.dump(2) << '\n';
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// The summary printed on stdout: the file's JSON without its per-start / per-episode arrays.
nlohmann::json summary(nlohmann::json j) {
  for (const char* key : {"per_start", "per_start_fields", "per_episode"}) j.erase(key);
  return j;
}

// One line per tenth of the work (and the last), so logs stay short.
void progress_line(const char* what, std::int64_t done, std::int64_t total) {
  if (done != total && (done * 10 / total) == ((done - 1) * 10 / total)) return;
  std::fprintf(stderr, "  %s %lld/%lld\n", what, static_cast<long long>(done), static_cast<long long>(total));
}

// The SIG game of --task (configs/envs/*.yaml), or the defaults of reach_avoid_sig.hpp (the paper's game).
struct SigTask {
  sim::ReachAvoidSigConfig env;
  std::string vf_1v1 = "sig_1v1", vf_1v0 = "sig_1v0";
};
SigTask read_sig_task(const std::string& task_path) {
  SigTask t;
  if (task_path.empty()) return t;
  const sim::TaskConfig task = sim::load_task_config(task_path);
  const auto* sig = std::get_if<sim::ReachAvoidSigConfig>(&task.env);
  if (!sig) throw UsageError("--task " + task_path + ": task " + task.name + " is not reach_avoid_sig");
  t.env = *sig;
  if (task.disturbance.kind == sim::DisturbanceKind::hj_attacker) {
    t.vf_1v1 = task.disturbance.value_function_1v1;
    t.vf_1v0 = task.disturbance.value_function_1v0;
  }
  return t;
}

void check_on_map(const std::vector<double>& pos, const sim::ReachAvoidSigConfig& env) {
  for (const double v : pos) {
    if (std::fabs(v) > env.map_half_width) {
      throw UsageError("--defender: (" + std::to_string(pos[0]) + ", " + std::to_string(pos[1]) + ") is off the map [-" +
                       std::to_string(env.map_half_width) + ", " + std::to_string(env.map_half_width) + "]^2");
    }
  }
}

std::unique_ptr<eval::ExportedPolicy> load_policy(const std::string& dir, const std::string& expected_task) {
  auto p = std::make_unique<eval::ExportedPolicy>(eval::ExportedPolicy::load(dir));
  if (!expected_task.empty() && !p->task().empty() && p->task() != expected_task) {
    throw UsageError("--policy " + dir + ": the policy was trained on task " + p->task() + ", not " + expected_task);
  }
  return p;
}

// A SIG policy must read the observation of --task's game (observation: positions | relative). Without --task the
// game is the paper's with the observation the policy was trained on, read from its manifest's observation_names.
std::unique_ptr<eval::ExportedPolicy> load_sig_policy(const std::string& dir, sim::ReachAvoidSigConfig& env,
                                                      const std::string& task_path) {
  auto p = load_policy(dir, "reach_avoid_sig");
  if (task_path.empty()) {
    std::ifstream in(fs::path(dir) / "manifest.json");
    const auto m = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);  // load() has parsed it already
    sim::ReachAvoidSigConfig relative = env;
    relative.relative_observation = true;
    if (m.is_object() && m.contains("observation_names") &&
        m.at("observation_names") == nlohmann::json(sim::ReachAvoidSig(relative).spec().observation.names)) {
      env.relative_observation = true;
    }
  }
  const int expected = sim::sig_observation_dim(env);
  if (p->model().obs_dim() != expected) {
    throw UsageError("--policy " + dir + ": the policy reads " + std::to_string(p->model().obs_dim()) +
                     " observations, the game of " + (task_path.empty() ? std::string("the defaults") : "--task " + task_path) +
                     " gives " + std::to_string(expected) + " (pass the --task whose env.observation it was trained with)");
  }
  return p;
}

struct Common {
  std::string policy_dir, value_function_dir = "results/value_functions", out, task_path;
  std::string defender_text = "0.5,0";
  std::vector<int> lattice_override;
};

int run_capture_map(const Common& c, bool hj_defender, bool standing, const std::string& attacker_name,
                    int lattice_points) {
  if (int(!c.policy_dir.empty()) + int(hj_defender) + int(standing) != 1) {
    throw UsageError("capture-map: give exactly one of --policy DIR, --hj-defender, --standing");
  }
  const auto pos = parse_numbers(c.defender_text, "--defender", 2);
  SigTask task = read_sig_task(c.task_path);
  check_on_map(pos, task.env);
  if (!fs::is_directory(c.value_function_dir)) {
    throw UsageError("--value-functions " + c.value_function_dir + " is not a directory (solve with `hjarl-solver solve -c configs/sig_game.yaml`)");
  }
  auto resolver = eval::directory_resolver(c.value_function_dir);
  auto vf_1v1 = resolver(task.vf_1v1);
  std::unique_ptr<eval::Defender> defender;
  if (hj_defender) defender = std::make_unique<eval::HjDefender>(*vf_1v1);
  else if (standing) defender = std::make_unique<eval::StandingDefender>();
  else defender = load_sig_policy(c.policy_dir, task.env, c.task_path);
  std::shared_ptr<hj::ValueFunctionSource> attacker_1v1, attacker_1v0;
  std::unique_ptr<sim::DisturbanceSource> attacker;
  if (attacker_name == "hj") {
    attacker_1v1 = resolver(task.vf_1v1);  // its own source: query buffers are per user
    attacker_1v0 = resolver(task.vf_1v0);
    attacker = std::make_unique<sim::SigHjAttacker>(*attacker_1v1, *attacker_1v0, task.env.destinations);
  } else if (attacker_name == "scripted") {
    attacker = std::make_unique<sim::ScriptedAttacker>(task.env.destinations);
  } else if (attacker_name == "none") {
    attacker = std::make_unique<sim::NoDisturbance>();
  } else {
    throw UsageError("--attacker: unknown attacker \"" + attacker_name + "\" (hj, scripted, none)");
  }
  eval::CaptureMapConfig cfg;
  cfg.defender = {pos[0], pos[1]};
  cfg.env = task.env;
  if (lattice_points > 0) {
    cfg.lattice.points = lattice_points;
    cfg.lattice.step = lattice_points > 1 ? 1.9 / (lattice_points - 1) : 0.0;
  }
  std::fprintf(stderr, "capture-map: %s vs %s, defender at (%g, %g), %d x %d starts\n",
               defender->name().c_str(), attacker->name().c_str(), pos[0], pos[1], cfg.lattice.points, cfg.lattice.points);
  const auto result = eval::capture_map(*defender, *attacker, *vf_1v1, cfg,
                                        [](std::int64_t d, std::int64_t t) { progress_line("games", d, t); });
  auto j = eval::to_json(result);
  if (auto* hjd = dynamic_cast<eval::HjDefender*>(defender.get())) {
    j["hj_defender_steps"] = {{"gradient", hjd->gradient_steps()}, {"pursuit_fallback", hjd->pursuit_steps()}};
  }
  if (auto* hja = dynamic_cast<sim::SigHjAttacker*>(attacker.get())) {
    const auto& n = hja->rule_counts();
    j["hj_attacker_steps"] = {{"one_vs_one", n[0]}, {"one_vs_zero", n[1]}, {"straight", n[2]}};
  }
  const fs::path png = c.out + ".png", json = c.out + ".json";
  eval::write_capture_map_png(result, png);
  j["png"] = png.string();
  write_json(j, json);
  auto s = summary(j);
  s["json"] = json.string();
  std::cout << s.dump() << std::endl;
  return 0;
}

int run_critic_map(const Common& c, bool hj_critic, int lattice_points) {
  if (int(!c.policy_dir.empty()) + int(hj_critic) != 1) {
    throw UsageError("critic-map: give exactly one of --policy DIR, --hj-critic");
  }
  const auto pos = parse_numbers(c.defender_text, "--defender", 2);
  SigTask task = read_sig_task(c.task_path);
  check_on_map(pos, task.env);
  if (!fs::is_directory(c.value_function_dir)) {
    throw UsageError("--value-functions " + c.value_function_dir + " is not a directory");
  }
  auto resolver = eval::directory_resolver(c.value_function_dir);
  auto vf_1v1 = resolver(task.vf_1v1);
  eval::CriticMapConfig cfg;
  cfg.defender = {pos[0], pos[1]};
  cfg.env = task.env;
  if (lattice_points > 0) {
    if (lattice_points < 2) throw UsageError("--lattice-points must be >= 2");
    cfg.lattice.points = lattice_points;
    cfg.lattice.step = 1.9 / (lattice_points - 1);
  }
  eval::CriticFunction critic;
  std::unique_ptr<eval::ExportedPolicy> policy;
  std::shared_ptr<hj::ValueFunctionSource> reference;
  if (hj_critic) {
    // The HJ value itself as the critic: the reference the score is defined against (AUC 1 up to ties at 0).
    reference = resolver(task.vf_1v1);
    cfg.critic_name = "V_1v1 (HJ reference)";
    critic = [&](std::span<const float> o) {
      const std::vector<double> s(o.begin(), o.begin() + 4);  // the state: the observation's first 4 entries
      hj::ValueQueryResult r;
      reference->query(s, {}, r);
      return static_cast<double>(r.values[0]);
    };
  } else {
    policy = load_sig_policy(c.policy_dir, task.env, c.task_path);
    cfg.env = task.env;  // with the observation the policy reads
    cfg.critic_name = policy->name();
    critic = [&](std::span<const float> o) { return policy->value(o); };
  }
  std::fprintf(stderr, "critic-map: %s, defender at (%g, %g), %d x %d states\n", cfg.critic_name.c_str(), pos[0],
               pos[1], cfg.lattice.points, cfg.lattice.points);
  const auto result = eval::critic_map(critic, *vf_1v1, cfg);
  auto j = eval::to_json(result);
  const fs::path png = c.out + ".png", json = c.out + ".json";
  eval::write_critic_map_png(result, png, task.env.destinations);
  j["png"] = png.string();
  write_json(j, json);
  auto s = summary(j);
  s["json"] = json.string();
  std::cout << s.dump() << std::endl;
  return 0;
}

int run_episodes(const Common& c, bool standing, const std::string& disturbance, const std::string& value_text,
                 int episodes, int seeds, std::uint64_t first_seed) {
  if (int(!c.policy_dir.empty()) + int(standing) != 1) {
    throw UsageError("episodes: give exactly one of --policy DIR, --zero-action");
  }
  if (c.task_path.empty()) throw UsageError("episodes: --task FILE is required (e.g. configs/envs/quadrotor.yaml)");
  const std::vector<double> value = value_text.empty() ? std::vector<double>{} : parse_numbers(value_text, "--disturbance-value", 0);
  sim::TaskConfig task = sim::load_task_config(c.task_path);
  try {
    task = eval::with_evaluation_disturbance(task, disturbance, value);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--disturbance: ") + e.what());
  }
  std::unique_ptr<eval::Defender> policy;
  if (standing) policy = std::make_unique<eval::StandingDefender>();
  else policy = load_policy(c.policy_dir, task.name);
  eval::EpisodesConfig cfg{episodes, seeds, first_seed};
  std::fprintf(stderr, "episodes: %s on %s under %s, %d episodes x %d seeds\n", policy->name().c_str(),
               task.name.c_str(), disturbance.c_str(), episodes, seeds);
  const auto result = eval::run_episodes(task, eval::directory_resolver(c.value_function_dir), *policy, cfg,
                                         disturbance, [](int d, int t) { progress_line("episodes", d, t); });
  auto j = eval::to_json(result);
  if (!c.out.empty()) {
    write_json(j, c.out);
    j["json"] = c.out;
  }
  std::cout << summary(j).dump() << std::endl;
  return 0;
}


class Commands final : public EvalCommands {
 public:
  explicit Commands(CLI::App& app) {
    const auto game_flags = [&](CLI::App* s) {
      s->add_option("--defender", c.defender_text, "defender position x,y (e.g. 0.5,0 or =-0.5,-0.5)")->capture_default_str();
      s->add_option("--value-functions", c.value_function_dir, "folder of sig_1v1 / sig_1v0")->capture_default_str();
      s->add_option("--task", c.task_path, "task file of the game (configs/envs/sig_game.yaml); default: the paper's game, observed as the policy's manifest says (observation_names)");
      s->add_option("--out", c.out, "output prefix: writes PREFIX.png and PREFIX.json")->required();
      s->add_option("--lattice-points", lattice_points, "attacker starts per axis over [-0.95, 0.95] (default 39: step 0.05)");
    };
    cm = app.add_subcommand("capture-map", "outcome of a game from every attacker start, with the HJ zero level");
    cm->add_option("--policy", c.policy_dir, "exported policy folder (manifest.json, policy.hjnn)");
    cm->add_flag("--hj-defender", hj_defender, "the optimal HJ defender d* = vD grad_D V / |grad_D V|");
    cm->add_flag("--standing", standing, "a defender that stands still");
    cm->add_option("--attacker", attacker, "hj | scripted | none")->capture_default_str();
    game_flags(cm);

    cr = app.add_subcommand("critic-map", "the critic over attacker positions, with the HJ zero level and AUC");
    cr->add_option("--policy", c.policy_dir, "exported policy folder");
    cr->add_flag("--hj-critic", hj_critic, "use V_1v1 itself as the critic (the reference)");
    game_flags(cr);

    ep = app.add_subcommand("episodes", "episode length and return under a named disturbance");
    ep->add_option("--policy", c.policy_dir, "exported policy folder");
    ep->add_flag("--zero-action", zero_action, "the action 0 at every step (a baseline)");
    ep->add_option("--task", c.task_path, "task file (configs/envs/*.yaml)")->required();
    ep->add_option("--disturbance", disturbance, "task | none | random | constant | hj_random_level")->capture_default_str();
    ep->add_option("--disturbance-value", disturbance_value, "comma-separated constant value or random half-widths");
    ep->add_option("--episodes", episodes, "episodes per seed")->capture_default_str();
    ep->add_option("--seeds", seeds, "number of seeds")->capture_default_str();
    ep->add_option("--first-seed", first_seed, "seeds are first-seed, first-seed + 1, ...")->capture_default_str();
    ep->add_option("--value-functions", c.value_function_dir, "folder of the task's value functions")->capture_default_str();
    ep->add_option("--out", c.out, "also write the full JSON (every episode) to this file");
  }

  bool parsed() const override { return cm->parsed() || cr->parsed() || ep->parsed(); }

  int run(const std::string& program) const override {
    try {
      if (cm->parsed()) return run_capture_map(c, hj_defender, standing, attacker, lattice_points);
      if (cr->parsed()) return run_critic_map(c, hj_critic, lattice_points);
      if (ep->parsed()) return run_episodes(c, zero_action, disturbance, disturbance_value, episodes, seeds, first_seed);
    } catch (const UsageError& e) {
      std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
      return 1;
    }
    std::fprintf(stderr, "%s: give one of capture-map, critic-map, episodes\n", program.c_str());
    return 2;
  }

 private:
  Common c;
  bool hj_defender = false, standing = false, hj_critic = false, zero_action = false;
  std::string attacker = "hj", disturbance = "task", disturbance_value;
  int lattice_points = 0, episodes = 10, seeds = 3;
  std::uint64_t first_seed = 0;
  CLI::App *cm = nullptr, *cr = nullptr, *ep = nullptr;
};

}  // namespace

std::unique_ptr<EvalCommands> add_eval_commands(CLI::App& parent) { return std::make_unique<Commands>(parent); }

}  // namespace hjarl::eval
