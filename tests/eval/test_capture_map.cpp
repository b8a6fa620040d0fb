#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "eval_test_support.hpp"
#include "hjarl/eval/capture_map.hpp"
#include "hjarl/sim/game_attackers.hpp"

using namespace hjarl;
using namespace hjarl::eval;

namespace {

Lattice coarse_lattice() { return {-0.95, 1.9 / 12, 13}; }  // 13 x 13 starts over the paper's square

// Distance from p to the segment a-b.
double distance_to_segment(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  const double t = len2 > 0 ? std::clamp(((px - ax) * vx + (py - ay) * vy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(px - (ax + t * vx), py - (ay + t * vy));
}

}  // namespace

// The ground truth of the game: under optimal play the HJ value decides the winner. The optimal HJ defender against
// the HJ attacker must therefore capture from starts well inside the defender-win region (V > margin) and lose from
// starts well inside the attacker-win region (V < -margin); the margin keeps away from the coarse grid's boundary.
TEST(CaptureMap, HjDefenderAgainstHjAttackerFollowsTheHjPrediction) {
  hj::LocalValueFunction v1v1(test::sig_1v1()), a1v1(test::sig_1v1()), a1v0(test::sig_1v0());
  // Near (0.5, 0) the attacker wins only around the destination (a handful of the 169 starts); from (-0.5, -0.5)
  // it wins on about half the map.
  struct Case {
    std::array<double, 2> defender;
    int min_attacker_starts;
  };
  for (const auto& [defender, min_attacker_starts] : {Case{{0.5, 0.0}, 1}, Case{{-0.5, -0.5}, 40}}) {
    HjDefender hjd(v1v1);
    sim::SigHjAttacker attacker(a1v1, a1v0);
    CaptureMapConfig cfg;
    cfg.defender = defender;
    cfg.lattice = coarse_lattice();
    const auto r = capture_map(hjd, attacker, v1v1, cfg);
    ASSERT_EQ(r.games_played(), 169);
    int safe_defender = 0, defender_won = 0, safe_attacker = 0, attacker_won = 0;
    for (const auto& g : r.games) {
      if (g.hj_value > 0.05) {
        ++safe_defender;
        defender_won += g.outcome == sim::Outcome::captured;
      } else if (g.hj_value < -0.05) {
        ++safe_attacker;
        attacker_won += g.outcome == sim::Outcome::attacker_arrived;
      }
    }
    SCOPED_TRACE("defender at " + std::to_string(defender[0]) + ", " + std::to_string(defender[1]));
    ASSERT_GE(safe_defender, 20);
    ASSERT_GE(safe_attacker, min_attacker_starts);
    EXPECT_GE(defender_won, 0.97 * safe_defender) << defender_won << " of " << safe_defender;
    EXPECT_GE(attacker_won, 0.97 * safe_attacker) << attacker_won << " of " << safe_attacker;
    EXPECT_GT(hjd.gradient_steps(), 0);
  }
}

// A defender that stands still against the scripted attacker (straight for the nearest destination point at full
// speed): plane geometry says who wins. The attacker is captured iff its straight path passes within the capture
// radius of the defender before it arrives; starts inside the destination arrive at once, starts within the radius
// are captured at once.
TEST(CaptureMap, StandingDefenderAgainstTheScriptedAttackerMatchesGeometry) {
  hj::LocalValueFunction v1v1(test::sig_1v1());
  StandingDefender standing;
  sim::ScriptedAttacker attacker;
  CaptureMapConfig cfg;
  cfg.defender = {0.0, 0.0};
  cfg.lattice = coarse_lattice();
  const auto r = capture_map(standing, attacker, v1v1, cfg);
  const hj::Rectangle dest = cfg.env.destinations[0];
  const double radius = cfg.env.capture_radius, step = cfg.env.attacker_speed * cfg.env.dt;
  int checked_arrivals = 0, checked_captures = 0;
  for (const auto& g : r.games) {
    const double px = std::clamp(g.xA, dest.x_min, dest.x_max), py = std::clamp(g.yA, dest.y_min, dest.y_max);
    const double miss = distance_to_segment(cfg.defender[0], cfg.defender[1], g.xA, g.yA, px, py);
    const double start_distance = std::hypot(g.xA - cfg.defender[0], g.yA - cfg.defender[1]);
    if (start_distance <= radius - step) {
      EXPECT_EQ(g.outcome, sim::Outcome::captured) << g.xA << ", " << g.yA;
      EXPECT_EQ(g.steps, 1);
      ++checked_captures;
    } else if (miss > radius + step) {
      EXPECT_EQ(g.outcome, sim::Outcome::attacker_arrived) << g.xA << ", " << g.yA;
      // Straight at vA: the path length over the step length, rounded up (one step when already inside).
      const int expected_steps = std::max(1, static_cast<int>(std::ceil(std::hypot(px - g.xA, py - g.yA) / step - 1e-9)));
      EXPECT_NEAR(g.steps, expected_steps, 1) << g.xA << ", " << g.yA;
      ++checked_arrivals;
    } else if (miss < radius - step) {
      EXPECT_EQ(g.outcome, sim::Outcome::captured) << g.xA << ", " << g.yA;
      ++checked_captures;
    }
  }
  EXPECT_GE(checked_arrivals, 120);
  EXPECT_GE(checked_captures, 5);  // the start on the defender and the starts whose path crosses it (south-west)
  EXPECT_EQ(r.timeouts, 0);
}

TEST(CaptureMap, JsonCountsAndFractionsAgreeWithThePerStartOutcomes) {
  hj::LocalValueFunction v1v1(test::sig_1v1());
  StandingDefender standing;
  sim::ScriptedAttacker attacker;
  CaptureMapConfig cfg;
  cfg.defender = {0.3, 0.0};
  cfg.lattice = coarse_lattice();
  const auto r = capture_map(standing, attacker, v1v1, cfg);
  const auto j = to_json(r);
  int captured = 0, arrived = 0, timeouts = 0, predicted = 0, captured_and_predicted = 0;
  for (const auto& g : j.at("per_start")) {
    const std::string outcome = g.at(2);
    const bool hj_defender = g.at(4).get<double>() >= 0;
    captured += outcome == "captured";
    arrived += outcome == "attacker_arrived";
    timeouts += outcome == "time_limit";
    predicted += hj_defender;
    captured_and_predicted += hj_defender && outcome == "captured";
  }
  EXPECT_EQ(j.at("games").get<int>(), 169);
  EXPECT_EQ(captured + arrived + timeouts, 169);
  EXPECT_EQ(j.at("captured").get<int>(), captured);
  EXPECT_EQ(j.at("arrived").get<int>(), arrived);
  EXPECT_EQ(j.at("timeouts").get<int>(), timeouts);
  EXPECT_DOUBLE_EQ(j.at("capture_fraction").get<double>(), captured / 169.0);
  EXPECT_DOUBLE_EQ(j.at("hj_defender_win_fraction").get<double>(), predicted / 169.0);
  EXPECT_DOUBLE_EQ(j.at("agreement").at("recall").get<double>(), double(captured_and_predicted) / predicted);
  EXPECT_DOUBLE_EQ(j.at("agreement").at("precision").get<double>(), double(captured_and_predicted) / captured);
  // A standing defender captures only what runs into it: far fewer starts than HJ says a good defender could.
  EXPECT_LT(captured, predicted);
}

// The figure: its size, an outcome colour at cell centres away from every overlay, and the zero level drawn where
// V_1v1 changes sign.
TEST(CaptureMap, FigureShowsOutcomesAndTheZeroLevelWhereTheValueChangesSign) {
  hj::LocalValueFunction v1v1(test::sig_1v1()), a1v1(test::sig_1v1()), a1v0(test::sig_1v0());
  HjDefender hjd(v1v1);
  sim::SigHjAttacker attacker(a1v1, a1v0);
  CaptureMapConfig cfg;
  cfg.defender = {-0.5, -0.5};
  cfg.lattice = coarse_lattice();
  const auto r = capture_map(hjd, attacker, v1v1, cfg);
  const auto png = test::fresh_dir("capture_png") / "map.png";
  const MapFigureLayout layout;
  write_capture_map_png(r, png, layout);
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, layout.width);
  EXPECT_EQ(img.rows, layout.height);
  const auto pixel = [&](double x, double y) {
    const auto p = layout.to_pixel(x, y);
    const auto v = img.at<cv::Vec3b>(static_cast<int>(std::lround(p[1])), static_cast<int>(std::lround(p[0])));
    return std::array<int, 3>{v[0], v[1], v[2]};
  };
  const auto segments = hj::level_segments(r.value_slice, 0.0);
  ASSERT_FALSE(segments.empty());
  const auto near_contour = [&](double x, double y, double d) {
    for (const auto& s : segments) {
      if (distance_to_segment(x, y, s[0], s[1], s[2], s[3]) < d) return true;
    }
    return false;
  };
  // Cell centres far from the contour, the destination and the defender show their outcome's colour exactly.
  int cells = 0;
  for (const auto& g : r.games) {
    if (near_contour(g.xA, g.yA, 0.03) || std::hypot(g.xA - cfg.defender[0], g.yA - cfg.defender[1]) < 0.2 ||
        (g.xA > 0.55 && g.xA < 0.85 && g.yA > 0.05 && g.yA < 0.35)) {
      continue;
    }
    const auto& c = g.outcome == sim::Outcome::captured           ? kCaptureColour
                    : g.outcome == sim::Outcome::attacker_arrived ? kArrivalColour
                                                                  : kTimeoutColour;
    EXPECT_EQ(pixel(g.xA, g.yA), c) << g.xA << ", " << g.yA;
    ++cells;
  }
  EXPECT_GE(cells, 100);
  const auto is_zero_level = [](const cv::Vec3b& v) {
    return std::abs(v[0] - kZeroLevelColour[0]) <= 12 && v[1] <= 12 && std::abs(v[2] - kZeroLevelColour[2]) <= 12;
  };
  // On the contour: the line's colour at segment midpoints (away from the destination's and defender's drawings).
  int midpoints = 0, purple_midpoints = 0;
  for (const auto& s : segments) {
    const double x = (s[0] + s[2]) / 2, y = (s[1] + s[3]) / 2;
    if (std::fabs(x) > 0.97 || std::fabs(y) > 0.97 || (x > 0.55 && x < 0.85 && y > 0.05 && y < 0.35)) continue;
    const auto p = layout.to_pixel(x, y);
    ++midpoints;
    purple_midpoints += is_zero_level(img.at<cv::Vec3b>(static_cast<int>(std::lround(p[1])), static_cast<int>(std::lround(p[0]))));
  }
  ASSERT_GE(midpoints, 10);
  EXPECT_GE(purple_midpoints, 0.9 * midpoints);
  // Every pixel of the line's colour is within a few pixels of a sign change of V_1v1 (queried independently).
  hj::ValueQueryResult q;
  const double px_size = 2.0 / layout.size;
  int purple = 0, at_sign_change = 0;
  for (int row = layout.top; row < layout.top + layout.size; row += 3) {
    for (int col = layout.left; col < layout.left + layout.size; col += 3) {
      if (!is_zero_level(img.at<cv::Vec3b>(row, col))) continue;
      ++purple;
      const double x = -1 + (col - layout.left) * px_size, y = 1 - (row - layout.top) * px_size;
      std::vector<double> states;
      for (int dy = -8; dy <= 8; dy += 4) {
        for (int dx = -8; dx <= 8; dx += 4) {
          states.insert(states.end(), {std::clamp(x + dx * px_size, -1.0, 1.0), std::clamp(y + dy * px_size, -1.0, 1.0),
                                       cfg.defender[0], cfg.defender[1]});
        }
      }
      v1v1.query(states, {}, q);
      const auto [lo, hi] = std::minmax_element(q.values.begin(), q.values.end());
      at_sign_change += *lo < 0 && *hi >= 0;
    }
  }
  ASSERT_GE(purple, 50);
  EXPECT_GE(at_sign_change, 0.98 * purple) << at_sign_change << " of " << purple;
}

TEST(CaptureMap, RefusesAFourDimensionalMismatchAndADefenderOffTheMap) {
  hj::LocalValueFunction v1v0(test::sig_1v0()), v1v1(test::sig_1v1());
  StandingDefender standing;
  sim::ScriptedAttacker attacker;
  CaptureMapConfig cfg;
  try {
    capture_map(standing, attacker, v1v0, cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sig_1v0"), std::string::npos) << e.what();
  }
  cfg.defender = {1.5, 0.0};
  try {
    capture_map(standing, attacker, v1v1, cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("off the map"), std::string::npos) << e.what();
  }
  EXPECT_THROW(HjDefender{v1v0}, std::invalid_argument);
}
