#include "hjarl/nn/gradient_clipping.hpp"

#include <stdexcept>

namespace hjarl::nn {

namespace {
template <class S>
S clip_impl(VectorRef<S> grad, S max_norm) {
  if (!(max_norm > S(0))) throw std::invalid_argument("clip_grad_norm: max_norm must be positive");
  const S norm = grad.norm();  // Eigen's norm() is sqrt(squaredNorm()), accumulated in S
  if (norm > max_norm) grad *= max_norm / norm;
  return norm;
}

}  // namespace

float clip_grad_norm(VectorRef<float> grad, float max_norm) { return clip_impl<float>(grad, max_norm); }
double clip_grad_norm(VectorRef<double> grad, double max_norm) { return clip_impl<double>(grad, max_norm); }

}  // namespace hjarl::nn
