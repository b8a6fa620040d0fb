#include "hjarl/nn/mlp.hpp"

#include <stdexcept>
#include <string>

namespace hjarl::nn {

const char* to_string(Activation activation) {
  switch (activation) {
    case Activation::tanh: return "tanh";
    case Activation::relu: return "relu";
  }
  return "unknown";
}

MlpLayout::MlpLayout(MlpSpec spec) : spec_(std::move(spec)) {
  if (spec_.widths.size() < 2) throw std::invalid_argument("MlpLayout: needs at least an input and an output width");
  for (Index w : spec_.widths) {
    if (w <= 0) throw std::invalid_argument("MlpLayout: widths must be positive, got " + std::to_string(w));
  }
  if (spec_.activation != Activation::tanh && spec_.activation != Activation::relu) {
    throw std::invalid_argument("MlpLayout: unknown activation");
  }
  weight_offsets_.clear();
  Index offset = 0;
  for (Index l = 0; l < num_layers(); ++l) {
    weight_offsets_.push_back(offset);
    offset += fan_out(l) * fan_in(l) + fan_out(l);
  }
  num_parameters_ = offset;
}

template <class S>
MlpWorkspace<S>::MlpWorkspace(const MlpLayout& layout, Index max_batch_) : max_batch(max_batch_) {
  if (max_batch < 1) throw std::invalid_argument("MlpWorkspace: max_batch must be at least 1");
  for (Index w : layout.widths()) {
    activations.emplace_back(Matrix<S>::Zero(w, max_batch));
    deltas.emplace_back(Matrix<S>::Zero(w, max_batch));
  }
}

namespace {

void check_batch(const char* where, Index rows, Index expected_rows, Index cols, Index max_batch) {
  if (rows != expected_rows || cols < 1 || cols > max_batch) {
    throw std::invalid_argument(std::string(where) + ": got a " + std::to_string(rows) + " x " +
                                std::to_string(cols) + " batch, expected " + std::to_string(expected_rows) +
                                " rows and 1 to " + std::to_string(max_batch) + " columns");
  }
}

}  // namespace

template <class S>
void mlp_forward(const MlpLayout& layout, const S* theta, MlpWorkspace<S>& ws, const ConstMatrixRef<S>& x) {
  check_batch("mlp_forward", x.rows(), layout.input_dim(), x.cols(), ws.max_batch);
  const Index n = x.cols();
  ws.batch = n;
  ws.activations[0].leftCols(n) = x;
  const Index last = layout.num_layers() - 1;
  for (Index l = 0; l <= last; ++l) {
    auto a_in = ws.activations[static_cast<std::size_t>(l)].leftCols(n);
    auto a_out = ws.activations[static_cast<std::size_t>(l + 1)].leftCols(n);
    a_out.noalias() = layout.weight(theta, l) * a_in;
    a_out.colwise() += layout.bias(theta, l);
    if (l == last) break;  // linear output
    if (layout.activation() == Activation::tanh) {
      a_out = a_out.array().tanh();
    } else {
      a_out = a_out.cwiseMax(S(0));
    }
  }
}

template <class S>
void mlp_backward(const MlpLayout& layout, const S* theta, MlpWorkspace<S>& ws, const ConstMatrixRef<S>& dy,
                  S* grad, bool input_gradient) {
  check_batch("mlp_backward", dy.rows(), layout.output_dim(), dy.cols(), ws.max_batch);
  if (dy.cols() != ws.batch) {
    throw std::invalid_argument("mlp_backward: dL/dy has " + std::to_string(dy.cols()) +
                                " columns but the last forward had " + std::to_string(ws.batch));
  }
  const Index n = ws.batch;
  const Index num_layers = layout.num_layers();
  ws.deltas.back().leftCols(n) = dy;  // the output layer is linear: dL/dz_L = dL/dy
  for (Index l = num_layers - 1; l >= 0; --l) {
    const auto delta_out = ws.deltas[static_cast<std::size_t>(l + 1)].leftCols(n);
    const auto a_in = ws.activations[static_cast<std::size_t>(l)].leftCols(n);
    // z_{l+1} = W_l a_l + b_l summed over samples: dL/dW_l = delta_{l+1} a_l^T, dL/db_l = sum_n delta_{l+1}.
    layout.weight(grad, l).noalias() = delta_out * a_in.transpose();
    layout.bias(grad, l) = delta_out.rowwise().sum();
    if (l == 0 && !input_gradient) break;
    auto delta_in = ws.deltas[static_cast<std::size_t>(l)].leftCols(n);
    delta_in.noalias() = layout.weight(theta, l).transpose() * delta_out;  // dL/da_l
    if (l == 0) break;                                                     // a_0 = x: no nonlinearity
    // a_l = act(z_l): the derivative is read off the stored activation, so z_l need not be kept.
    if (layout.activation() == Activation::tanh) {
      delta_in.array() *= S(1) - a_in.array().square();  // tanh' = 1 - tanh^2
    } else {
      delta_in.array() *= (a_in.array() > S(0)).template cast<S>();  // relu' = [z > 0] = [a > 0]
    }
  }
}

template struct MlpWorkspace<float>;
template struct MlpWorkspace<double>;
template void mlp_forward(const MlpLayout&, const float*, MlpWorkspace<float>&, const ConstMatrixRef<float>&);
template void mlp_forward(const MlpLayout&, const double*, MlpWorkspace<double>&, const ConstMatrixRef<double>&);
template void mlp_backward(const MlpLayout&, const float*, MlpWorkspace<float>&, const ConstMatrixRef<float>&,
                           float*, bool);
template void mlp_backward(const MlpLayout&, const double*, MlpWorkspace<double>&, const ConstMatrixRef<double>&,
                           double*, bool);

}  // namespace hjarl::nn
