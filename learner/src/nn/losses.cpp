#include "hjarl/nn/losses.hpp"

#include <stdexcept>

namespace hjarl::nn {

namespace {
template <class S>
S value_loss_impl(const ConstVectorRef<S>& values, const ConstVectorRef<S>& returns, VectorRef<S> dvalues) {
  if (returns.size() != values.size() || dvalues.size() != values.size() || values.size() == 0) {
    throw std::invalid_argument("value_loss: values, returns and dvalues must have the same, positive size");
  }
  const S n = static_cast<S>(values.size());
  dvalues = (values - returns) / n;
  return S(0.5) * (values - returns).squaredNorm() / n;
}

}  // namespace

float value_loss(const ConstVectorRef<float>& values, const ConstVectorRef<float>& returns, VectorRef<float> dvalues) {
  return value_loss_impl<float>(values, returns, dvalues);
}
double value_loss(const ConstVectorRef<double>& values, const ConstVectorRef<double>& returns,
                  VectorRef<double> dvalues) {
  return value_loss_impl<double>(values, returns, dvalues);
}

}  // namespace hjarl::nn
