#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hjarl/eval/metrics.hpp"

using namespace hjarl::eval;

// Pairwise definition: P(pos > neg) + P(pos == neg) / 2 over all positive-negative pairs.
static double brute_force_auc(const std::vector<double>& s, const std::vector<bool>& y) {
  double wins = 0;
  int pairs = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (!y[i] || y[j]) continue;
      ++pairs;
      wins += s[i] > s[j] ? 1.0 : s[i] == s[j] ? 0.5 : 0.0;
    }
  }
  return wins / pairs;
}

TEST(RocAuc, HandComputedExampleWithTies) {
  // Positives score 3, 2, 2; negatives 2, 1. Pairs (pos, neg): (3,2) 1, (3,1) 1, (2,2) 1/2, (2,1) 1, (2,2) 1/2,
  // (2,1) 1: total 5 of 6 pairs.
  const std::vector<double> s{3, 2, 2, 2, 1};
  const std::vector<bool> y{true, true, true, false, false};
  EXPECT_DOUBLE_EQ(roc_auc(s, y), 5.0 / 6.0);
  // Ranks: 1 -> 1, the three 2s -> 3 each, 3 -> 5; R+ = 5 + 3 + 3 = 11; (11 - 6) / 6.
}

TEST(RocAuc, PerfectReversedAndConstant) {
  const std::vector<double> s{0.1, 0.4, 0.35, 0.8};
  const std::vector<bool> y{false, true, false, true};
  EXPECT_DOUBLE_EQ(roc_auc(s, y), 1.0);
  const std::vector<double> neg{-0.1, -0.4, -0.35, -0.8};
  EXPECT_DOUBLE_EQ(roc_auc(neg, y), 0.0);
  const std::vector<double> flat(4, 7.0);
  EXPECT_DOUBLE_EQ(roc_auc(flat, y), 0.5);
}

TEST(RocAuc, MatchesThePairwiseDefinitionOnRandomTiedScores) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> score(0, 5);  // few distinct values: many ties
  std::bernoulli_distribution label(0.4);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> s;
    std::vector<bool> y;
    for (int i = 0; i < 50; ++i) {
      s.push_back(score(rng));
      y.push_back(label(rng));
    }
    y[0] = true;
    y[1] = false;
    EXPECT_NEAR(roc_auc(s, y), brute_force_auc(s, y), 1e-12);
  }
}

TEST(RocAuc, EmptyClassIsNanAndBadInputsThrow) {
  EXPECT_TRUE(std::isnan(roc_auc(std::vector<double>{1, 2}, {true, true})));
  EXPECT_THROW(roc_auc(std::vector<double>{1, 2}, {true}), std::invalid_argument);
  EXPECT_THROW(roc_auc(std::vector<double>{1, NAN}, {true, false}), std::invalid_argument);
}

TEST(MeanStd, PopulationStatistics) {
  const auto m = mean_std(std::vector<double>{2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_DOUBLE_EQ(m.std, 2.0);
  EXPECT_EQ(m.n, 8);
}

TEST(BinaryAgreement, PrecisionRecallAgreement) {
  //             observed  predicted
  // 0           1         1    both
  // 1           1         0    observed only
  // 2           0         1    predicted only
  // 3           1         1    both
  // 4           0         0    neither
  const auto a = binary_agreement({true, true, false, true, false}, {true, false, true, true, false});
  EXPECT_EQ(a.both, 2);
  EXPECT_EQ(a.observed_only, 1);
  EXPECT_EQ(a.predicted_only, 1);
  EXPECT_EQ(a.neither, 1);
  EXPECT_DOUBLE_EQ(a.precision(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(a.recall(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(a.agreement(), 3.0 / 5.0);
  EXPECT_TRUE(std::isnan(binary_agreement({false}, {false}).precision()));
}
