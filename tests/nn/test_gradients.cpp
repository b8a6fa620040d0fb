// Every analytic gradient of hjarl_nn against central finite differences, in double:
// MLP parameters and inputs (tanh and relu, several depths), the Gaussian log-probability w.r.t. the mean and
// the log-std, the entropy, the value loss, and the whole actor-critic under a PPO-shaped loss.
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/nn/losses.hpp"
#include "hjarl/nn/mlp.hpp"

namespace hjarl::nn {
namespace {

using Mat = Matrix<double>;
using Vec = Vector<double>;

// Central difference (f(x + h) - f(x - h)) / 2h of a scalar function of x[i]: error O(h^2 f''') + O(eps/h).
double central_difference(double* x, const std::function<double()>& f, double h = 1e-6) {
  const double saved = *x;
  *x = saved + h;
  const double up = f();
  *x = saved - h;
  const double down = f();
  *x = saved;
  return (up - down) / (2 * h);
}

// |analytic - numeric| within tol relative to max(1, |numeric|).
void expect_close(double analytic, double numeric, double tol, const std::string& what) {
  EXPECT_NEAR(analytic, numeric, tol * std::max(1.0, std::abs(numeric))) << what;
}

Mat random_matrix(Index rows, Index cols, std::mt19937_64& rng, double scale = 1.0) {
  Mat m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = scale * standard_normal(rng);
  return m;
}

struct MlpCase {
  std::vector<Index> widths;
  Activation activation;
};

class MlpGradient : public ::testing::TestWithParam<MlpCase> {};

TEST_P(MlpGradient, ParametersAndInputsMatchCentralDifferences) {
  const MlpLayout layout({GetParam().widths, GetParam().activation});
  std::mt19937_64 rng(7);
  // Random (not orthogonal-init) parameters: non-zero biases keep relu's pre-activations away from the kink.
  Vec theta = random_matrix(layout.num_parameters(), 1, rng, 0.7);
  const Index n = 5;
  Mat x = random_matrix(layout.input_dim(), n, rng);
  const Mat w = random_matrix(layout.output_dim(), n, rng);  // L = sum(w .* y): dL/dy = w

  MlpWorkspace<double> ws(layout, 8);
  const auto loss = [&] {
    mlp_forward(layout, theta.data(), ws, x);
    return (ws.output().array() * w.array()).sum();
  };
  loss();
  Vec grad(layout.num_parameters());
  mlp_backward(layout, theta.data(), ws, w, grad.data(), /*input_gradient=*/true);
  const Mat dx = ws.input_gradient();

  for (Index k = 0; k < theta.size(); ++k) {
    expect_close(grad[k], central_difference(&theta[k], loss), 1e-7, "theta[" + std::to_string(k) + "]");
  }
  for (Index k = 0; k < x.size(); ++k) {
    expect_close(dx.data()[k], central_difference(&x.data()[k], loss), 1e-7, "x[" + std::to_string(k) + "]");
  }
}

INSTANTIATE_TEST_SUITE_P(Architectures, MlpGradient,
                         ::testing::Values(MlpCase{{3, 2}, Activation::tanh},  // one affine layer
                                           MlpCase{{4, 6, 3}, Activation::tanh},
                                           MlpCase{{5, 7, 6, 2}, Activation::tanh},
                                           MlpCase{{2, 3, 4, 5, 1}, Activation::tanh},
                                           MlpCase{{4, 6, 3}, Activation::relu},
                                           MlpCase{{5, 7, 6, 2}, Activation::relu}));

TEST(GaussianGradient, LogProbWithRespectToMeanAndLogStd) {
  std::mt19937_64 rng(11);
  const Index act_dim = 3, n = 4;
  Mat mean = random_matrix(act_dim, n, rng);
  Vec log_std = random_matrix(act_dim, 1, rng, 0.5);
  const Mat actions = random_matrix(act_dim, n, rng, 1.5);
  const Vec c = random_matrix(n, 1, rng);  // L = sum_n c_n log pi(a_n)
  Vec log_prob(n);
  const auto loss = [&] {
    gaussian_log_prob(mean, log_std, actions, log_prob);
    return c.dot(log_prob);
  };
  Mat dmean(act_dim, n);
  Vec dlog_std(act_dim);
  gaussian_log_prob_backward(mean, log_std, actions, c, dmean, dlog_std);
  for (Index k = 0; k < mean.size(); ++k) {
    expect_close(dmean.data()[k], central_difference(&mean.data()[k], loss), 1e-7, "mean[" + std::to_string(k) + "]");
  }
  for (Index i = 0; i < act_dim; ++i) {
    expect_close(dlog_std[i], central_difference(&log_std[i], loss), 1e-7, "log_std[" + std::to_string(i) + "]");
  }
}

TEST(GaussianGradient, EntropyWithRespectToLogStd) {
  Vec log_std(3);
  log_std << -0.5, 0.0, 1.2;
  Vec dlog_std = Vec::Zero(3);
  gaussian_entropy_backward(1.0, dlog_std);
  for (Index i = 0; i < 3; ++i) {
    expect_close(dlog_std[i], central_difference(&log_std[i], [&] { return gaussian_entropy(log_std); }), 1e-8,
                 "log_std[" + std::to_string(i) + "]");
  }
}

TEST(ValueLossGradient, WithRespectToValues) {
  std::mt19937_64 rng(13);
  Vec values = random_matrix(6, 1, rng);
  const Vec returns = random_matrix(6, 1, rng);
  Vec dvalues(6), scratch(6);
  value_loss(values, returns, dvalues);
  for (Index k = 0; k < 6; ++k) {
    expect_close(dvalues[k], central_difference(&values[k], [&] { return value_loss(values, returns, scratch); }),
                 1e-8, "V[" + std::to_string(k) + "]");
  }
}

// The composition a PPO update uses: L = -sum_n c_n log pi(a_n | s_n) - beta H + sum_n d_n V(s_n), through
// the actor MLP, the log-std segment and the critic MLP of one flat theta.
TEST(ActorCriticGradient, WholeParameterVectorMatchesCentralDifferences) {
  ActorCriticSpec spec;
  spec.obs_dim = 3;
  spec.act_dim = 2;
  spec.actor_hidden = {5, 4};
  spec.critic_hidden = {6};
  ActorCritic<double> model(spec);
  std::mt19937_64 rng(17);
  orthogonal_init(model, rng, -0.3);
  // Move every parameter off its initial value so biases and the output layer matter too.
  model.parameters() += random_matrix(model.num_parameters(), 1, rng, 0.1);

  const Index n = 6;
  const Mat obs = random_matrix(spec.obs_dim, n, rng);
  const Mat actions = random_matrix(spec.act_dim, n, rng);
  const Vec c = random_matrix(n, 1, rng);
  const Vec d = random_matrix(n, 1, rng);
  const double beta = 0.05;
  ActorCriticWorkspace<double> ws(model, n);
  Vec log_prob(n);
  const auto loss = [&] {
    forward(model, ws, obs);
    gaussian_log_prob(ws.mean(), model.log_std(), actions, log_prob);
    return -c.dot(log_prob) - beta * gaussian_entropy(model.log_std()) + d.dot(ws.values());
  };
  loss();
  Mat dmean(spec.act_dim, n);
  Vec dlog_std(spec.act_dim);
  gaussian_log_prob_backward(ws.mean(), model.log_std(), actions, -c, dmean, dlog_std);
  gaussian_entropy_backward(-beta, dlog_std);
  Vec grad(model.num_parameters());
  backward(model, ws, dmean, dlog_std, d, grad);

  double* theta = model.parameters().data();
  for (Index k = 0; k < model.num_parameters(); ++k) {
    expect_close(grad[k], central_difference(&theta[k], loss), 1e-7, "theta[" + std::to_string(k) + "]");
  }
}

}  // namespace
}  // namespace hjarl::nn
