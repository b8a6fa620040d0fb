#include "hjarl/eval/capture_map.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "figure_common.hpp"

namespace hjarl::eval {

double CaptureMapResult::capture_fraction() const {
  return games.empty() ? NAN : static_cast<double>(captured) / static_cast<double>(games.size());
}

double CaptureMapResult::hj_defender_win_fraction() const {
  return games.empty() ? NAN
                       : static_cast<double>(agreement.both + agreement.predicted_only) / static_cast<double>(games.size());
}

hj::Slice attacker_slice(hj::ValueFunctionSource& vf, std::array<double, 2> defender) {
  const hj::Grid& g = vf.grid();
  hj::Slice s;
  s.nx = g.points(0);
  s.ny = g.points(1);
  s.x_lo = g.lo(0);
  s.x_hi = g.lo(0) + g.spacing(0) * (s.nx - 1);
  s.y_lo = g.lo(1);
  s.y_hi = g.lo(1) + g.spacing(1) * (s.ny - 1);
  std::vector<double> states;
  states.reserve(static_cast<std::size_t>(s.nx) * s.ny * 4);
  for (int j = 0; j < s.ny; ++j) {
    for (int i = 0; i < s.nx; ++i) {
      states.insert(states.end(), {g.lo(0) + i * g.spacing(0), g.lo(1) + j * g.spacing(1), defender[0], defender[1]});
    }
  }
  hj::ValueQueryResult r;
  vf.query(states, {}, r);
  s.values = r.values;
  return s;
}

CaptureMapResult capture_map(Defender& defender, sim::DisturbanceSource& attacker, hj::ValueFunctionSource& vf_1v1,
                             const CaptureMapConfig& config, const ProgressCallback& progress) {
  if (vf_1v1.state_dim() != 4) {
    throw std::invalid_argument("capture_map: value function \"" + vf_1v1.info().name + "\" has " +
                                std::to_string(vf_1v1.state_dim()) + " dimensions, expected 4 (xA, yA, xD, yD)");
  }
  const double half = config.env.map_half_width;
  for (const double c : config.defender) {
    if (!(std::fabs(c) <= half)) {
      throw std::invalid_argument("capture_map: defender position (" + std::to_string(config.defender[0]) + ", " +
                                  std::to_string(config.defender[1]) + ") is off the map [-" + std::to_string(half) +
                                  ", " + std::to_string(half) + "]^2");
    }
  }
  const Lattice& lat = config.lattice;
  if (lat.points < 1 || !(lat.step > 0) || std::fabs(lat.lo) > half || std::fabs(lat.hi()) > half) {
    throw std::invalid_argument("capture_map: the lattice must have points >= 1, step > 0 and lie on the map");
  }
  const auto started = std::chrono::steady_clock::now();
  CaptureMapResult out;
  out.config = config;
  out.defender_name = defender.name();
  out.attacker_name = attacker.name();
  out.value_function_name = vf_1v1.info().name;

  // Every start is set explicitly: the training start distribution (boundary_starts) does not apply here.
  sim::ReachAvoidSigConfig env_config = config.env;
  env_config.boundary_starts = {};
  sim::ReachAvoidSig env(env_config);
  env.set_disturbance(&attacker);
  sim::RandomStream rng(1);  // only for reset(); every start is then set explicitly
  std::vector<float> obs(static_cast<std::size_t>(env.spec().observation.dim())), action(2);
  const auto total = static_cast<std::int64_t>(lat.points) * lat.points;
  out.games.reserve(static_cast<std::size_t>(total));
  std::vector<double> starts;
  starts.reserve(static_cast<std::size_t>(total) * 4);
  for (int j = 0; j < lat.points; ++j) {
    for (int i = 0; i < lat.points; ++i) {
      starts.insert(starts.end(), {lat.at(i), lat.at(j), config.defender[0], config.defender[1]});
    }
  }
  hj::ValueQueryResult labels;
  vf_1v1.query(starts, {}, labels);

  std::vector<bool> captured, predicted;
  for (std::int64_t k = 0; k < total; ++k) {
    GameRecord g;
    g.xA = starts[static_cast<std::size_t>(4 * k)];
    g.yA = starts[static_cast<std::size_t>(4 * k + 1)];
    g.hj_value = labels.values[static_cast<std::size_t>(k)];
    g.hj_defender_wins = g.hj_value >= 0;
    env.reset(rng, obs);
    env.set_state(std::span<const double>(starts).subspan(static_cast<std::size_t>(4 * k), 4), obs);
    for (;;) {
      defender.act(obs, env.state(), action);
      const sim::StepResult r = env.step(action, obs);
      g.episode_return += r.reward;
      if (r.terminated || r.truncated) {
        g.outcome = r.info.outcome;
        break;
      }
    }
    g.steps = env.steps();
    if (g.outcome == sim::Outcome::captured) ++out.captured;
    else if (g.outcome == sim::Outcome::attacker_arrived) ++out.arrived;
    else ++out.timeouts;
    captured.push_back(g.outcome == sim::Outcome::captured);
    predicted.push_back(g.hj_defender_wins);
    out.games.push_back(g);
    if (progress) progress(k + 1, total);
  }
  out.agreement = binary_agreement(captured, predicted);
  out.value_slice = attacker_slice(vf_1v1, config.defender);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

nlohmann::json to_json(const CaptureMapResult& r) {
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json games = nlohmann::json::array();
  for (const auto& g : r.games) {
    games.push_back({g.xA, g.yA, std::string(sim::outcome_name(g.outcome)), g.steps, g.hj_value});
  }
  const auto& a = r.agreement;
  return {
      {"kind", "capture_map"},
      {"defender", r.defender_name},
      {"attacker", r.attacker_name},
      {"value_function", r.value_function_name},
      {"defender_position", r.config.defender},
      {"lattice", {{"lo", r.config.lattice.lo}, {"hi", r.config.lattice.hi()}, {"step", r.config.lattice.step},
                   {"points", r.config.lattice.points}}},
      {"games", r.games_played()},
      {"captured", r.captured},
      {"arrived", r.arrived},
      {"timeouts", r.timeouts},
      {"capture_fraction", num(r.capture_fraction())},
      {"hj_defender_win_fraction", num(r.hj_defender_win_fraction())},
      {"hj_defender_wins", a.both + a.predicted_only},
      // Capture against the HJ label "defender wins": precision = P(HJ says defender wins | captured),
      // recall = P(captured | HJ says defender wins), agreement = P(captured == HJ label).
      {"agreement", {{"precision", num(a.precision())}, {"recall", num(a.recall())}, {"agreement", num(a.agreement())},
                     {"captured_and_hj_defender_wins", a.both}, {"captured_but_hj_attacker_wins", a.observed_only},
                     {"not_captured_but_hj_defender_wins", a.predicted_only}, {"neither", a.neither}}},
      {"seconds", r.seconds},
      {"per_start_fields", {"xA", "yA", "outcome", "steps", "V_1v1"}},
      {"per_start", games},
  };
}

// ---------------------------------------------------------------------------------------------- figure

namespace {
cv::Scalar bgr(const std::array<int, 3>& c) { return {double(c[0]), double(c[1]), double(c[2])}; }

std::string fmt(double x, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}
}  // namespace

void write_capture_map_png(const CaptureMapResult& r, const std::filesystem::path& png, const MapFigureLayout& L) {
  cv::Mat img(L.height, L.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto px = [&](double x, double y) {
    const auto p = L.to_pixel(x, y);
    return cv::Point2d(p[0], p[1]);
  };
  // Cells: one lattice step wide, centred on each start. Edge k sits at lo - step/2 + k step; each edge's pixel is
  // computed once so neighbouring cells share it (no seams from rounding the same edge two ways).
  const Lattice& lat = r.config.lattice;
  const auto edge_x = [&](int k) { return static_cast<int>(std::lround(L.to_pixel(lat.lo + lat.step * (k - 0.5), 0)[0])); };
  const auto edge_y = [&](int k) { return static_cast<int>(std::lround(L.to_pixel(0, lat.lo + lat.step * (k - 0.5))[1])); };
  for (std::size_t k = 0; k < r.games.size(); ++k) {
    const auto& g = r.games[k];
    const int i = static_cast<int>(k) % lat.points, j = static_cast<int>(k) / lat.points;
    const auto& c = g.outcome == sim::Outcome::captured           ? kCaptureColour
                    : g.outcome == sim::Outcome::attacker_arrived ? kArrivalColour
                                                                  : kTimeoutColour;
    // Pixels [x0, x1) x [y1, y0): y grows downwards.
    cv::rectangle(img, cv::Point(edge_x(i), edge_y(j + 1)), cv::Point(edge_x(i + 1) - 1, edge_y(j) - 1), bgr(c),
                  cv::FILLED);
  }
  // Destination rectangles and the defender's capture disk.
  for (const auto& d : r.config.env.destinations) {
    figure::draw_rectangle(img, px(d.x_min, d.y_max), px(d.x_max, d.y_min), cv::Scalar(0, 0, 0), 2);
  }
  const cv::Point2d pd = px(r.config.defender[0], r.config.defender[1]);
  figure::draw_circle(img, pd, r.config.env.capture_radius / (2 * L.half_width) * L.size, bgr(kDefenderColour), 1);
  // The HJ zero level over the cells.
  for (const auto& s : hj::level_segments(r.value_slice, 0.0)) {
    figure::draw_line(img, px(s[0], s[1]), px(s[2], s[3]), bgr(kZeroLevelColour), 3);
  }
  cv::drawMarker(img, cv::Point(int(std::lround(pd.x)), int(std::lround(pd.y))), bgr(kDefenderColour),
                 cv::MARKER_STAR, 18, 2, cv::LINE_AA);
  figure::draw_axes(img, L.left, L.top, L.size, L.size, -L.half_width, L.half_width, -L.half_width, L.half_width,
                    "x_A", "y_A");

  // Title and numbers.
  figure::put_text_centred(img, "Capture map: " + r.defender_name + " vs " + r.attacker_name,
                           L.left + L.size / 2, 30, 0.7, 2);
  const auto& a = r.agreement;
  figure::put_text_centred(img,
                           "defender at (" + fmt(r.config.defender[0], 2) + ", " + fmt(r.config.defender[1], 2) +
                               ")   capture " + fmt(r.capture_fraction()) + "   HJ defender-win " +
                               fmt(r.hj_defender_win_fraction()),
                           L.left + L.size / 2, 58, 0.5, 1);
  figure::put_text_centred(img,
                           "recall of HJ defender-win starts " + fmt(a.recall()) + "   precision " + fmt(a.precision()) +
                               "   timeouts " + std::to_string(r.timeouts),
                           L.left + L.size / 2, 78, 0.5, 1);
  // Legend under the x axis label.
  int y = L.top + L.size + 70;
  int x = L.left;
  const auto swatch = [&](const std::array<int, 3>& c, const std::string& label) {
    cv::rectangle(img, cv::Point(x, y - 12), cv::Point(x + 18, y + 4), bgr(c), cv::FILLED);
    cv::rectangle(img, cv::Point(x, y - 12), cv::Point(x + 18, y + 4), cv::Scalar(90, 90, 90), 1);
    figure::put_text(img, label, x + 26, y, 0.5, 1);
    x += 26 + figure::text_width(label, 0.5, 1) + 24;
  };
  swatch(kCaptureColour, "capture (" + std::to_string(r.captured) + ")");
  swatch(kArrivalColour, "arrival (" + std::to_string(r.arrived) + ")");
  swatch(kTimeoutColour, "timeout (" + std::to_string(r.timeouts) + ")");
  y += 30;
  x = L.left;
  cv::line(img, cv::Point(x, y - 4), cv::Point(x + 30, y - 4), bgr(kZeroLevelColour), 3, cv::LINE_AA);
  figure::put_text(img, "V_1v1 = 0 (inside: attacker wins)", x + 38, y, 0.5, 1);
  x += 38 + figure::text_width("V_1v1 = 0 (inside: attacker wins)", 0.5, 1) + 24;
  cv::drawMarker(img, cv::Point(x + 9, y - 4), bgr(kDefenderColour), cv::MARKER_STAR, 16, 2, cv::LINE_AA);
  figure::put_text(img, "defender", x + 26, y, 0.5, 1);
  x += 26 + figure::text_width("defender", 0.5, 1) + 24;
  cv::rectangle(img, cv::Point(x, y - 12), cv::Point(x + 18, y + 4), cv::Scalar(0, 0, 0), 2);
  figure::put_text(img, "destination", x + 26, y, 0.5, 1);
  figure::write_png(img, png);
}

}  // namespace hjarl::eval
