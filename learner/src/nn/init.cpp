#include "hjarl/nn/init.hpp"

#include <Eigen/QR>

namespace hjarl::nn {

Matrix<double> orthogonal_from_gaussian(const Matrix<double>& gaussian, double gain) {
  // QR of the tall orientation (rows >= cols) gives a thin Q with orthonormal columns.
  const bool wide = gaussian.rows() < gaussian.cols();
  const Matrix<double> tall = wide ? Matrix<double>(gaussian.transpose()) : gaussian;
  const Eigen::HouseholderQR<Matrix<double>> qr(tall);
  Matrix<double> q = qr.householderQ() * Matrix<double>::Identity(tall.rows(), tall.cols());
  // Q R = Q D D R for any sign matrix D; choosing D = sign(diag R) makes the factorisation unique, so Q is
  // Haar-distributed (uniform over orthogonal matrices) rather than biased by the Householder convention.
  const Matrix<double> r = qr.matrixQR().topRows(tall.cols()).template triangularView<Eigen::Upper>();
  for (Index j = 0; j < q.cols(); ++j) {
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  }
  return gain * (wide ? Matrix<double>(q.transpose()) : q);
}

}  // namespace hjarl::nn
