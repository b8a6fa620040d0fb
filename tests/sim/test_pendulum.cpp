// Pendulum-v1 against Gymnasium's equations computed by hand (python float64, gymnasium/envs/classic_control/
// pendulum.py step by step): th = 1, thdot = 0.5, actions 1.5, -3 (clipped to -2), 0.25.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hjarl/sim/pendulum.hpp"

namespace hjarl::sim {
namespace {

TEST(Pendulum, MatchesHandComputedGymnasiumSteps) {
  Pendulum env;
  RandomStream rng(1);
  std::vector<float> obs(3);
  env.reset(rng, obs);
  const std::vector<double> start{1.0, 0.5};
  env.set_state(start, obs);
  struct Expected {
    float action;
    double reward, th, thdot;
  };
  const Expected steps[] = {{1.5f, -1.02725, 1.0678051619302962, 1.3561032386059226},
                            {-3.0f, -1.3281094632207342, 1.1534657462597302, 1.713211686588682},
                            {0.25f, -1.62405515610092, 1.275282861944184, 2.436342313689078}};
  for (const auto& e : steps) {
    const float a[1] = {e.action};
    const auto r = env.step(a, obs);
    EXPECT_NEAR(r.reward, e.reward, 1e-12);
    EXPECT_NEAR(env.state()[0], e.th, 1e-12);
    EXPECT_NEAR(env.state()[1], e.thdot, 1e-12);
    EXPECT_FLOAT_EQ(obs[0], static_cast<float>(std::cos(e.th)));
    EXPECT_FLOAT_EQ(obs[1], static_cast<float>(std::sin(e.th)));
    EXPECT_FLOAT_EQ(obs[2], static_cast<float>(e.thdot));
    EXPECT_FALSE(r.terminated || r.truncated);
  }
}

TEST(Pendulum, SpeedIsClippedAtEightAndTheAngleIsNotWrapped) {
  Pendulum env;
  RandomStream rng(2);
  std::vector<float> obs(3);
  env.reset(rng, obs);
  env.set_state(std::vector<double>{3.0, 7.9}, obs);
  const float a[1] = {2.0f};
  env.step(a, obs);  // unclipped thdot would be 8.3058
  EXPECT_EQ(env.state()[1], 8.0);
  EXPECT_DOUBLE_EQ(env.state()[0], 3.0 + 8.0 * 0.05);  // 3.4 > pi: Gymnasium keeps th unwrapped
}

TEST(Pendulum, ResetDrawsFromGymnasiumsBoxAndTruncatesAt200) {
  Pendulum env;
  RandomStream rng(3);
  std::vector<float> obs(3);
  for (int e = 0; e < 200; ++e) {
    env.reset(rng, obs);
    EXPECT_LE(std::fabs(env.state()[0]), M_PI);
    EXPECT_LE(std::fabs(env.state()[1]), 1.0);
  }
  const float a[1] = {0.0f};
  for (int t = 1; t <= 200; ++t) {
    const auto r = env.step(a, obs);
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(r.truncated, t == 200);
  }
}

}  // namespace
}  // namespace hjarl::sim
