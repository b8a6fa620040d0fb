#pragma once
// The value head's regression loss, as CleanRL writes it: L_V = 1/2 mean_n (V(s_n) - R_n)^2 over the batch.
// (PPO's clipped variant, which needs the rollout's old values, is in hjarl_rl.)
#include "hjarl/nn/eigen_types.hpp"

namespace hjarl::nn {

// Returns L_V and WRITES dL_V/dV_n = (V_n - R_n) / n into dvalues (n entries).
float value_loss(const ConstVectorRef<float>& values, const ConstVectorRef<float>& returns, VectorRef<float> dvalues);
double value_loss(const ConstVectorRef<double>& values, const ConstVectorRef<double>& returns,
                  VectorRef<double> dvalues);

}  // namespace hjarl::nn
