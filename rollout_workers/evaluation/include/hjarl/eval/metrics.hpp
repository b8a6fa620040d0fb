#pragma once
// The numbers of an evaluation, written out so a reader can check them by hand.
#include <cstdint>
#include <span>
#include <vector>

namespace hjarl::eval {

// ROC AUC of `scores` separating positives (labels[i] true) from negatives: the Mann-Whitney rank statistic
//   AUC = (R_+ - n_+ (n_+ + 1) / 2) / (n_+ n_-),
// R_+ the sum of the positives' ranks among all scores (1-based, ascending), tied scores sharing the mean of
// their ranks; equivalently P(score of a random positive > score of a random negative) + P(tie) / 2.
// 1: every positive scores above every negative; 0.5: no separation (e.g. a constant score); NaN when either
// class is empty. Throws std::invalid_argument on a size mismatch or a NaN score.
double roc_auc(std::span<const double> scores, const std::vector<bool>& labels);

// Population mean and standard deviation (divide by n, as numpy's default and the paper's table); NaN for n = 0.
struct MeanStd {
  double mean = 0.0, std = 0.0;
  std::int64_t n = 0;
};
MeanStd mean_std(std::span<const double> values);

// A predicted label (e.g. "HJ says the defender wins") against an observed one ("the defender captured"):
//   precision = |observed and predicted| / |observed|, recall = |observed and predicted| / |predicted|,
//   agreement = fraction of items where the two are equal. NaN where a denominator is 0.
struct BinaryAgreement {
  std::int64_t both = 0, observed_only = 0, predicted_only = 0, neither = 0;
  double precision() const;
  double recall() const;
  double agreement() const;
};
BinaryAgreement binary_agreement(const std::vector<bool>& observed, const std::vector<bool>& predicted);

}  // namespace hjarl::eval
