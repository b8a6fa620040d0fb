#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgcodecs.hpp>

#include "eval_test_support.hpp"
#include "hjarl/eval/critic_map.hpp"

using namespace hjarl;
using namespace hjarl::eval;

namespace {

CriticFunction hj_critic(hj::ValueFunctionSource& vf, double sign) {
  return [&vf, sign](std::span<const float> o) {
    hj::ValueQueryResult q;
    vf.query(std::vector<double>(o.begin(), o.end()), {}, q);
    return sign * q.values[0];
  };
}

CriticMapConfig config_at(double xd, double yd) {
  CriticMapConfig c;
  c.defender = {xd, yd};
  c.lattice = {-0.95, 1.9 / 20, 21};
  return c;
}

}  // namespace

// The labels are V_1v1 >= 0 (defender wins). A critic equal to V orders every defender-win state above every
// attacker-win state (AUC 1), -V the reverse (0), a constant separates nothing (0.5).
TEST(CriticMap, AucOfTheHjValueItsNegativeAndAConstant) {
  hj::LocalValueFunction vf(test::sig_1v1()), critic_vf(test::sig_1v1());
  const auto cfg = config_at(-0.5, -0.5);
  const auto plus = critic_map(hj_critic(critic_vf, 1.0), vf, cfg);
  const auto defender_wins = std::count(plus.hj_defender_wins.begin(), plus.hj_defender_wins.end(), true);
  ASSERT_GT(defender_wins, 50);
  ASSERT_LT(defender_wins, 21 * 21 - 50);
  EXPECT_DOUBLE_EQ(plus.auc, 1.0);
  EXPECT_DOUBLE_EQ(critic_map(hj_critic(critic_vf, -1.0), vf, cfg).auc, 0.0);
  EXPECT_DOUBLE_EQ(critic_map([](std::span<const float>) { return 3.0; }, vf, cfg).auc, 0.5);
}

// A tied critic (x_A rounded to quarters: whole columns tie) against the pairwise definition over the HJ labels.
TEST(CriticMap, AucOfATiedCriticMatchesCountingPairs) {
  hj::LocalValueFunction vf(test::sig_1v1());
  const auto r = critic_map([](std::span<const float> o) { return std::round(4.0 * o[0]) / 4.0; }, vf, config_at(0.5, 0.0));
  double wins = 0, pairs = 0;
  for (std::size_t i = 0; i < r.critic.size(); ++i) {
    for (std::size_t j = 0; j < r.critic.size(); ++j) {
      if (!r.hj_defender_wins[i] || r.hj_defender_wins[j]) continue;
      pairs += 1;
      wins += r.critic[i] > r.critic[j] ? 1.0 : r.critic[i] == r.critic[j] ? 0.5 : 0.0;
    }
  }
  ASSERT_GT(pairs, 0);
  EXPECT_NEAR(r.auc, wins / pairs, 1e-12);
  EXPECT_NEAR(to_json(r).at("auc").get<double>(), wins / pairs, 1e-12);
}

TEST(CriticMap, JsonAndFigure) {
  hj::LocalValueFunction vf(test::sig_1v1()), critic_vf(test::sig_1v1());
  auto cfg = config_at(0.5, 0.0);
  cfg.critic_name = "V_1v1";
  const auto r = critic_map(hj_critic(critic_vf, 1.0), vf, cfg);
  const auto j = to_json(r);
  EXPECT_EQ(j.at("states").get<int>(), 441);
  EXPECT_EQ(j.at("hj_defender_wins").get<int>() + j.at("hj_attacker_wins").get<int>(), 441);
  EXPECT_EQ(j.at("per_start").size(), 441u);
  // Row-major: entry j * 21 + i is attacker (lo + i step, lo + j step).
  EXPECT_NEAR(j.at("per_start").at(21 * 3 + 5).at(0).get<double>(), -0.95 + 5 * 0.095, 1e-12);
  EXPECT_NEAR(j.at("per_start").at(21 * 3 + 5).at(1).get<double>(), -0.95 + 3 * 0.095, 1e-12);
  const auto png = test::fresh_dir("critic_png") / "critic.png";
  write_critic_map_png(r, png);
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 800);
  EXPECT_EQ(img.rows, 700);
}
