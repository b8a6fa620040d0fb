#pragma once
// The worst-case disturbance of an HJ value function (the paper's eq. for d_t): at every physics step,
//   d = argmax_{d in D_level} grad V(x)^T f(x, u, d),
// the worst_disturbance answer of a ValueFunctionSource (local interpolation or, later, the remote service)
// at the adversary's state x. For the quadrotor's box that is d_i = +dmax_i when dV/d(rate_i) > 0 (REFERENCE.md 3
// fix: not the control's sign rule); where dV/d(rate_i) is exactly 0 the box centre, 0.
//
// Levels: one value function per disturbance level (the quadrotor's 21). At each episode start one level is
// drawn from `probabilities`; the episode then uses that level's value function. Three named forms:
//   hj            one level, probability 1
//   hj_boltzmann  p(i) ~ exp(-E_i / T) (the HJARL curriculum; E_i defaults to the level itself, T to 1)
//   hj_uniform    p(i) = 1 / N (the paper's "random HJ" evaluation)
// When a value function was solved at another level than the one it stands for (e.g. one solve used for
// every level), the disturbance set is scaled to the level through ValueQueryOptions::level.
//
// States outside a non-periodic grid dimension are clamped onto the grid here, before the query, and
// counted per dimension (REFERENCE.md 3 fix: the authors' code clamped silently).
#include <cstdint>
#include <vector>

#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/disturbance_source.hpp"

namespace hjarl::sim {

struct HjLevel {
  double level = 0.0;
  hj::ValueFunctionSource* source = nullptr;  // not owned; shared by every environment of a worker thread
};

// p(i) ~ exp(-E_i / T), normalised (computed with the minimum energy subtracted, so no underflow to 0/0).
// Throws std::invalid_argument for T <= 0 or non-finite energies.
std::vector<double> boltzmann_probabilities(const std::vector<double>& energies, double temperature);

class HjDisturbance final : public DisturbanceSource {
 public:
  // probabilities: one per level, non-negative, summing to 1 within 1e-9 (normalised here).
  HjDisturbance(std::string name, std::vector<HjLevel> levels, std::vector<double> probabilities);
  static HjDisturbance fixed(HjLevel level) { return HjDisturbance("hj", {level}, {1.0}); }

  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;
  void reset(RandomStream& rng) override;
  void disturbance(const DisturbanceQuery& query, std::span<double> d) override;
  double level() const override { return levels_[current_].level; }

  int current_index() const { return current_; }
  // Batching (VectorEnvironment): the query disturbance() will make for adversary state `state` this episode goes
  // to the value function of level current_index(), with query_options(level), for `state` clamped onto its grid
  // (written to `clamped`, state_dim entries; nothing is counted here).
  void clamped_state(std::span<const double> state, std::span<double> clamped) const;
  // The options of level `index`'s queries: the worst disturbance, at the level when the function was solved at
  // another one (see above).
  hj::ValueQueryOptions query_options(int index) const;
  int level_count() const { return static_cast<int>(levels_.size()); }
  const std::vector<double>& probabilities() const { return probabilities_; }
  // Queries whose state was clamped onto the grid, per state dimension, since bind().
  const std::vector<std::int64_t>& clamped_per_dimension() const { return clamped_; }

 private:
  std::string name_;
  std::vector<HjLevel> levels_;
  std::vector<double> probabilities_;
  int current_ = 0;
  int disturbance_dim_ = 0;  // of the value functions' system
  std::vector<double> state_;
  std::vector<std::int64_t> clamped_;
  hj::ValueQueryOptions options_;
  hj::ValueQueryResult result_;
};

}  // namespace hjarl::sim
