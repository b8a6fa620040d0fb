#pragma once
// Multilayer perceptron: affine layers with a nonlinearity between them and a linear output,
//   a_0 = x,   z_{l+1} = W_l a_l + b_l,   a_{l+1} = act(z_{l+1}) for hidden layers, y = z_L.
//
// MlpLayout is the architecture and where each parameter sits in a flat parameter vector theta; the
// parameters themselves belong to whoever owns theta (ActorCritic keeps actor and critic in one vector,
// so that Adam, gradient clipping and serialisation see one contiguous vector). MlpWorkspace holds every
// intermediate of one batch; forward and backward write only into it and into the caller's gradient,
// so after construction neither allocates.
//
// Parameter layout in theta (part of the byte format, serialisation.hpp): for l = 0 .. L-1 in order,
// W_l (widths[l+1] x widths[l], column-major), then b_l (widths[l+1]).
#include <vector>

#include "hjarl/nn/eigen_types.hpp"

namespace hjarl::nn {

struct MlpSpec {
  std::vector<Index> widths;                  // widths.front() = input dim, widths.back() = output dim
  Activation activation = Activation::tanh;  // of the hidden layers; the output layer is linear
};

class MlpLayout {
 public:
  MlpLayout() = default;
  // Throws std::invalid_argument unless there are at least two widths, all positive.
  explicit MlpLayout(MlpSpec spec);

  const MlpSpec& spec() const { return spec_; }
  const std::vector<Index>& widths() const { return spec_.widths; }
  Activation activation() const { return spec_.activation; }
  Index num_layers() const { return static_cast<Index>(spec_.widths.size()) - 1; }  // affine layers
  Index input_dim() const { return spec_.widths.front(); }
  Index output_dim() const { return spec_.widths.back(); }
  Index num_parameters() const { return num_parameters_; }
  Index weight_offset(Index layer) const { return weight_offsets_[static_cast<std::size_t>(layer)]; }
  Index bias_offset(Index layer) const { return weight_offset(layer) + fan_out(layer) * fan_in(layer); }
  Index fan_in(Index layer) const { return spec_.widths[static_cast<std::size_t>(layer)]; }
  Index fan_out(Index layer) const { return spec_.widths[static_cast<std::size_t>(layer) + 1]; }

  // Views of W_l and b_l inside a parameter (or gradient) vector of num_parameters() entries.
  template <class S>
  Eigen::Map<const Matrix<S>> weight(const S* theta, Index layer) const {
    return {theta + weight_offset(layer), fan_out(layer), fan_in(layer)};
  }
  template <class S>
  Eigen::Map<Matrix<S>> weight(S* theta, Index layer) const {
    return {theta + weight_offset(layer), fan_out(layer), fan_in(layer)};
  }
  template <class S>
  Eigen::Map<const Vector<S>> bias(const S* theta, Index layer) const {
    return {theta + bias_offset(layer), fan_out(layer)};
  }
  template <class S>
  Eigen::Map<Vector<S>> bias(S* theta, Index layer) const {
    return {theta + bias_offset(layer), fan_out(layer)};
  }

 private:
  MlpSpec spec_{{1, 1}, Activation::tanh};
  std::vector<Index> weight_offsets_{0};
  Index num_parameters_ = 2;
};

// Intermediates of one batch of at most max_batch samples (columns). A plain data struct, as Pinocchio's
// Data: mlp_forward/mlp_backward fill it; readers use output() and input_gradient().
template <class S>
struct MlpWorkspace {
  MlpWorkspace() = default;
  MlpWorkspace(const MlpLayout& layout, Index max_batch);

  // y of the last forward, output_dim x batch.
  ConstMatrixView<S> output() const { return {activations.back().data(), activations.back().rows(), batch}; }
  // dL/dx of the last backward with input_gradient = true, input_dim x batch.
  ConstMatrixView<S> input_gradient() const { return {deltas.front().data(), deltas.front().rows(), batch}; }

  Index max_batch = 0;
  Index batch = 0;                     // samples of the last forward
  std::vector<Matrix<S>> activations;  // a_l, widths[l] x max_batch (a_0 is a copy of the input)
  std::vector<Matrix<S>> deltas;       // dL/dz_l, widths[l] x max_batch (deltas[0] = dL/dx)
};

// y = MLP(x) for every column of x (input_dim x n, 1 <= n <= ws.max_batch); the result is ws.output().
// theta has layout.num_parameters() entries. Throws std::invalid_argument on a size mismatch.
template <class S>
void mlp_forward(const MlpLayout& layout, const S* theta, MlpWorkspace<S>& ws, const ConstMatrixRef<S>& x);

// Back-propagates dL/dy (output_dim x n, the n of the last forward, which must still be in ws) and
// WRITES (does not accumulate) dL/dtheta into grad (layout.num_parameters() entries), the sum over the n
// samples. With input_gradient, dL/dx is also computed (ws.input_gradient()).
template <class S>
void mlp_backward(const MlpLayout& layout, const S* theta, MlpWorkspace<S>& ws, const ConstMatrixRef<S>& dy,
                  S* grad, bool input_gradient = false);

}  // namespace hjarl::nn
