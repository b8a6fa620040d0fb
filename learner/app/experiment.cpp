// hjarl experiment reach-avoid-sig: the paper's SIG game figures and table (issue 6). For each method: train
// (configs/train/sig_<method>.yaml, the same budget and seed for all; a finished run with the same effective config,
// budget and seed is reused, so the experiment is resumable), evaluate at the paper's three defender positions
// against the HJ attacker (capture maps and critic maps; the optimal HJ defender as the reference row), tile the
// maps into grid figures and write REPORT.md and experiment.json. A method whose config is missing or cannot be
// read is listed as not available. Progress on stderr.
#include "experiment.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/common/config.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/eval/experiment_sig.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/worker/training.hpp"
#include "progress.hpp"

namespace hjarl::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// `git rev-parse HEAD` of the working directory's repository, "unknown" without git or outside a repository.
std::string git_revision() {
  FILE* p = ::popen("git rev-parse HEAD 2>/dev/null", "r");
  if (!p) return "unknown";
  char buf[128] = "";
  const bool got = std::fgets(buf, sizeof buf, p) != nullptr;
  const int rc = ::pclose(p);
  std::string s = got ? buf : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  if (rc != 0 || s.size() != 40) return "unknown";
  return s;
}

// Whether the working tree has uncommitted changes to tracked files (`git status --porcelain -uno`); null when
// git cannot tell.
json git_dirty() {
  FILE* p = ::popen("git status --porcelain -uno 2>/dev/null", "r");
  if (!p) return nullptr;
  char buf[256];
  bool any = false;
  while (std::fgets(buf, sizeof buf, p)) any = true;
  if (::pclose(p) != 0) return nullptr;
  return any;
}

json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

void write_text(const fs::path& p, const std::string& text) {
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string method_label(const std::string& m) {
  if (m == "hjarl") return "HJARL";
  if (m == "ppo") return "PPO";
  if (m == "rarl") return "RARL";
  if (m == "rap") return "RAP";
  return m;
}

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

// The stamp a finished run leaves in its folder; a rerun with an equal stamp reuses the run.
constexpr const char* kStampFile = "experiment_run.json";

int run_reach_avoid_sig(const SigOptions& o, const std::string& command, const std::atomic<bool>* stop) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out = o.out;
  fs::create_directories(out / "maps");
  json e;
  e["experiment"] = "reach-avoid-sig";
  e["command"] = command;
  e["git_revision"] = git_revision();
  e["git_dirty"] = e["git_revision"] == "unknown" ? json(nullptr) : git_dirty();
  e["started"] = utc_now();
  e["steps"] = o.steps;
  e["seed"] = o.seed;
  e["lattice_points"] = o.lattice_points;
  e["value_functions"] = o.value_functions;
  e["configs"] = o.configs;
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
    json m;
    m["name"] = name;
    m["label"] = method_label(name);
    m["reference"] = false;
    m["available"] = false;
    const fs::path config_path = fs::path(o.configs) / ("sig_" + name + ".yaml");
    m["config"] = config_path.string();
    const fs::path run_dir = out / "train" / name;
    m["run_dir"] = run_dir.string();
    if (!fs::exists(config_path)) {
      m["reason"] = "no config " + config_path.string();
      std::fprintf(stderr, "reach-avoid-sig: %s not available: no config %s\n", name.c_str(), config_path.c_str());
      learned.push_back(m);
      continue;
    }
    worker::TrainConfig config;
    std::string effective;
    try {
      auto doc = config::load_file(config_path);
      doc.set("run.output_dir", "\"" + run_dir.string() + "\"");
      doc.set("run.total_steps", std::to_string(o.steps));
      doc.set("run.seed", std::to_string(o.seed));
      doc.set("run.value_function_dir", "\"" + o.value_functions + "\"");
      doc.set("run.overwrite", "true");
      if (o.workers > 0) doc.set("run.workers", std::to_string(o.workers));
      config = worker::read_train_config(doc);
      effective = doc.dump();
      if (config.task.name != "reach_avoid_sig") throw std::runtime_error("task " + config.task.name + " is not reach_avoid_sig");
    } catch (const std::exception& ex) {
      m["reason"] = std::string("config ") + config_path.string() + " cannot be used: " + ex.what();
      std::fprintf(stderr, "reach-avoid-sig: %s not available: %s\n", name.c_str(), ex.what());
      learned.push_back(m);
      continue;
    }
    if (!have_env) {
      setup.env = std::get<sim::ReachAvoidSigConfig>(config.task.env);
      if (config.task.disturbance.kind == sim::DisturbanceKind::hj_attacker) {
        setup.vf_1v1 = config.task.disturbance.value_function_1v1;
        setup.vf_1v0 = config.task.disturbance.value_function_1v0;
      }
      have_env = true;
    }
    const std::string sha = sha256_hex(effective);
    m["config_sha256"] = sha;
    m["algorithm"] = config.learner.algorithm;
    const json stamp = {{"config_sha256", sha}, {"steps", o.steps}, {"seed", o.seed}};
    const json old = read_json_file(run_dir / kStampFile);
    const bool reuse = old.is_object() && old.value("config_sha256", "") == sha && old.value("steps", -1LL) == o.steps &&
                       old.value("seed", 0ULL) == o.seed && fs::exists(run_dir / "policy" / "manifest.json");
    if (reuse) {
      std::fprintf(stderr, "reach-avoid-sig: %s: reusing %s (same config, %lld steps, seed %llu)\n", name.c_str(),
                   run_dir.c_str(), static_cast<long long>(o.steps), static_cast<unsigned long long>(o.seed));
      m["reused"] = true;
      m["train_seconds"] = old.value("train_seconds", 0.0);
    } else {
      std::fprintf(stderr, "reach-avoid-sig: training %s (%s): %lld steps, seed %llu, into %s\n", name.c_str(),
                   config.learner.algorithm.c_str(), static_cast<long long>(o.steps),
                   static_cast<unsigned long long>(o.seed), run_dir.c_str());
      fs::remove(run_dir / kStampFile);
      ProgressLine progress(progress_outcome(config.task.name));
      const auto result = worker::train_in_process(config, std::nullopt, &progress, stop);
      progress.finish();
      if (stop && *stop) {
        std::fprintf(stderr, "reach-avoid-sig: stopped while training %s (rerun to start it again)\n", name.c_str());
        return 130;
      }
      json s = stamp;
      s["train_seconds"] = result.wall_seconds;
      s["finished"] = utc_now();
      s["updates"] = result.updates;
      write_text(run_dir / kStampFile, s.dump(2) + "\n");
      m["reused"] = false;
      m["train_seconds"] = result.wall_seconds;
    }
    m["available"] = true;
    learned.push_back(m);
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
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "hjarl experiment: %s\n", ex.what());
      return 1;
    }
    return 2;
  }

 private:
  SigOptions o_;
  CLI::App* experiment_ = nullptr;
  CLI::App* sig_ = nullptr;
};

}  // namespace

std::unique_ptr<ExperimentCommands> add_experiment_commands(CLI::App& app) { return std::make_unique<Commands>(app); }

}  // namespace hjarl::app
