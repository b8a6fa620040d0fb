#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "eval_test_support.hpp"
#include "hjarl/common/sha256.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/nn/serialisation.hpp"

using namespace hjarl;
using namespace hjarl::eval;

namespace {

nn::ActorCritic<float> random_model(int obs_dim, int act_dim, unsigned seed) {
  nn::ActorCritic<float> m({obs_dim, act_dim, {5}, {4}, nn::Activation::tanh});
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 0.5f);
  for (auto& p : m.parameters()) p = n(rng);
  return m;
}

void write_bytes(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// A policy folder laid out as worker::export_policy writes it.
std::filesystem::path write_policy(const std::string& name, const nn::ActorCritic<float>& model,
                                   const rl::RunningMeanStd* rms, double clip) {
  const auto dir = test::fresh_dir(name);
  write_bytes(dir / "policy.hjnn", nn::save_parameters(model));
  if (rms) write_bytes(dir / "observation_normalizer.hjnn", rl::save_running_mean_std(*rms));
  nlohmann::json m = {{"format", "hjarl-policy"}, {"format_version", 1}, {"run", "t"}, {"algorithm", "hjarl"},
                      {"task", "reach_avoid_sig"}, {"observation_names", {"xA", "yA", "xD", "yD"}},
                      {"action_names", {"vx", "vy"}}, {"parameters", "policy.hjnn"},
                      {"observation_normalizer", rms ? nlohmann::json("observation_normalizer.hjnn") : nlohmann::json(nullptr)},
                      {"observation_clip", clip}};
  std::ofstream(dir / "manifest.json") << m.dump(2);
  return dir;
}

std::string error_of(const std::filesystem::path& dir) {
  try {
    ExportedPolicy::load(dir);
  } catch (const PolicyError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// The exported policy acts with mu(z), z = clip((obs - mean) / sqrt(var + 1e-8), -clip, clip), normalised by hand here.
TEST(ExportedPolicy, LoadsAFolderAndActsWithTheMeanOfTheNormalisedObservation) {
  const auto model = random_model(4, 2, 5);
  rl::RunningMeanStd rms(4);
  Eigen::MatrixXd batch(4, 3);
  batch << 0.1, 0.5, -0.3, 0.2, 0.2, 0.2, -1, 1, 3, 0.4, 0.8, 0.0;
  rms.update(batch);
  const double clip = 1.5;
  const auto dir = write_policy("policy_ok", model, &rms, clip);
  ExportedPolicy policy = ExportedPolicy::load(dir);
  EXPECT_EQ(policy.task(), "reach_avoid_sig");
  const std::vector<float> obs{0.7f, -0.2f, 0.3f, 5.0f};  // the last entry is clipped after normalising
  nn::Vector<float> z(4);
  for (int i = 0; i < 4; ++i) {
    const double zi = (obs[static_cast<std::size_t>(i)] - rms.mean()[i]) / std::sqrt(rms.var(i) + 1e-8);
    z[i] = static_cast<float>(std::clamp(zi, -clip, clip));
  }
  EXPECT_EQ(z[3], 1.5f);
  nn::ActorCriticWorkspace<float> ws(model, 1);
  const auto mu = nn::mean_action(model, ws, z);
  std::vector<float> action(2);
  policy.act(obs, {}, action);
  EXPECT_FLOAT_EQ(action[0], mu[0]);
  EXPECT_FLOAT_EQ(action[1], mu[1]);
  EXPECT_FLOAT_EQ(static_cast<float>(policy.value(obs)), nn::value(model, ws, z));
}

TEST(ExportedPolicy, WithoutANormaliserTheRawObservationGoesIn) {
  const auto model = random_model(4, 2, 6);
  ExportedPolicy policy = ExportedPolicy::load(write_policy("policy_raw", model, nullptr, 10.0));
  const std::vector<float> obs{0.1f, 0.2f, -0.3f, 0.4f};
  nn::Vector<float> z(4);
  for (int i = 0; i < 4; ++i) z[i] = obs[static_cast<std::size_t>(i)];
  nn::ActorCriticWorkspace<float> ws(model, 1);
  const auto mu = nn::mean_action(model, ws, z);
  std::vector<float> action(2);
  policy.act(obs, {}, action);
  EXPECT_FLOAT_EQ(action[0], mu[0]);
  EXPECT_FLOAT_EQ(action[1], mu[1]);
}

TEST(ExportedPolicy, BadFoldersAreRefusedNamingTheFile) {
  const auto model = random_model(4, 2, 7);
  EXPECT_NE(error_of("/nonexistent/policy").find("/nonexistent/policy"), std::string::npos);
  const auto empty = test::fresh_dir("policy_empty");
  EXPECT_NE(error_of(empty).find("manifest.json"), std::string::npos);

  auto dir = write_policy("policy_corrupt", model, nullptr, 10.0);
  auto bytes = nn::save_parameters(model);
  bytes[40] ^= 0x5A;
  write_bytes(dir / "policy.hjnn", bytes);
  EXPECT_NE(error_of(dir).find("policy.hjnn"), std::string::npos) << error_of(dir);

  dir = write_policy("policy_dims", random_model(3, 2, 8), nullptr, 10.0);  // manifest names 4 observations
  EXPECT_NE(error_of(dir).find("observation_names"), std::string::npos) << error_of(dir);

  dir = write_policy("policy_format", model, nullptr, 10.0);
  std::ofstream(dir / "manifest.json") << R"({"format": "something-else", "format_version": 1, "parameters": "policy.hjnn"})";
  EXPECT_NE(error_of(dir).find("hjarl-policy"), std::string::npos) << error_of(dir);
}

// The manifest records the SHA-256 of each file: a valid policy.hjnn of another network (same shape, intact
// checksum) is refused, the recorded one accepted.
TEST(ExportedPolicy, AFileThatDoesNotMatchTheManifestHashIsRefused) {
  const auto model = random_model(4, 2, 7), other = random_model(4, 2, 8);
  const auto dir = write_policy("policy_hash", model, nullptr, 10.0);
  auto m = nlohmann::json::parse(std::ifstream(dir / "manifest.json"));
  const auto bytes = nn::save_parameters(model);
  m["parameters_sha256"] = sha256_hex(bytes.data(), bytes.size());
  std::ofstream(dir / "manifest.json") << m.dump(2);
  EXPECT_EQ(error_of(dir), "");
  write_bytes(dir / "policy.hjnn", nn::save_parameters(other));
  const auto error = error_of(dir);
  EXPECT_NE(error.find("parameters_sha256"), std::string::npos) << error;
  EXPECT_NE(error.find("policy.hjnn"), std::string::npos) << error;
}

// d* = vD grad_D V / |grad_D V|: the value function's own worst-case disturbance (the defender maximises), which the
// solver library derives from the system model independently of HjDefender's arithmetic.
TEST(HjDefender, ActsAlongTheDefenderGradientAtFullSpeed) {
  hj::LocalValueFunction vf(test::sig_1v1()), reference(test::sig_1v1());
  HjDefender defender(vf);
  hj::ValueQueryOptions with_d;
  with_d.worst_disturbance = true;
  hj::ValueQueryResult q;
  int checked = 0;
  for (const std::array<double, 4> s : {std::array<double, 4>{0.2, 0.4, 0.5, 0.0}, {-0.3, 0.5, 0.2, -0.1},
                                        {0.1, -0.6, 0.4, 0.0}, {0.9, 0.6, 0.7, 0.1}, {0.3, 0.2, 0.5, 0.25}}) {
    reference.query(s, with_d, q);
    const double gn = std::hypot(q.gradients[2], q.gradients[3]);
    if (gn < 1e-2) continue;  // flat: the pursuit fallback (tested below)
    std::vector<float> a(2);
    defender.act({}, s, a);
    EXPECT_NEAR(std::hypot(a[0], a[1]), 1.0, 1e-6);
    EXPECT_NEAR(1.5 * a[0], q.worst_disturbances[0], 1e-4);
    EXPECT_NEAR(1.5 * a[1], q.worst_disturbances[1], 1e-4);
    ++checked;
  }
  EXPECT_GE(checked, 3);
  EXPECT_EQ(defender.gradient_steps(), checked);
}

TEST(HjDefender, PursuesTheAttackerWhereTheGradientIsFlat) {
  hj::LocalValueFunction vf(test::sig_1v1());
  HjDefender defender(vf, /*flat_gradient=*/1e30);  // everything counts as flat
  std::vector<float> a(2);
  defender.act({}, std::vector<double>{0.4, 0.7, 0.1, 0.3}, a);
  EXPECT_NEAR(a[0], 0.6, 1e-6);
  EXPECT_NEAR(a[1], 0.8, 1e-6);
  EXPECT_EQ(defender.pursuit_steps(), 1);
}

TEST(StandingDefender, ActsZero) {
  StandingDefender d;
  std::vector<float> a{0.3f, -0.2f};
  d.act({}, {}, a);
  EXPECT_EQ(a, (std::vector<float>{0.0f, 0.0f}));
}

TEST(DirectoryResolver, LoadsSavedFilesAndNamesMissingOnes) {
  const auto dir = test::fresh_dir("resolver");
  hj::save_value_function(test::sig_1v0(), dir);
  auto resolve = directory_resolver(dir);
  const auto source = resolve("sig_1v0");
  ASSERT_TRUE(source);
  EXPECT_EQ(source->state_dim(), 2);
  try {
    resolve("sig_1v1");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "sig_1v1").string()), std::string::npos) << e.what();
  }
}
