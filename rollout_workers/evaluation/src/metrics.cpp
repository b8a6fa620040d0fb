#include "hjarl/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace hjarl::eval {

double roc_auc(std::span<const double> scores, const std::vector<bool>& labels) {
  if (scores.size() != labels.size()) {
    throw std::invalid_argument("roc_auc: " + std::to_string(scores.size()) + " scores but " +
                                std::to_string(labels.size()) + " labels");
  }
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (std::isnan(scores[i])) throw std::invalid_argument("roc_auc: score " + std::to_string(i) + " is NaN");
  }
  const std::size_t n = scores.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] < scores[b]; });
  double rank_sum_positive = 0;
  std::int64_t n_pos = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && scores[order[j]] == scores[order[i]]) ++j;
    // Ranks i+1 .. j (1-based) are tied: each gets their mean.
    const double mean_rank = 0.5 * static_cast<double>(i + 1 + j);
    for (std::size_t k = i; k < j; ++k) {
      if (labels[order[k]]) {
        rank_sum_positive += mean_rank;
        ++n_pos;
      }
    }
    i = j;
  }
  const auto n_neg = static_cast<std::int64_t>(n) - n_pos;
  if (n_pos == 0 || n_neg == 0) return NAN;
  const double np = static_cast<double>(n_pos);
  return (rank_sum_positive - np * (np + 1) / 2) / (np * static_cast<double>(n_neg));
}

MeanStd mean_std(std::span<const double> values) {
  MeanStd out;
  out.n = static_cast<std::int64_t>(values.size());
  if (values.empty()) return {NAN, NAN, 0};
  double sum = 0;
  for (double v : values) sum += v;
  out.mean = sum / static_cast<double>(values.size());
  double ss = 0;
  for (double v : values) ss += (v - out.mean) * (v - out.mean);
  out.std = std::sqrt(ss / static_cast<double>(values.size()));
  return out;
}

namespace {
double ratio(std::int64_t a, std::int64_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : NAN; }
}  // namespace

double BinaryAgreement::precision() const { return ratio(both, both + observed_only); }
double BinaryAgreement::recall() const { return ratio(both, both + predicted_only); }
double BinaryAgreement::agreement() const {
  return ratio(both + neither, both + observed_only + predicted_only + neither);
}

BinaryAgreement binary_agreement(const std::vector<bool>& observed, const std::vector<bool>& predicted) {
  if (observed.size() != predicted.size()) {
    throw std::invalid_argument("binary_agreement: " + std::to_string(observed.size()) + " observed but " +
                                std::to_string(predicted.size()) + " predicted labels");
  }
  BinaryAgreement a;
  for (std::size_t i = 0; i < observed.size(); ++i) {
    if (observed[i] && predicted[i]) ++a.both;
    else if (observed[i]) ++a.observed_only;
    else if (predicted[i]) ++a.predicted_only;
    else ++a.neither;
  }
  return a;
}

}  // namespace hjarl::eval
