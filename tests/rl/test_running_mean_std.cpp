// Running statistics against a two-pass computation over the same samples (with a large offset, where the
// naive sum-of-squares form loses every digit), batch-size independence, merging, normalisation and the
// reward scaler against a direct computation of the discounted returns.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "hjarl/rl/running_mean_std.hpp"

namespace hjarl::rl {
namespace {

struct TwoPass {
  Eigen::VectorXd mean, var;
};
TwoPass two_pass(const Eigen::MatrixXd& x) {
  TwoPass out{x.rowwise().mean(), Eigen::VectorXd(x.rows())};
  for (Eigen::Index i = 0; i < x.rows(); ++i) out.var[i] = (x.row(i).array() - out.mean[i]).square().mean();
  return out;
}

Eigen::MatrixXd samples(int dims, int n, double offset, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd x(dims, n);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = offset + (1.0 + static_cast<double>(k % dims)) * normal(rng);
  return x;
}

TEST(RunningMeanStd, MatchesTwoPassWhateverTheBatching) {
  const Eigen::MatrixXd x = samples(3, 1000, 1e6, 1);  // std 1..3 on a mean of 1e6
  const TwoPass truth = two_pass(x);
  for (int batch : {1, 7, 64, 1000}) {
    RunningMeanStd rms(3);
    for (int start = 0; start < 1000; start += batch) rms.update(x.middleCols(start, std::min(batch, 1000 - start)));
    EXPECT_EQ(rms.count(), 1000);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(rms.mean()[i], truth.mean[i], 1e-9 * 1e6) << "batch " << batch;
      EXPECT_NEAR(rms.var(i), truth.var[i], 1e-8 * truth.var[i]) << "batch " << batch;
    }
  }
}

TEST(RunningMeanStd, MergingTwoHalvesEqualsTheWhole) {
  const Eigen::MatrixXd x = samples(2, 301, 5.0, 2);
  RunningMeanStd a(2), b(2), whole(2);
  a.update(x.leftCols(120));
  b.update(x.rightCols(181));
  whole.update(x);
  a.merge(b);
  const TwoPass truth = two_pass(x);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(a.mean()[i], truth.mean[i], 1e-12);
    EXPECT_NEAR(a.var(i), truth.var[i], 1e-12);
    EXPECT_NEAR(a.var(i), whole.var(i), 1e-12);
  }
  RunningMeanStd empty(2);
  a.merge(empty);  // merging nothing changes nothing
  EXPECT_EQ(a.count(), 301);
}

TEST(RunningMeanStd, NormalisesAndClips) {
  Eigen::MatrixXd x(1, 4);
  x << 1.0, 3.0, 1.0, 3.0;  // mean 2, population var 1
  RunningMeanStd rms(1);
  rms.update(x);
  Eigen::MatrixXf y(1, 3);
  y << 2.0f, 4.0f, 1000.0f;
  rms.normalise(y, 10.0, 0.0);
  EXPECT_FLOAT_EQ(y(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(y(0, 1), 2.0f);
  EXPECT_FLOAT_EQ(y(0, 2), 10.0f);  // clipped
}

TEST(RewardScaler, DividesByTheStdOfTheDiscountedReturns) {
  const double gamma = 0.9;
  RewardScaler scaler(2, gamma);
  const double r[4][2] = {{1.0, -0.5}, {0.5, 2.0}, {-1.0, 0.0}, {2.0, 1.0}};
  const std::uint8_t ended[4][2] = {{0, 0}, {1, 0}, {0, 0}, {0, 0}};  // env 0's episode ends at step 1
  std::vector<double> all_returns;
  double g[2] = {0, 0};
  for (int t = 0; t < 4; ++t) {
    Eigen::Vector2d rewards(r[t][0], r[t][1]);
    std::vector<std::uint8_t> flags{ended[t][0], ended[t][1]};
    scaler.scale(rewards, flags, 0.0);
    // Direct: G <- gamma G + r per env, population variance of every G seen so far.
    for (int e = 0; e < 2; ++e) {
      g[e] = gamma * g[e] + r[t][e];
      all_returns.push_back(g[e]);
    }
    double mean = 0, var = 0;
    for (double v : all_returns) mean += v;
    mean /= static_cast<double>(all_returns.size());
    for (double v : all_returns) var += (v - mean) * (v - mean);
    var /= static_cast<double>(all_returns.size());
    for (int e = 0; e < 2; ++e) {
      EXPECT_NEAR(rewards[e], r[t][e] / std::sqrt(var), 1e-12) << "step " << t << " env " << e;
      if (ended[t][e]) g[e] = 0;
    }
  }
}

}  // namespace
}  // namespace hjarl::rl

namespace hjarl::rl {
namespace {

TEST(RunningMeanStdBytes, RoundTripBitExactlyAndRejectCorruption) {
  const Eigen::MatrixXd x = samples(4, 50, 3.0, 7);
  RunningMeanStd rms(4);
  rms.update(x);
  const nn::Bytes bytes = save_running_mean_std(rms);
  const RunningMeanStd back = load_running_mean_std(bytes);
  EXPECT_EQ(back.count(), rms.count());
  EXPECT_EQ(back.mean(), rms.mean());  // exact
  EXPECT_EQ(back.m2(), rms.m2());
  for (std::size_t k = 0; k < bytes.size(); ++k) {
    nn::Bytes bad = bytes;
    bad[k] ^= 0x04;
    EXPECT_THROW(load_running_mean_std(bad), nn::SerialisationError) << "byte " << k;
  }
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    EXPECT_THROW(load_running_mean_std(nn::ByteView(bytes).first(length)), nn::SerialisationError) << length;
  }
  // Another kind of buffer is refused by name.
  nn::Adam<float> adam(3);
  try {
    load_running_mean_std(nn::save_adam_state(adam));
    ADD_FAILURE() << "accepted Adam state as running statistics";
  } catch (const nn::SerialisationError& e) {
    EXPECT_EQ(e.problem(), nn::SerialisationProblem::wrong_kind) << e.what();
  }
}

}  // namespace
}  // namespace hjarl::rl
