#include "hjarl/eval/experiment_dubins.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "figure_common.hpp"
#include "report_format.hpp"
#include "hjarl/common/config.hpp"
#include "hjarl/sim/random.hpp"

namespace hjarl::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string fixed(double v, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", digits, std::fabs(v) < 0.5 * std::pow(10.0, -digits) ? 0.0 : v);
  return buf;
}

}  // namespace

std::vector<ProtocolStart> read_protocol_starts(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv.string() + ": cannot open the protocol's start states");
  std::vector<ProtocolStart> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(cell, &used));
        if (cell.find_first_not_of(" \t\r", used) != std::string::npos) throw std::invalid_argument(cell);
      } catch (const std::exception&) {
        throw std::runtime_error(csv.string() + ":" + std::to_string(number) + ": \"" + cell + "\" is not a number");
      }
    }
    if (v.size() != 7)
      throw std::runtime_error(csv.string() + ":" + std::to_string(number) +
                               ": expected game,xA,yA,thA,xD,yD,thD (7 numbers), got " + std::to_string(v.size()));
    ProtocolStart s;
    s.game = static_cast<int>(v[0]);
    if (s.game != v[0] || s.game < 1)
      throw std::runtime_error(csv.string() + ":" + std::to_string(number) + ": the game number must be 1, 2, ...");
    for (int i = 0; i < 6; ++i) {
      if (!std::isfinite(v[static_cast<std::size_t>(i + 1)]))
        throw std::runtime_error(csv.string() + ":" + std::to_string(number) + ": non-finite state");
      s.state[static_cast<std::size_t>(i)] = v[static_cast<std::size_t>(i + 1)];
    }
    out.push_back(s);
  }
  if (out.empty()) throw std::runtime_error(csv.string() + ": no start states");
  return out;
}

hj::ValueFunctionSpec dubins_1v1_spec(const sim::ReachAvoidDubinsConfig& game, int points, const std::string& name) {
  if (points < 4) throw std::invalid_argument("dubins_1v1_spec: at least 4 points per axis");
  const double h = game.arena_half_width;
  std::string dest = "[";
  for (std::size_t k = 0; k < game.destinations.size(); ++k) {
    const auto& r = game.destinations[k];
    dest += std::string(k ? ", " : "") + "[" + g17(r.x_min) + ", " + g17(r.x_max) + ", " + g17(r.y_min) + ", " +
            g17(r.y_max) + "]";
  }
  dest += "]";
  const std::string p = std::to_string(points);
  const std::string yaml = "value_functions:\n  - name: " + name +
                           "\n    system: dubins_1v1\n    parameters: {speed: " + g17(game.speed) +
                           ", attacker_max_turn: " + g17(game.attacker_max_turn) +
                           ", defender_max_turn: " + g17(game.defender_max_turn) +
                           ", capture_radius: " + g17(game.capture_radius) + ", destinations: " + dest +
                           "}\n    grid: {lo: [" + g17(-h) + ", " + g17(-h) + ", " + g17(-kPi) + ", " + g17(-h) + ", " +
                           g17(-h) + ", " + g17(-kPi) + "], hi: [" + g17(h) + ", " + g17(h) + ", " + g17(kPi) + ", " +
                           g17(h) + ", " + g17(h) + ", " + g17(kPi) + "], points: [" + p + ", " + p + ", " + p + ", " +
                           p + ", " + p + ", " + p +
                           "], periodic: [false, false, true, false, false, true]}\n    mode: reach_avoid\n"
                           "    time: {horizon: " + g17(game.max_steps * game.dt) +
                           "}\n    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}\n";
  auto doc = config::load_string(yaml, "dubins_1v1_spec");
  return hj::read_solve_config(doc).value_functions.at(0);
}

std::vector<double> values_at(hj::ValueFunctionSource& vf, const std::vector<ProtocolStart>& starts) {
  std::vector<double> x;
  for (const auto& s : starts) {
    for (int i = 0; i < 6; ++i) {
      const double v = s.state[static_cast<std::size_t>(i)];
      x.push_back(i == 2 || i == 5 ? wrap(v) : v);
    }
  }
  hj::ValueQueryResult r;
  vf.query(x, {}, r);
  return {r.values.begin(), r.values.end()};
}

