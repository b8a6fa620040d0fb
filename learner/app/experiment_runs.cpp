#include "experiment_runs.hpp"

#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "hjarl/common/config.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "progress.hpp"

namespace hjarl::app {

namespace fs = std::filesystem;
using nlohmann::json;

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

json experiment_record(const std::string& experiment, const std::string& command, std::int64_t steps,
                       std::uint64_t seed, const std::string& value_functions, const std::string& configs) {
  json e;
  e["experiment"] = experiment;
  e["command"] = command;
  e["git_revision"] = git_revision();
  e["git_dirty"] = e["git_revision"] == "unknown" ? json(nullptr) : git_dirty();
  e["started"] = utc_now();
  e["steps"] = steps;
  e["seed"] = seed;
  e["value_functions"] = value_functions;
  e["configs"] = configs;
  return e;
}

namespace {

// A YAML double-quoted scalar for config::Document::set (built by appending: GCC 12 warns falsely about
// "\"" + std::string, its bug 105651).
std::string yaml_quoted(const std::string& text) {
  std::string q;
  q.reserve(text.size() + 2);
  q += '"';
  q += text;
  q += '"';
  return q;
}

}  // namespace

std::string file_sha256(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return "";
  std::ostringstream ss;
  ss << in.rdbuf();
  return sha256_hex(ss.str());
}

json value_function_fingerprint(const sim::TaskConfig& task, const fs::path& dir) {
  json out = json::object();
  auto names = task.disturbance.value_function_names();
  for (auto& n : sim::start_value_function_names(task)) names.push_back(std::move(n));
  for (const auto& name : names) {
    // The sidecar's hashes, not its bytes: those hold the solve's wall time, which differs between equal solves.
    const json sidecar = read_json_file(hj::value_function_paths(dir / name).sidecar);
    const bool readable = sidecar.is_object() && sidecar.value("problem_hash", json()).is_string() &&
                          sidecar.value("values_sha256", json()).is_string();
    out[name] = readable ? sidecar["problem_hash"].get<std::string>() + " " + sidecar["values_sha256"].get<std::string>()
                         : "missing";
  }
  return out;
}

TrainedMethod train_or_reuse(const MethodRun& run, const std::atomic<bool>* stop) {
  TrainedMethod out;
  json& m = out.record;
  const char* what = run.experiment.c_str();
  const char* name = run.method.c_str();
  m = {{"name", run.method}, {"label", method_label(run.method)}, {"reference", false}, {"available", false},
       {"config", run.config.string()}, {"run_dir", run.run_dir.string()}};
  if (!fs::exists(run.config)) {
    m["reason"] = "no config " + run.config.string();
    std::fprintf(stderr, "%s: %s not available: no config %s\n", what, name, run.config.c_str());
    return out;
  }
  worker::TrainConfig config;
  std::string effective;
  try {
    auto doc = config::load_file(run.config);
    doc.set("run.output_dir", yaml_quoted(run.run_dir.string()));
    doc.set("run.total_steps", std::to_string(run.steps));
    doc.set("run.seed", std::to_string(run.seed));
    doc.set("run.value_function_dir", yaml_quoted(run.value_functions));
    doc.set("run.overwrite", "true");
    if (run.workers > 0) doc.set("run.workers", std::to_string(run.workers));
    config = worker::read_train_config(doc);
    effective = doc.dump();
    if (config.task.name != run.expected_task)
      throw std::runtime_error("task " + config.task.name + " is not " + run.expected_task);
  } catch (const std::exception& ex) {
    m["reason"] = std::string("config ") + run.config.string() + " cannot be used: " + ex.what();
    std::fprintf(stderr, "%s: %s not available: %s\n", what, name, ex.what());
    return out;
  }
  const std::string sha = sha256_hex(effective);
  m["config_sha256"] = sha;
  m["algorithm"] = config.learner.algorithm;
  const json inputs = value_function_fingerprint(config.task, run.value_functions);
  const json old = read_json_file(run.run_dir / kStampFile);
  const bool reuse = old.is_object() && old.value("config_sha256", "") == sha && old.value("steps", -1LL) == run.steps &&
                     old.value("seed", 0ULL) == run.seed && old.value("value_functions", json()) == inputs &&
                     fs::exists(run.run_dir / "policy" / "manifest.json");
  if (reuse) {
    std::fprintf(stderr, "%s: %s: reusing %s (same config, %lld steps, seed %llu)\n", what, name, run.run_dir.c_str(),
                 static_cast<long long>(run.steps), static_cast<unsigned long long>(run.seed));
    m["reused"] = true;
    m["value_functions"] = inputs;
    m["train_seconds"] = old.value("train_seconds", 0.0);
    if (old.contains("training_evaluation")) m["training_evaluation"] = old["training_evaluation"];
  } else {
    std::fprintf(stderr, "%s: training %s (%s): %lld steps, seed %llu, into %s\n", what, name,
                 config.learner.algorithm.c_str(), static_cast<long long>(run.steps),
                 static_cast<unsigned long long>(run.seed), run.run_dir.c_str());
    fs::remove(run.run_dir / kStampFile);
    ProgressLine progress(progress_outcome(config.task.name));
    const auto result = worker::train_in_process(config, std::nullopt, &progress, stop);
    progress.finish();
    if (stop && *stop) {
      std::fprintf(stderr, "%s: stopped while training %s (rerun to start it again)\n", what, name);
      out.stopped = true;
      return out;
    }
    // After training: the run may have solved the value functions it needed.
    json s = {{"config_sha256", sha}, {"steps", run.steps}, {"seed", run.seed},
              {"value_functions", value_function_fingerprint(config.task, run.value_functions)}};
    m["value_functions"] = s["value_functions"];
    s["train_seconds"] = result.wall_seconds;
    s["finished"] = utc_now();
    s["updates"] = result.updates;
    if (result.evaluation) {
      json t = {{"episodes", result.evaluation->episodes}, {"return_mean", result.evaluation->return_mean}};
      for (const auto& [outcome, rate] : result.evaluation->outcome_rates) t[outcome] = rate;
      s["training_evaluation"] = t;
      m["training_evaluation"] = t;
    }
    write_text(run.run_dir / kStampFile, s.dump(2) + "\n");
    m["reused"] = false;
    m["train_seconds"] = result.wall_seconds;
  }
  m["available"] = true;
  out.config = std::move(config);
  return out;
}

}  // namespace hjarl::app
