#pragma once
// Global gradient-norm clipping (torch.nn.utils.clip_grad_norm_ over all parameters at once, the PPO
// "max_grad_norm" detail): if ||g||_2 > max_norm, g <- g * max_norm / ||g||_2, so the clipped norm is
// exactly max_norm (torch divides by ||g|| + 1e-6; the difference is below float resolution for PPO's
// gradients and exactness is easier to state). The direction never changes.
#include "hjarl/nn/eigen_types.hpp"

namespace hjarl::nn {

// Returns the norm before clipping (what PPO logs). max_norm must be positive.
float clip_grad_norm(VectorRef<float> grad, float max_norm);
double clip_grad_norm(VectorRef<double> grad, double max_norm);

}  // namespace hjarl::nn