void DubinsPursuitDefender::act(std::span<const float>, std::span<const double> s, std::span<float> action) {
  const double bearing = std::atan2(s[1] - s[4], s[0] - s[3]);
  action[0] = static_cast<float>(std::clamp(gain_ * wrap(bearing - s[5]), -1.0, 1.0));
}

DubinsHjDefender::DubinsHjDefender(hj::ValueFunctionSource& vf_1v1, double flat_gradient)
    : vf_(vf_1v1), flat_gradient_(flat_gradient) {
  if (vf_1v1.info().system != "dubins_1v1" || vf_1v1.grid().ndim() != 6)
    throw std::invalid_argument("DubinsHjDefender: needs a dubins_1v1 value function (6D), got " +
                                vf_1v1.info().system);
  result_.values.reserve(1);
  result_.gradients.reserve(6);
  result_.in_bounds.reserve(1);
}

void DubinsHjDefender::act(std::span<const float> observation, std::span<const double> state,
                           std::span<float> action) {
  vf_.query(state.first(6), {}, result_);
  const double p = result_.gradients[5];
  if (std::fabs(p) < flat_gradient_) {
    pursuit_.act(observation, state, action);
    ++pursuit_steps_;
    return;
  }
  action[0] = p > 0 ? 1.0f : -1.0f;
  ++gradient_steps_;
}

PlayedGame play_dubins_game(const sim::ReachAvoidDubinsConfig& game, Defender& defender,
                            sim::DisturbanceSource& attacker, const ProtocolStart& start) {
  sim::ReachAvoidDubins env(game);
  env.set_disturbance(&attacker);
  std::array<float, 6> obs{};
  std::array<float, 1> action{};
  // reset() starts an episode (step count, done flag, the attacker's reset); set_state() then places the robots.
  sim::RandomStream rng = sim::RandomStream::for_stream(0, 0);
  env.reset(rng, obs);
  env.set_state(start.state, obs);
  PlayedGame g;
  g.game = start.game;
  std::copy(env.state().begin(), env.state().end(), g.initial_state.begin());
  g.states.push_back(g.initial_state);
  for (;;) {
    defender.act(obs, env.state(), action);
    const sim::StepResult r = env.step(action, obs);
    DubinsState s{};
    std::copy(env.state().begin(), env.state().end(), s.begin());
    g.states.push_back(s);
    if (r.terminated || r.truncated) {
      g.outcome = std::string(sim::outcome_name(r.info.outcome));
      break;
    }
  }
  g.length = env.steps();
  g.duration = g.length * game.dt;
  env.set_disturbance(nullptr);
  return g;
}

PlayedGame game_from_bridge_record(const json& rec) {
  PlayedGame g;
  g.game = rec.at("game").get<int>();
  g.outcome = rec.at("outcome").get<std::string>();
  g.length = rec.at("length").get<int>();
  g.duration = rec.value("duration", 0.0);
  const auto& init = rec.at("initial_state");
  for (std::size_t i = 0; i < 6; ++i) g.initial_state[i] = init.at(i).get<double>();
  for (const auto& s : rec.value("states", json::array())) {
    DubinsState d{};
    for (std::size_t i = 0; i < 6; ++i) d[i] = s.at(i).get<double>();
    g.states.push_back(d);
  }
  return g;
}

json to_json(const PlayedGame& g, bool with_states) {
  json j = {{"game", g.game},     {"initial_state", g.initial_state}, {"outcome", g.outcome},
            {"length", g.length}, {"duration", g.duration}};
  if (with_states) j["states"] = g.states;
  return j;
}

PlayedGame played_game_from_json(const json& j) { return game_from_bridge_record(j); }

int count_captures(const std::vector<PlayedGame>& games) {
  return static_cast<int>(std::count_if(games.begin(), games.end(), [](const PlayedGame& g) { return g.outcome == "captured"; }));
}

