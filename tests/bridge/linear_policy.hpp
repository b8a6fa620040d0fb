#pragma once
// An exported policy (`hjarl train`'s folder layout: manifest.json, policy.hjnn, observation_normalizer.hjnn)
// whose action is known by hand: no hidden layer, mu = 0.5 zA_y - 0.5 zD_y + bias with z = (x - 0.2) / 2
// (normaliser mean 0.2, variance 4 in every entry).
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "hjarl/nn/serialisation.hpp"
#include "hjarl/rl/running_mean_std.hpp"

namespace hjarl::testing {

inline double linear_policy_action(double yA, double yD, double bias) {
  return 0.5 * (yA - 0.2) / 2.0 - 0.5 * (yD - 0.2) / 2.0 + bias;
}

inline nlohmann::json write_linear_policy(const std::filesystem::path& dir, float bias) {
  std::filesystem::create_directories(dir);
  nn::ActorCriticSpec spec;
  spec.obs_dim = 6;
  spec.act_dim = 1;
  spec.actor_hidden = {};
  spec.critic_hidden = {4};
  nn::ActorCritic<float> model(spec);
  auto theta = model.parameters();
  theta.setZero();
  theta[1] = 0.5f;   // W(0, 1): yA (column-major 1 x 6)
  theta[4] = -0.5f;  // W(0, 4): yD
  theta[6] = bias;   // b
  const auto write = [&](const std::filesystem::path& p, const nn::Bytes& b) {
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  };
  write(dir / "policy.hjnn", nn::save_parameters(model));
  rl::RunningMeanStd rms(6);
  rms.set_state(10.0, Eigen::VectorXd::Constant(6, 0.2), Eigen::VectorXd::Constant(6, 40.0));  // var 4
  write(dir / "observation_normalizer.hjnn", rl::save_running_mean_std(rms));
  nlohmann::json manifest = {{"format", "hjarl-policy"}, {"format_version", 1}, {"task", "reach_avoid_dubins"},
                             {"algorithm", "hjarl"}, {"policy_version", 7},
                             {"observation_names", {"xA", "yA", "thA", "xD", "yD", "thD"}},
                             {"action_names", {"turn_D"}}, {"action_low", {-1.0}}, {"action_high", {1.0}},
                             {"parameters", "policy.hjnn"}, {"observation_normalizer", "observation_normalizer.hjnn"},
                             {"observation_clip", 10.0}};
  std::ofstream(dir / "manifest.json") << manifest.dump();
  return manifest;
}

}  // namespace hjarl::testing
