#include "hjarl/nn/adam.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hjarl::nn {

template <class S>
Adam<S>::Adam(Index size, AdamConfig config) : config_(config), m_(Vector<S>::Zero(size)), v_(Vector<S>::Zero(size)) {
  if (!(config.beta1 >= 0 && config.beta1 < 1) || !(config.beta2 >= 0 && config.beta2 < 1) || !(config.eps >= 0)) {
    throw std::invalid_argument("Adam: needs 0 <= beta1, beta2 < 1 and eps >= 0");
  }
}

template <class S>
void Adam<S>::step(VectorRef<S> theta, const ConstVectorRef<S>& grad, double lr) {
  if (theta.size() != size() || grad.size() != size()) {
    throw std::invalid_argument("Adam::step: theta has " + std::to_string(theta.size()) + " and grad " +
                                std::to_string(grad.size()) + " entries, the optimiser " + std::to_string(size()));
  }
  ++t_;
  const S beta1 = static_cast<S>(config_.beta1);
  const S beta2 = static_cast<S>(config_.beta2);
  m_ = beta1 * m_ + (S(1) - beta1) * grad;
  v_ = beta2 * v_ + (S(1) - beta2) * grad.cwiseAbs2();
  // Bias corrections in double: beta^t for large t is where float would lose the most.
  const double t = static_cast<double>(t_);
  const double bias_correction1 = 1.0 - std::pow(config_.beta1, t);
  const double bias_correction2 = 1.0 - std::pow(config_.beta2, t);
  const S step_size = static_cast<S>(lr / bias_correction1);
  const S inv_sqrt_bc2 = static_cast<S>(1.0 / std::sqrt(bias_correction2));
  const S eps = static_cast<S>(config_.eps);
  theta.array() -= step_size * m_.array() / (v_.array().sqrt() * inv_sqrt_bc2 + eps);
}

template <class S>
void Adam<S>::set_state(std::int64_t t, const ConstVectorRef<S>& m, const ConstVectorRef<S>& v) {
  if (t < 0 || m.size() != size() || v.size() != size()) {
    throw std::invalid_argument("Adam::set_state: negative step count or moment sizes differ from the optimiser's");
  }
  t_ = t;
  m_ = m;
  v_ = v;
}

template class Adam<float>;
template class Adam<double>;

}  // namespace hjarl::nn