cv::Mat draw_dubins_games(const std::string& title, const sim::ReachAvoidDubinsConfig& game,
                          const std::vector<PlayedGame>& games, int plot_size) {
  const int left = 100, top = 60, right = 20, bottom = 70;  // left: the y label, then the tick labels
  cv::Mat img(top + plot_size + bottom, left + plot_size + right, CV_8UC3, cv::Scalar(255, 255, 255));
  const double h = game.arena_half_width;
  const auto px = [&](double x, double y) {
    return cv::Point2d(left + (x + h) / (2 * h) * plot_size, top + (h - y) / (2 * h) * plot_size);
  };
  const double metre = plot_size / (2 * h);
  for (const auto& r : game.destinations) {
    cv::rectangle(img, figure::fixed(px(r.x_min, r.y_max)), figure::fixed(px(r.x_max, r.y_min)),
                  cv::Scalar(120, 220, 120), cv::FILLED, cv::LINE_AA, figure::kShift);
  }
  const cv::Scalar red(40, 40, 220), blue(200, 90, 20), grey(150, 150, 150);
  for (const auto& g : games) {
    for (std::size_t k = 1; k < g.states.size(); ++k) {
      const auto& a = g.states[k - 1];
      const auto& b = g.states[k];
      figure::draw_line(img, px(a[0], a[1]), px(b[0], b[1]), red, 2);
      figure::draw_line(img, px(a[3], a[4]), px(b[3], b[4]), blue, 2);
    }
    const auto& s = g.initial_state;
    figure::draw_circle(img, px(s[0], s[1]), 6, red, 2);
    const auto d = px(s[3], s[4]);
    figure::draw_rectangle(img, d - cv::Point2d(6, 6), d + cv::Point2d(6, 6), blue, 2);
    // Heading ticks at the starts.
    figure::draw_line(img, px(s[0], s[1]), px(s[0] + 0.12 * std::cos(s[2]), s[1] + 0.12 * std::sin(s[2])), red, 1);
    figure::draw_line(img, d, px(s[3] + 0.12 * std::cos(s[5]), s[4] + 0.12 * std::sin(s[5])), blue, 1);
    figure::put_text(img, std::to_string(g.game), static_cast<int>(px(s[0], s[1]).x) + 8,
                     static_cast<int>(px(s[0], s[1]).y) - 6, 0.5, 1);
    if (!g.states.empty()) {
      const auto& e = g.states.back();
      if (g.outcome == "captured") {
        figure::draw_circle(img, px(e[3], e[4]), game.capture_radius * metre, grey, 1);
        figure::draw_circle(img, px(e[0], e[1]), 4, red, cv::FILLED);
      } else if (g.outcome == "attacker_arrived") {
        figure::draw_circle(img, px(e[0], e[1]), 7, red, cv::FILLED);
      } else {
        figure::draw_line(img, px(e[0], e[1]) - cv::Point2d(6, 6), px(e[0], e[1]) + cv::Point2d(6, 6), red, 2);
        figure::draw_line(img, px(e[0], e[1]) - cv::Point2d(6, -6), px(e[0], e[1]) + cv::Point2d(6, -6), red, 2);
      }
    }
  }
  figure::draw_axes(img, left, top, plot_size, plot_size, -h, h, -h, h, "x (m)", "y (m)");
  figure::put_text_centred(img, title, left + plot_size / 2, 26, 0.65, 2);
  const std::string count = std::to_string(count_captures(games)) + "/" + std::to_string(games.size()) +
                            " captured; red: attacker (circle: start), blue: defender (square), green: destination";
  figure::put_text_centred(img, count, left + plot_size / 2, 48, 0.45, 1);
  return img;
}

void write_png(const cv::Mat& image, const fs::path& png) { figure::write_png(image, png); }

namespace {

std::string outcome_short(const std::string& o) {
  if (o == "captured") return "captured";
  if (o == "attacker_arrived") return "arrived";
  if (o == "time_limit") return "time limit";
  return o;
}

std::string captures_cell(const json& m, const char* where, std::size_t games) {
  if (!m.contains(where)) return "-";
  const auto& c = m[where];
  return std::to_string(c.value("captures", 0)) + "/" + std::to_string(c.value("games", json::array()).size() ? c["games"].size() : games);
}

}  // namespace

