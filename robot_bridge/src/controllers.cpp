#include "hjarl/bridge/controllers.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "hjarl/bridge/geometry.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/rl/running_mean_std.hpp"
#include "hjarl/sim/game_attackers.hpp"

namespace hjarl::bridge {

double PursuitDefender::turn(const GameState& s) {
  const double bearing = std::atan2(s[1] - s[4], s[0] - s[3]);
  return std::clamp(gain_ * wrap_angle(bearing - s[5]), -max_turn_, max_turn_);
}

// ---- exported policy ----

namespace {

nn::Bytes read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  return nn::Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

struct PolicyDefender::Impl {
  nn::ActorCritic<float> model;
  nn::ActorCriticWorkspace<float> ws;
  bool normalise = false;
  rl::RunningMeanStd rms;
  double clip = 10.0;
  nn::Vector<float> z;
  double half_width = 1.1;
  explicit Impl(nn::ActorCritic<float> m) : model(std::move(m)), ws(model, 1), z(6) {}
};

PolicyDefender::PolicyDefender(const std::filesystem::path& dir, double max_turn, double arena_half_width)
    : max_turn_(max_turn) {
  const auto manifest_path = dir / "manifest.json";
  std::ifstream in(manifest_path);
  if (!in) throw std::runtime_error("policy " + dir.string() + ": no manifest.json (export a policy with `hjarl train`)");
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(manifest_path.string() + ": not JSON: " + e.what());
  }
  const auto fail = [&](const std::string& what) { throw std::runtime_error(manifest_path.string() + ": " + what); };
  if (m.value("format", "") != "hjarl-policy") fail("format is not \"hjarl-policy\"");
  if (m.value("format_version", 0) != 1) fail("format_version " + m.value("format_version", nlohmann::json()).dump() + " (this bridge reads 1)");
  if (m.value("task", "") != "reach_avoid_dubins")
    fail("task is \"" + m.value("task", "") + "\", the robots play reach_avoid_dubins");
  const auto obs_names = m.value("observation_names", std::vector<std::string>{});
  const std::vector<std::string> expected{"xA", "yA", "thA", "xD", "yD", "thD"};
  if (obs_names != expected) fail("observation_names must be [xA, yA, thA, xD, yD, thD]");
  if (m.value("action_low", std::vector<double>{}) != std::vector<double>{-1.0} ||
      m.value("action_high", std::vector<double>{}) != std::vector<double>{1.0})
    fail("the action must be one turn command in [-1, 1]");
  const auto params_path = dir / m.value("parameters", "policy.hjnn");
  const auto bytes = read_bytes(params_path);
  if (m.contains("parameters_sha256") && m.at("parameters_sha256").is_string() &&
      m.at("parameters_sha256").get<std::string>() != sha256_hex(bytes.data(), bytes.size()))
    fail(params_path.string() + " does not match parameters_sha256 (changed or replaced after the export)");
  std::uint32_t scalar = 0;
  nn::ActorCriticSpec spec;
  try {
    spec = nn::read_actor_critic_spec(bytes, &scalar);
    if (spec.obs_dim != 6 || spec.act_dim != 1)
      throw std::runtime_error("network reads " + std::to_string(spec.obs_dim) + " and writes " +
                               std::to_string(spec.act_dim) + " numbers, the game needs 6 and 1");
    if (scalar != 4) throw std::runtime_error("parameters are not float32");
    impl_ = std::make_unique<Impl>(nn::load_actor_critic<float>(bytes));
  } catch (const std::exception& e) {
    throw std::runtime_error(params_path.string() + ": " + e.what());
  }
  if (m.contains("observation_normalizer") && m["observation_normalizer"].is_string()) {
    const auto rms_path = dir / m["observation_normalizer"].get<std::string>();
    try {
      impl_->rms = rl::load_running_mean_std(read_bytes(rms_path));
    } catch (const std::exception& e) {
      throw std::runtime_error(rms_path.string() + ": " + e.what());
    }
    if (impl_->rms.dim() != 6) throw std::runtime_error(rms_path.string() + ": statistics of " +
                                                        std::to_string(impl_->rms.dim()) + " observations, not 6");
    impl_->normalise = true;
    impl_->clip = m.value("observation_clip", 10.0);
  }
  impl_->half_width = arena_half_width;
  name_ = "policy:" + m.value("algorithm", std::string("?")) + ":v" + std::to_string(m.value("policy_version", 0));
}

PolicyDefender::~PolicyDefender() = default;

double PolicyDefender::turn(const GameState& s) {
  // The environment's observation: xy clamped onto the arena, headings wrapped, as float.
  for (int i = 0; i < 6; ++i) {
    double v = s[static_cast<std::size_t>(i)];
    v = (i == 2 || i == 5) ? wrap_angle(v) : std::clamp(v, -impl_->half_width, impl_->half_width);
    impl_->z[i] = static_cast<float>(v);
  }
  if (impl_->normalise) {
    nn::MatrixView<float> zm(impl_->z.data(), 6, 1);
    impl_->rms.normalise(zm, impl_->clip);
  }
  const auto mu = nn::mean_action(impl_->model, impl_->ws, impl_->z);
  const double a = std::isfinite(mu[0]) ? std::clamp(static_cast<double>(mu[0]), -1.0, 1.0) : 0.0;
  return a * max_turn_;
}

// ---- attackers ----

SimAttacker::SimAttacker(std::unique_ptr<sim::DisturbanceSource> source, const sim::ReachAvoidDubinsConfig& game,
                         std::shared_ptr<void> keep)
    : keep_(std::move(keep)), source_(std::move(source)), dt_(game.dt) {
  sim::ReachAvoidDubins env(game);
  source_->bind(env.spec().adversary);
}

double SimAttacker::turn(const GameState& s) {
  for (int i = 0; i < 6; ++i) observation_[static_cast<std::size_t>(i)] = static_cast<float>(s[static_cast<std::size_t>(i)]);
  sim::DisturbanceQuery q{s, observation_, step_, step_ * dt_};
  source_->disturbance(q, d_);
  ++step_;
  return d_[0];
}

std::unique_ptr<TurnController> make_hj_attacker(const std::filesystem::path& value_function,
                                                 const sim::ReachAvoidDubinsConfig& game) {
  auto vf = std::make_shared<hj::LocalValueFunction>(hj::load_value_function(value_function));
  if (vf->info().system != "dubins_1v0")
    throw std::runtime_error(value_function.string() + ": system is " + vf->info().system +
                             ", the HJ attacker needs dubins_1v0 (configs/dubins_game.yaml)");
  auto source = std::make_unique<sim::DubinsHjAttacker>(*vf, game.destinations);
  return std::make_unique<SimAttacker>(std::move(source), game, vf);
}

std::unique_ptr<TurnController> make_scripted_attacker(const sim::ReachAvoidDubinsConfig& game) {
  return std::make_unique<SimAttacker>(std::make_unique<sim::ScriptedAttacker>(game.destinations), game);
}

}  // namespace hjarl::bridge
