#pragma once
// The disturbance sources that need no model: none, uniform random, constant (the paper's evaluation
// disturbances). In the games "none" means the attacker stands still.
#include <string>
#include <vector>

#include "hjarl/sim/disturbance_source.hpp"

namespace hjarl::sim {

class NoDisturbance final : public DisturbanceSource {
 public:
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery&, std::span<double> d) override;

 private:
  std::string name_ = "none";
};

// d_i ~ U(-h_i, h_i), fresh at every call (every physics step), from a stream seeded at each episode start.
// The half-widths are given explicitly, or as `scale` x the spec's bound when empty. The quadrotor's "random"
// evaluation disturbance is half_width (1.2 x 5.3e-3, 1.2 x 5.3e-3, 0) N m.
class RandomDisturbance final : public DisturbanceSource {
 public:
  explicit RandomDisturbance(std::vector<double> half_width = {}, double scale = 1.0);
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;
  void reset(RandomStream& rng) override { stream_ = RandomStream(rng.seed()); }
  void disturbance(const DisturbanceQuery&, std::span<double> d) override;

 private:
  std::string name_ = "random";
  std::vector<double> requested_;
  double scale_;
  std::vector<double> half_width_;
  RandomStream stream_;
};

// A fixed d for the whole episode (the quadrotor's "constant" wind: (0.003, 0.003, 0) N m).
class ConstantDisturbance final : public DisturbanceSource {
 public:
  explicit ConstantDisturbance(std::vector<double> value);
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery&, std::span<double> d) override;

 private:
  std::string name_ = "constant";
  std::vector<double> value_;
};

}  // namespace hjarl::sim
