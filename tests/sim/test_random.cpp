// Random streams: the published SplitMix64 and xoshiro256** outputs, stream independence, reproducibility.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "hjarl/sim/random.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"

namespace hjarl::sim {
namespace {

TEST(Random, SplitMix64MatchesTheReferenceOutputs) {
  // Reference: splitmix64.c (Vigna) from state 0: 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4, 0x06c45d188009454f.
  std::uint64_t s = 0;
  EXPECT_EQ(splitmix64(s), 0xe220a8397b1dcdafull);
  EXPECT_EQ(splitmix64(s), 0x6e789e6aa1b965f4ull);
  EXPECT_EQ(splitmix64(s), 0x06c45d188009454full);
}

TEST(Random, XoshiroFirstOutputIsTheStarStarScrambleOfTheSeededState) {
  // xoshiro256**: result = rotl(s1 * 5, 7) * 9 with s seeded by four SplitMix64 outputs.
  RandomStream r(0);
  const std::uint64_t s1 = 0x6e789e6aa1b965f4ull * 5;
  const std::uint64_t expected = ((s1 << 7) | (s1 >> 57)) * 9;
  EXPECT_EQ(r.next(), expected);
}

TEST(Random, UniformIsInRangeWithTheRightMean) {
  RandomStream r(42);
  double sum = 0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / kN, 0.5, 4 * std::sqrt(1.0 / 12 / kN));
}

TEST(Random, StreamsOfOneRunAreDistinctAndReproducible) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t k = 0; k < 16; ++k) {
    RandomStream a = RandomStream::for_stream(123, k), b = RandomStream::for_stream(123, k);
    for (int i = 0; i < 1000; ++i) {
      const auto x = a.next();
      ASSERT_EQ(x, b.next());
      EXPECT_TRUE(seen.insert(x).second) << "stream " << k << " repeats a draw of another stream";
    }
  }
  // Stream k is stream 0 after k jumps: streams of another run seed differ.
  RandomStream base(123);
  base.jump();
  base.jump();
  EXPECT_EQ(base, RandomStream::for_stream(123, 2));
  EXPECT_FALSE(RandomStream::for_stream(124, 2) == RandomStream::for_stream(123, 2));
}

TEST(Random, ParallelEnvironmentsStartDifferentlyFromOneRunSeed) {
  // The authors' bug: every environment reseeded with the same counter replayed the same starts.
  std::set<std::vector<float>> starts;
  for (std::uint64_t env_index = 0; env_index < 8; ++env_index) {
    ReachAvoidSig env;
    RandomStream rng = RandomStream::for_stream(2024, env_index);
    std::vector<float> obs(4);
    env.reset(rng, obs);
    EXPECT_TRUE(starts.insert(obs).second) << "env " << env_index;
  }
}

}  // namespace
}  // namespace hjarl::sim
