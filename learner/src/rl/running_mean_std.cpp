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

namespace {

// The body of a statistics buffer after every check: dim, count and pointers into the body.
struct StatisticsBody {
  std::uint64_t dim = 0;
  double count = 0;
  const std::uint8_t* mean = nullptr;
  const std::uint8_t* m2 = nullptr;
};

StatisticsBody read_statistics(nn::ByteView bytes) {
  std::uint32_t scalar_bytes = 0;
  const nn::ByteView body = nn::unseal(bytes, nn::BufferKind::running_mean_std, &scalar_bytes);
  using nn::SerialisationError;
  using nn::SerialisationProblem;
  if (scalar_bytes != sizeof(double)) {
    throw SerialisationError(SerialisationProblem::scalar_type_mismatch, "running statistics are always float64");
  }
  StatisticsBody out;
  if (body.size() < 16) throw SerialisationError(SerialisationProblem::malformed, "running statistics body too short");
  std::memcpy(&out.dim, body.data(), sizeof(out.dim));
  if ((body.size() - 16) % 16 != 0 || (body.size() - 16) / 16 != out.dim) {
    throw SerialisationError(SerialisationProblem::malformed,
                             std::to_string(body.size()) + " body bytes for " + std::to_string(out.dim) + " dimensions");
  }
  std::memcpy(&out.count, body.data() + 8, sizeof(out.count));
  if (!(out.count >= 0)) throw SerialisationError(SerialisationProblem::malformed, "negative or NaN sample count");
  out.mean = body.data() + 16;
  out.m2 = body.data() + 16 + 8 * out.dim;
  return out;
}

}  // namespace

RunningMeanStd load_running_mean_std(nn::ByteView bytes) {
  const StatisticsBody body = read_statistics(bytes);
  RunningMeanStd rms(static_cast<Eigen::Index>(body.dim));
  load_running_mean_std(bytes, rms);
  return rms;
}

void load_running_mean_std(nn::ByteView bytes, RunningMeanStd& into) {
  const StatisticsBody body = read_statistics(bytes);
  if (body.dim != static_cast<std::uint64_t>(into.dim())) {
    throw nn::SerialisationError(nn::SerialisationProblem::architecture_mismatch,
                                 "running statistics of dimension " + std::to_string(body.dim) + " into statistics of " +
                                     std::to_string(into.dim()));
  }
  into.set_state(body.count, body.mean, body.m2);
}

}  // namespace hjarl::rl
