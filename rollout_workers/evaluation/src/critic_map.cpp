#include "hjarl/eval/critic_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hjarl::eval {

CriticMapResult critic_map(const CriticFunction& critic, hj::ValueFunctionSource& vf_1v1, const CriticMapConfig& config) {
  if (vf_1v1.state_dim() != 4) {
    throw std::invalid_argument("critic_map: value function \"" + vf_1v1.info().name + "\" has " +
                                std::to_string(vf_1v1.state_dim()) + " dimensions, expected 4 (xA, yA, xD, yD)");
  }
  const Lattice& lat = config.lattice;
  if (lat.points < 2 || !(lat.step > 0)) throw std::invalid_argument("critic_map: the lattice needs points >= 2, step > 0");
  CriticMapResult out;
  out.config = config;
  out.value_function_name = vf_1v1.info().name;
  const auto n = static_cast<std::size_t>(lat.points) * static_cast<std::size_t>(lat.points);
  std::vector<double> states;
  states.reserve(4 * n);
  std::vector<float> obs(static_cast<std::size_t>(sim::sig_observation_dim(config.env)));
  out.critic.reserve(n);
  for (int j = 0; j < lat.points; ++j) {
    for (int i = 0; i < lat.points; ++i) {
      const std::array<double, 4> s{lat.at(i), lat.at(j), config.defender[0], config.defender[1]};
      states.insert(states.end(), s.begin(), s.end());
      // The environment observes float32 (reach_avoid_sig.hpp): the critic sees exactly what it saw in training.
      sim::sig_observation(config.env, s, obs);
      const double c = critic(obs);
      if (!std::isfinite(c)) {
        throw std::runtime_error("critic_map: the critic is " + std::to_string(c) + " at attacker (" +
                                 std::to_string(s[0]) + ", " + std::to_string(s[1]) + ")");
      }
      out.critic.push_back(c);
    }
  }
  hj::ValueQueryResult r;
  vf_1v1.query(states, {}, r);
  for (std::size_t k = 0; k < n; ++k) {
    out.hj_value.push_back(r.values[k]);
    out.hj_defender_wins.push_back(r.values[k] >= 0);
  }
  out.auc = roc_auc(out.critic, out.hj_defender_wins);
  out.critic_slice.nx = out.critic_slice.ny = lat.points;
  out.critic_slice.x_lo = out.critic_slice.y_lo = lat.lo;
  out.critic_slice.x_hi = out.critic_slice.y_hi = lat.hi();
  out.critic_slice.values.assign(out.critic.begin(), out.critic.end());
  out.value_slice = attacker_slice(vf_1v1, config.defender);
  return out;
}

nlohmann::json to_json(const CriticMapResult& r) {
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  const auto defender_wins = std::count(r.hj_defender_wins.begin(), r.hj_defender_wins.end(), true);
  nlohmann::json per_start = nlohmann::json::array();
  for (std::size_t k = 0; k < r.critic.size(); ++k) {
    const int i = static_cast<int>(k) % r.config.lattice.points, j = static_cast<int>(k) / r.config.lattice.points;
    per_start.push_back({r.config.lattice.at(i), r.config.lattice.at(j), r.critic[k], r.hj_value[k]});
  }
  const auto [lo, hi] = std::minmax_element(r.critic.begin(), r.critic.end());
  return {
      {"kind", "critic_map"},
      {"critic", r.config.critic_name},
      {"value_function", r.value_function_name},
      {"defender_position", r.config.defender},
      {"lattice", {{"lo", r.config.lattice.lo}, {"hi", r.config.lattice.hi()}, {"step", r.config.lattice.step},
                   {"points", r.config.lattice.points}}},
      {"states", r.critic.size()},
      {"hj_defender_wins", defender_wins},
      {"hj_attacker_wins", static_cast<std::int64_t>(r.critic.size()) - defender_wins},
      // P(critic(HJ defender-win state) > critic(HJ attacker-win state)), ties counted half.
      {"auc", num(r.auc)},
      {"critic_min", r.critic.empty() ? nlohmann::json(nullptr) : nlohmann::json(*lo)},
      {"critic_max", r.critic.empty() ? nlohmann::json(nullptr) : nlohmann::json(*hi)},
      {"per_start_fields", {"xA", "yA", "critic", "V_1v1"}},
      {"per_start", per_start},
  };
}

void write_critic_map_png(const CriticMapResult& r, const std::filesystem::path& png,
                          const std::vector<hj::Rectangle>& destinations) {
  hj::PlotOptions o;
  char buf[160];
  std::snprintf(buf, sizeof buf, "Critic of %s (black: HJ V_1v1 = 0), defender (%.2f, %.2f), AUC %.3f",
                r.config.critic_name.c_str(), r.config.defender[0], r.config.defender[1], r.auc);
  o.title = buf;
  o.axis_names = {"x_A", "y_A"};
  o.colorbar_label = "critic";
  o.level = 0.0;
  // Critic values need not straddle 0 symmetrically (returns of +-200): keep the colour range to the data.
  o.symmetric_colors = false;
  for (const auto& d : destinations) o.rectangles.push_back({d.x_min, d.x_max, d.y_min, d.y_max});
  o.circles.push_back({r.config.defender[0], r.config.defender[1], 0.03});
  hj::plot_heatmap(r.critic_slice, o, png, &r.value_slice);
}

}  // namespace hjarl::eval
