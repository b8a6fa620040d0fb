#include "hjarl/eval/policy.hpp"

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/common/sha256.hpp"

namespace hjarl::eval {

namespace fs = std::filesystem;

namespace {

std::vector<std::uint8_t> read_bytes(const fs::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PolicyError("cannot read " + what + " " + path.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Manifests written since the hashes were added carry one per file; older ones are accepted without.
void check_recorded_hash(const nlohmann::json& manifest, const char* key, const fs::path& file,
                         const std::vector<std::uint8_t>& bytes) {
  if (!manifest.contains(key) || manifest.at(key).is_null()) return;
  if (manifest.at(key).get<std::string>() != sha256_hex(bytes.data(), bytes.size()))
    throw PolicyError(file.string() + " does not match the manifest's " + key +
                      " (the file was changed or replaced after the export)");
}

}  // namespace

// ---------------------------------------------------------------------------------------------- ExportedPolicy

ExportedPolicy::ExportedPolicy(nn::ActorCritic<float> model, std::optional<rl::RunningMeanStd> observation_rms,
                               double observation_clip, std::string name, std::string task)
    : model_(std::move(model)),
      rms_(std::move(observation_rms)),
      clip_(observation_clip),
      name_(std::move(name)),
      task_(std::move(task)),
      ws_(model_, 1),
      z_(model_.obs_dim()) {
  if (rms_ && rms_->dim() != model_.obs_dim()) {
    throw PolicyError("observation normaliser has dimension " + std::to_string(rms_->dim()) + ", the network reads " +
                      std::to_string(model_.obs_dim()));
  }
  if (!(clip_ > 0)) throw PolicyError("observation_clip must be positive, got " + std::to_string(clip_));
}

ExportedPolicy ExportedPolicy::load(const fs::path& dir) {
  const fs::path manifest_path = dir / "manifest.json";
  if (!fs::is_directory(dir)) throw PolicyError("--policy: " + dir.string() + " is not a directory");
  nlohmann::json m;
  {
    std::ifstream in(manifest_path);
    if (!in) throw PolicyError("cannot read the policy manifest " + manifest_path.string());
    try {
      m = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      throw PolicyError(manifest_path.string() + ": not JSON (" + e.what() + ")");
    }
  }
  const auto need = [&](const char* key) -> const nlohmann::json& {
    if (!m.contains(key)) throw PolicyError(manifest_path.string() + ": missing key \"" + key + "\"");
    return m.at(key);
  };
  try {
    if (need("format").get<std::string>() != "hjarl-policy") {
      throw PolicyError(manifest_path.string() + ": format is \"" + m.at("format").get<std::string>() +
                        "\", expected \"hjarl-policy\"");
    }
    if (need("format_version").get<int>() != 1) {
      throw PolicyError(manifest_path.string() + ": unsupported format_version " + m.at("format_version").dump());
    }
    const fs::path params_path = dir / need("parameters").get<std::string>();
    const auto bytes = read_bytes(params_path, "policy parameters");
    check_recorded_hash(m, "parameters_sha256", params_path, bytes);
    nn::ActorCritic<float> model = [&] {
      try {
        return nn::load_actor_critic<float>(bytes);
      } catch (const nn::SerialisationError& e) {
        throw PolicyError(params_path.string() + ": " + e.what());
      }
    }();
    const auto check_dim = [&](const char* key, nn::Index expected) {
      if (m.contains(key) && m.at(key).is_array() && static_cast<nn::Index>(m.at(key).size()) != expected) {
        throw PolicyError(manifest_path.string() + ": \"" + key + "\" has " + std::to_string(m.at(key).size()) +
                          " entries but " + params_path.string() + " has " + std::to_string(expected));
      }
    };
    check_dim("observation_names", model.obs_dim());
    check_dim("action_names", model.act_dim());
    std::optional<rl::RunningMeanStd> rms;
    if (m.contains("observation_normalizer") && !m.at("observation_normalizer").is_null()) {
      const fs::path rms_path = dir / m.at("observation_normalizer").get<std::string>();
      const auto rms_bytes = read_bytes(rms_path, "observation normaliser");
      check_recorded_hash(m, "observation_normalizer_sha256", rms_path, rms_bytes);
      try {
        rms = rl::load_running_mean_std(rms_bytes);
      } catch (const nn::SerialisationError& e) {
        throw PolicyError(rms_path.string() + ": " + e.what());
      }
      if (rms->dim() != model.obs_dim()) {
        throw PolicyError(rms_path.string() + ": dimension " + std::to_string(rms->dim()) + ", the network reads " +
                          std::to_string(model.obs_dim()));
      }
    }
    const double clip = m.value("observation_clip", 10.0);
    std::string name = m.value("algorithm", std::string("policy"));
    if (m.contains("run")) name += " (" + m.at("run").get<std::string>() + ")";
    return ExportedPolicy(std::move(model), std::move(rms), clip, name, m.value("task", std::string()));
  } catch (const nlohmann::json::exception& e) {
    throw PolicyError(manifest_path.string() + ": " + e.what());
  }
}

void ExportedPolicy::normalise(std::span<const float> observation) {
  if (static_cast<nn::Index>(observation.size()) != model_.obs_dim()) {
    throw std::invalid_argument("ExportedPolicy: observation has " + std::to_string(observation.size()) +
                                " entries, the network reads " + std::to_string(model_.obs_dim()));
  }
  for (nn::Index i = 0; i < z_.size(); ++i) z_[i] = observation[static_cast<std::size_t>(i)];
  if (rms_) {
    nn::MatrixView<float> zm(z_.data(), z_.size(), 1);
    rms_->normalise(zm, clip_);
  }
}

void ExportedPolicy::act(std::span<const float> observation, std::span<const double>, std::span<float> action) {
  normalise(observation);
  const auto mu = nn::mean_action(model_, ws_, z_);
  for (nn::Index i = 0; i < mu.size(); ++i) action[static_cast<std::size_t>(i)] = mu[i];
}

double ExportedPolicy::value(std::span<const float> observation) {
  normalise(observation);
  return static_cast<double>(nn::value(model_, ws_, z_));
}

// ---------------------------------------------------------------------------------------------- HjDefender

HjDefender::HjDefender(hj::ValueFunctionSource& vf_1v1, double flat_gradient)
    : vf_(vf_1v1), flat_gradient_(flat_gradient) {
  if (vf_.state_dim() != 4) {
    throw std::invalid_argument("HjDefender: value function \"" + vf_.info().name + "\" has " +
                                std::to_string(vf_.state_dim()) + " dimensions, expected sig_1v1's 4 (xA, yA, xD, yD)");
  }
}

void HjDefender::act(std::span<const float>, std::span<const double> state, std::span<float> action) {
  vf_.query(state.first(4), {}, result_);
  const double gx = result_.gradients[2], gy = result_.gradients[3];
  const double norm = std::hypot(gx, gy);
  if (norm >= flat_gradient_) {
    // The defender maximises V: move along grad_D V at full speed (the disk's boundary).
    action[0] = static_cast<float>(gx / norm);
    action[1] = static_cast<float>(gy / norm);
    ++gradient_steps_;
    return;
  }
  const double dx = state[0] - state[2], dy = state[1] - state[3];
  const double dist = std::hypot(dx, dy);
  action[0] = dist > 0 ? static_cast<float>(dx / dist) : 0.0f;
  action[1] = dist > 0 ? static_cast<float>(dy / dist) : 0.0f;
  ++pursuit_steps_;
}

void StandingDefender::act(std::span<const float>, std::span<const double>, std::span<float> action) {
  for (float& a : action) a = 0.0f;
}

// ---------------------------------------------------------------------------------------------- resolver

sim::ValueFunctionResolver directory_resolver(const fs::path& dir) {
  struct Shared {
    std::mutex mutex;
    std::map<std::string, std::shared_ptr<const hj::ValueFunction>> loaded;
  };
  auto shared = std::make_shared<Shared>();
  return [shared, dir](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    std::lock_guard lock(shared->mutex);
    auto& slot = shared->loaded[name];
    if (!slot) {
      const fs::path stem = dir / name;
      if (!fs::exists(stem.string() + ".npy") || !fs::exists(stem.string() + ".json")) {
        shared->loaded.erase(name);
        throw std::runtime_error("value function \"" + name + "\" not found (" + stem.string() +
                                 ".{npy,json}): solve it with `hjarl-solver solve -c CONFIG` (configs/sig_game.yaml for "
                                 "sig_*, configs/quadrotor.yaml for quadrotor_level*) or pass --value-functions DIR");
      }
      slot = std::make_shared<const hj::ValueFunction>(hj::load_value_function(stem));
    }
    return std::make_shared<hj::LocalValueFunction>(*slot);
  };
}

}  // namespace hjarl::eval