std::string render_dubins_report(const json& e) {
  std::ostringstream md;
  const auto starts = e.value("starts", json::array());
  const std::size_t n = starts.size();
  const bool sim = e.value("robots", std::string("inprocess")) == "sim";
  const auto& methods = e.at("methods");
  md << "# Experiment reach-avoid-dubins: the TurtleBot3 game, 7-game protocol\n\n";
  md << "Each method trained for " << e.value("steps", 0LL) << " environment steps (seed " << e.value("seed", 0ULL)
     << ") on the Dubins reach-avoid game (REFERENCE.md 2: 0.22 m/s, turn rate <= 1 rad/s, 20 Hz, 15 s, capture "
        "0.30 m), then its deterministic policy played the protocol's "
     << n << " games (starts from `" << e.value("starts_file", std::string("?"))
     << "`) against the HJ attacker (bang-bang on the 1v0 value `" << e.value("value_function_1v0", std::string("?"))
     << "`): in-process in the simulator (the training's environment)";
  if (sim)
    md << " and through `hjarl-bridge` against two `hjarl-tb3-sim` robots over DDS (ROS 2 topics, real time; the "
          "bridge's referee, command clamping and 0.01 quantisation";
  if (sim && !e.value("sim_flags", std::string()).empty())
    md << "; simulator flags `" << e.value("sim_flags", std::string()) << "`";
  if (sim) md << ")";
  md << ". Produced by `" << e.value("command", std::string("hjarl experiment reach-avoid-dubins")) << "`.\n\n";

  md << "## Captures against the HJ attacker\n\n";
  const int random_starts = e.value("random_starts", 0);
  md << "| method | in-process | " << (sim ? "simulated robots (bridge) | " : "")
     << (random_starts > 0 ? std::to_string(random_starts) + " random starts: captured / arrived | " : "")
     << "paper, real robots, HJ attacker | paper, manual attacker |\n|---|---|" << (sim ? "---|" : "")
     << (random_starts > 0 ? "---|" : "") << "---|---|\n";
  std::vector<std::string> unavailable;
  for (const auto& m : methods) {
    const std::string name = m.value("name", std::string("?"));
    const std::string label = m.value("label", name);
    std::string paper = "-", manual = "-";
    for (const auto& row : kPaperDubinsCaptures) {
      if (name == row.method) {
        paper = std::to_string(row.hj_attacker) + "/7";
        manual = std::to_string(row.manual_attacker) + "/7";
      }
    }
    if (!m.value("available", false)) {
      unavailable.push_back(report::not_available_line(label, m));
      md << "| " << label << " | not available | " << (sim ? "not available | " : "")
         << (random_starts > 0 ? "not available | " : "") << paper << " | " << manual << " |\n";
      continue;
    }
    md << "| " << label << (m.value("reference", false) ? " (reference)" : "") << " | " << captures_cell(m, "inprocess", n)
       << " | ";
    if (sim) md << captures_cell(m, "sim", n) << " | ";
    if (random_starts > 0) {
      if (m.contains("hj_random_starts")) {
        const auto& t = m["hj_random_starts"];
        md << fixed(t.value("captured", 0.0), 3) << " / " << fixed(t.value("attacker_arrived", 0.0), 3) << " | ";
      } else {
        md << "- | ";
      }
    }
    md << paper << " | " << manual << " |\n";
  }
  md << "\nThe paper's counts are the authors' real TurtleBot3 runs (REFERENCE.md 2); PPO has no real-robot row there.";
  if (random_starts > 0)
    md << " Random starts: the training's start distribution (attacker and defender uniform on [-1, 1]^2, headings "
          "uniform), seed 0, against the same HJ attacker; many of them are inside the attacker's reach-avoid set, "
          "where no defender wins";
  if (random_starts > 0 && e.contains("hj_check") && e["hj_check"].contains("random_starts_outside"))
    md << " (the 1v1 value gives the defender " << fixed(e["hj_check"]["random_starts_outside"].get<double>(), 3)
       << " of them)";
  if (random_starts > 0) md << ".";
  md << "\n\n";

  md << "## The games\n\n";
  const auto hj = e.value("hj_check", json::object());
  md << "Start states and the HJ check: V_1v1 is the 6D reach-avoid value (`" << hj.value("value_function", std::string("?"))
     << "`, " << hj.value("points", 0) << "^6 nodes, horizon " << fixed(hj.value("horizon", 0.0), 1)
     << " s) at the start; V > 0 means outside the attacker's reach-avoid set (the defender can win), which the "
        "protocol requires.";
  if (hj.contains("all_outside"))
    md << (hj.value("all_outside", false) ? " Every start is outside." : " **Not every start is outside** (see the table).");
  md << "\n\n| game | xA, yA, thA | xD, yD, thD | V_1v1 |";
  std::vector<std::pair<std::string, const json*>> cols;
  for (const auto& m : methods) {
    if (!m.value("available", false)) continue;
    const std::string label = m.value("label", m.value("name", std::string("?")));
    if (m.contains("inprocess")) cols.push_back({label + (sim ? " (in-process)" : ""), &m["inprocess"]});
    if (sim && m.contains("sim")) cols.push_back({label + " (robots)", &m["sim"]});
  }
  for (const auto& c : cols) md << " " << c.first << " |";
  md << "\n|---|---|---|---|";
  for (std::size_t k = 0; k < cols.size(); ++k) md << "---|";
  md << "\n";
  const auto values = hj.value("values", json::array());
  for (std::size_t k = 0; k < n; ++k) {
    const auto& s = starts[k];
    md << "| " << k + 1 << " | " << fixed(s[0].get<double>(), 2) << ", " << fixed(s[1].get<double>(), 2) << ", "
       << fixed(s[2].get<double>(), 2) << " | " << fixed(s[3].get<double>(), 2) << ", " << fixed(s[4].get<double>(), 2)
       << ", " << fixed(s[5].get<double>(), 2) << " | "
       << (k < values.size() && values[k].is_number() ? fixed(values[k].get<double>(), 3) : std::string("n/a")) << " |";
    for (const auto& c : cols) {
      const auto games = c.second->value("games", json::array());
      if (k < games.size()) {
        md << " " << outcome_short(games[k].value("outcome", std::string("?"))) << " "
           << fixed(games[k].value("duration", 0.0), 2) << " s |";
      } else {
        md << " - |";
      }
    }
    md << "\n";
  }
  md << "\n";

  const auto figures = e.value("figures", json::object());
  if (figures.contains("trajectories") && figures["trajectories"].is_string()) {
    md << "## Trajectories\n\n";
    md << "One column per method, " << (sim ? "in-process above, the simulated robots through the bridge below" : "in-process")
       << "; red: the attacker from its start (circle), blue: the defender from its start (square), green: the "
          "destination; a grey circle of the capture radius marks a capture, a filled red dot an arrival.\n\n";
    md << "![trajectories](" << figures["trajectories"].get<std::string>() << ")\n\n";
  }
  report::not_available_section(md, unavailable);

  report::record_heading(md, e);
  md << "\n- started: " << e.value("started", std::string("?")) << ", wall time "
     << fixed(e.value("wall_seconds", 0.0), 1) << " s\n";
  md << "- seed " << e.value("seed", 0ULL) << ", " << e.value("steps", 0LL) << " steps per method; value functions `"
     << e.value("value_functions", std::string("?")) << "`";
  if (hj.contains("solve_seconds"))
    md << "; 1v1 check solved in " << fixed(hj.value("solve_seconds", 0.0), 1) << " s"
       << (hj.value("reused", false) ? " (reused)" : "");
  md << "\n";
  for (const auto& m : methods) {
    if (m.value("reference", false) || !m.value("available", false)) continue;
    md << "- " << m.value("label", std::string("?")) << ": `" << m.value("config", std::string("?")) << "` (sha256 "
       << m.value("config_sha256", std::string("?")).substr(0, 12) << "), " << m.value("algorithm", std::string("?"))
       << ", train " << fixed(m.value("train_seconds", 0.0), 1) << " s" << (m.value("reused", false) ? " (reused)" : "");
    if (m.contains("training_evaluation") && m["training_evaluation"].is_object()) {
      const auto& t = m["training_evaluation"];
      md << "; random starts against its training attacker: capture rate "
         << fixed(t.value("captured", 0.0), 3) << ", arrival rate " << fixed(t.value("attacker_arrived", 0.0), 3);
    }
    md << "\n";
  }
  md << "- experiment.json holds every number above; games/ every game's states.\n";
  return md.str();
}

}  // namespace hjarl::eval
