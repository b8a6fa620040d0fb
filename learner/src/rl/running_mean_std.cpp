#include "hjarl/rl/running_mean_std.hpp"

#include <cstring>
#include <string>

namespace hjarl::rl {

nn::Bytes save_running_mean_std(const RunningMeanStd& rms) {
  const auto dim = static_cast<std::uint64_t>(rms.dim());
  nn::Bytes body(sizeof(std::uint64_t) + sizeof(double) * (1 + 2 * dim));
  std::uint8_t* p = body.data();
  const double count = rms.count();
  std::memcpy(p, &dim, sizeof(dim));
  std::memcpy(p + 8, &count, sizeof(count));
  std::memcpy(p + 16, rms.mean().data(), sizeof(double) * dim);
  std::memcpy(p + 16 + 8 * dim, rms.m2().data(), sizeof(double) * dim);
  return nn::seal(nn::BufferKind::running_mean_std, sizeof(double), body);
}

RunningMeanStd load_running_mean_std(nn::ByteView bytes) {
  std::uint32_t scalar_bytes = 0;
  const nn::ByteView body = nn::unseal(bytes, nn::BufferKind::running_mean_std, &scalar_bytes);
  using nn::SerialisationError;
  using nn::SerialisationProblem;
  if (scalar_bytes != sizeof(double)) {
    throw SerialisationError(SerialisationProblem::scalar_type_mismatch, "running statistics are always float64");
  }
  std::uint64_t dim = 0;
  if (body.size() < 16) throw SerialisationError(SerialisationProblem::malformed, "running statistics body too short");
  std::memcpy(&dim, body.data(), sizeof(dim));
  if ((body.size() - 16) % 16 != 0 || (body.size() - 16) / 16 != dim) {
    throw SerialisationError(SerialisationProblem::malformed,
                             std::to_string(body.size()) + " body bytes for " + std::to_string(dim) + " dimensions");
  }
  double count = 0;
  std::memcpy(&count, body.data() + 8, sizeof(count));
  if (!(count >= 0)) throw SerialisationError(SerialisationProblem::malformed, "negative or NaN sample count");
  Eigen::VectorXd mean(static_cast<Eigen::Index>(dim)), m2(static_cast<Eigen::Index>(dim));
  std::memcpy(mean.data(), body.data() + 16, sizeof(double) * dim);
  std::memcpy(m2.data(), body.data() + 16 + 8 * dim, sizeof(double) * dim);
  RunningMeanStd rms(static_cast<Eigen::Index>(dim));
  rms.set_state(count, mean, m2);
  return rms;
}

}  // namespace hjarl::rl
