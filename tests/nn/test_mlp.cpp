// MLP forward pass against hand computation, the parameter layout, batch independence, smaller batches in a
// larger workspace, and argument validation.
#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/nn/mlp.hpp"

namespace hjarl::nn {
namespace {

TEST(MlpLayout, ParameterCountsAndOffsetsFollowTheDocumentedOrder) {
  const MlpLayout layout({{3, 4, 2}, Activation::tanh});
  EXPECT_EQ(layout.num_layers(), 2);
  // W_0 (4x3) at 0, b_0 (4) at 12, W_1 (2x4) at 16, b_1 (2) at 24: 26 in all.
  EXPECT_EQ(layout.weight_offset(0), 0);
  EXPECT_EQ(layout.bias_offset(0), 12);
  EXPECT_EQ(layout.weight_offset(1), 16);
  EXPECT_EQ(layout.bias_offset(1), 24);
  EXPECT_EQ(layout.num_parameters(), 26);

  ActorCriticSpec spec;
  spec.obs_dim = 4;
  spec.act_dim = 2;
  ActorCritic<float> model(spec);
  // CleanRL's 64-64 agent on a 4-dim observation, 2 actions: actor 4*64+64 + 64*64+64 + 64*2+2 = 4610,
  // log_std 2, critic 4*64+64 + 64*64+64 + 64+1 = 4545.
  EXPECT_EQ(model.actor().num_parameters(), 4610);
  EXPECT_EQ(model.log_std_offset(), 4610);
  EXPECT_EQ(model.critic_offset(), 4612);
  EXPECT_EQ(model.num_parameters(), 4612 + 4545);
}

TEST(Mlp, ForwardMatchesAHandComputation) {
  // 2 -> 2 (tanh) -> 1 with W_0 = [[1, 2], [-1, 0.5]], b_0 = [0.1, -0.2], W_1 = [3, -2], b_1 = 0.5.
  const MlpLayout layout({{2, 2, 1}, Activation::tanh});
  std::vector<double> theta(static_cast<std::size_t>(layout.num_parameters()));
  // column-major W_0: (0,0), (1,0), (0,1), (1,1)
  const double values[] = {1, -1, 2, 0.5, 0.1, -0.2, 3, -2, 0.5};
  std::copy(std::begin(values), std::end(values), theta.begin());
  MlpWorkspace<double> ws(layout, 2);
  Matrix<double> x(2, 2);
  x << 0.3, -1.0,   // sample 0 = (0.3, 0.7), sample 1 = (-1.0, 2.0)
      0.7, 2.0;
  mlp_forward(layout, theta.data(), ws, x);
  // sample 0: z = (0.3 + 1.4 + 0.1, -0.3 + 0.35 - 0.2) = (1.8, -0.15)
  const double y0 = 3 * std::tanh(1.8) - 2 * std::tanh(-0.15) + 0.5;
  // sample 1: z = (-1 + 4 + 0.1, 1 + 1 - 0.2) = (3.1, 1.8)
  const double y1 = 3 * std::tanh(3.1) - 2 * std::tanh(1.8) + 0.5;
  ASSERT_EQ(ws.output().rows(), 1);
  ASSERT_EQ(ws.output().cols(), 2);
  EXPECT_NEAR(ws.output()(0, 0), y0, 1e-14);
  EXPECT_NEAR(ws.output()(0, 1), y1, 1e-14);

  const MlpLayout relu({{2, 2, 1}, Activation::relu});
  mlp_forward(relu, theta.data(), ws, x);
  EXPECT_NEAR(ws.output()(0, 0), 3 * 1.8 - 2 * 0.0 + 0.5, 1e-14);  // relu(-0.15) = 0
  EXPECT_NEAR(ws.output()(0, 1), 3 * 3.1 - 2 * 1.8 + 0.5, 1e-14);
}

TEST(Mlp, EachColumnIsAnIndependentSampleAndSmallerBatchesReuseTheWorkspace) {
  ActorCriticSpec spec;
  spec.obs_dim = 6;
  spec.act_dim = 2;
  ActorCritic<float> model(spec);
  std::mt19937_64 rng(3);
  orthogonal_init(model, rng);
  model.parameters().array() += 0.01f;  // non-zero biases and output layer
  Matrix<float> obs = Matrix<float>::Random(6, 64);
  ActorCriticWorkspace<float> batch_ws(model, 64), single_ws(model, 1);
  forward(model, batch_ws, obs.leftCols(37));  // a partial last minibatch
  ASSERT_EQ(batch_ws.mean().cols(), 37);
  ASSERT_EQ(batch_ws.values().size(), 37);
  for (Index n = 0; n < 37; ++n) {
    const Vector<float> o = obs.col(n);
    const Vector<float> mu = mean_action(model, single_ws, o);
    // Batched GEMM and single-column GEMV may sum in different orders: float rounding only.
    EXPECT_LT((batch_ws.mean().col(n) - mu).cwiseAbs().maxCoeff(), 1e-5f) << n;
    EXPECT_NEAR(batch_ws.values()[n], value(model, single_ws, o), 1e-5f) << n;
  }
}

TEST(Mlp, RejectsWrongShapes) {
  EXPECT_THROW(MlpLayout({{3}, Activation::tanh}), std::invalid_argument);
  EXPECT_THROW(MlpLayout({{3, 0, 2}, Activation::tanh}), std::invalid_argument);
  const MlpLayout layout({{3, 4, 2}, Activation::tanh});
  std::vector<double> theta(static_cast<std::size_t>(layout.num_parameters()), 0.1);
  MlpWorkspace<double> ws(layout, 4);
  EXPECT_THROW(mlp_forward(layout, theta.data(), ws, Matrix<double>::Zero(2, 3)), std::invalid_argument);  // rows
  EXPECT_THROW(mlp_forward(layout, theta.data(), ws, Matrix<double>::Zero(3, 5)), std::invalid_argument);  // > max
  mlp_forward(layout, theta.data(), ws, Matrix<double>::Zero(3, 3));
  std::vector<double> grad(theta.size());
  EXPECT_THROW(mlp_backward(layout, theta.data(), ws, Matrix<double>::Zero(2, 2), grad.data()),
               std::invalid_argument);  // not the forward's batch
}

}  // namespace
}  // namespace hjarl::nn
