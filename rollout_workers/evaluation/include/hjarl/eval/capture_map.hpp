#pragma once
// Capture maps of the SIG reach-avoid game (the paper's "game performances" figure, REFERENCE.md 5): the defender
// starts at a fixed position, the attacker at every node of a lattice (the paper's 39 x 39, -0.95 .. 0.95 step
// 0.05), each game is played to its end (capture, arrival or the time limit) by the deterministic defender against
// the chosen attacker, and each start is labelled by the HJ prediction, V_1v1(xA, yA, xD, yD) >= 0 (the defender
// wins under optimal play; V < 0: the attacker does).
//
// Starts are played as they are, including the few inside the destination (the attacker arrives at the first step)
// or within the capture radius (captured at once): the paper's lattice has them, and their HJ labels agree with
// those outcomes. Timeouts are counted and reported, never folded into either side.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/eval/metrics.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/hj/plot.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/disturbance_source.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"

namespace hjarl::eval {

// points x points attacker starts (x, y) = (lo + i step, lo + j step).
struct Lattice {
  double lo = -0.95;
  double step = 0.05;
  int points = 39;
  double at(int i) const { return lo + step * i; }
  double hi() const { return at(points - 1); }
};

struct CaptureMapConfig {
  std::array<double, 2> defender{0.5, 0.0};
  Lattice lattice;
  sim::ReachAvoidSigConfig env;  // the game (speeds, capture radius, destination, time limit)
};

struct GameRecord {
  double xA = 0, yA = 0;
  sim::Outcome outcome = sim::Outcome::running;  // captured, attacker_arrived or time_limit
  int steps = 0;
  double episode_return = 0;
  double hj_value = 0;             // V_1v1 at the start
  bool hj_defender_wins = false;   // hj_value >= 0
};

struct CaptureMapResult {
  CaptureMapConfig config;
  std::string defender_name, attacker_name, value_function_name;
  std::vector<GameRecord> games;  // row-major over the lattice: index j * points + i (i along x, j along y)
  std::int64_t captured = 0, arrived = 0, timeouts = 0;
  BinaryAgreement agreement;       // observed: captured; predicted: HJ says the defender wins
  hj::Slice value_slice;           // V_1v1 over (xA, yA) at the defender's position, on the value grid's nodes
  double seconds = 0;

  std::int64_t games_played() const { return static_cast<std::int64_t>(games.size()); }
  double capture_fraction() const;
  double hj_defender_win_fraction() const;
};

using ProgressCallback = std::function<void(std::int64_t done, std::int64_t total)>;

// Plays every start of the lattice with one environment (sim::ReachAvoidSig of config.env) whose adversary is
// `attacker` (bound here). vf_1v1 is the 4D value function that labels the starts and gives the zero level.
// Throws std::invalid_argument for a defender position off the map or a value function that is not 4D.
CaptureMapResult capture_map(Defender& defender, sim::DisturbanceSource& attacker, hj::ValueFunctionSource& vf_1v1,
                             const CaptureMapConfig& config, const ProgressCallback& progress = {});

// The slice of a 4D SIG value function over (xA, yA) at a fixed defender position, on the grid's (xA, yA) nodes
// (any ValueFunctionSource: file or service), for contours.
hj::Slice attacker_slice(hj::ValueFunctionSource& vf_1v1, std::array<double, 2> defender);

// The numbers of the map: counts, capture fraction, HJ-predicted defender-win fraction, precision / recall of
// capture against the HJ prediction, timeouts, and the per-start outcomes ("games": [[xA, yA, outcome, steps,
// V], ...]).
nlohmann::json to_json(const CaptureMapResult& result);

// Where the figure puts things, so tests can look at pixels: the square plot area [-half, half]^2 of the map
// spans `size` pixels from (left, top), y up.
struct MapFigureLayout {
  int width = 760, height = 860;
  int left = 100, top = 90, size = 600;
  double half_width = 1.0;
  std::array<double, 2> to_pixel(double x, double y) const {
    return {left + (x + half_width) / (2 * half_width) * size, top + (half_width - y) / (2 * half_width) * size};
  }
};

// Colours (B, G, R) of the capture map: peach for capture and blue for arrival as in the paper, grey timeouts,
// a purple zero level.
inline constexpr std::array<int, 3> kCaptureColour{160, 200, 255};
inline constexpr std::array<int, 3> kArrivalColour{200, 130, 60};
inline constexpr std::array<int, 3> kTimeoutColour{150, 150, 150};
inline constexpr std::array<int, 3> kZeroLevelColour{160, 0, 130};
inline constexpr std::array<int, 3> kDefenderColour{255, 0, 255};

// The PNG: outcome per start as coloured cells (one lattice step wide), the HJ zero level over them, the
// destination rectangle, the defender (star) and its capture radius, axes with ticks, title, legend with counts.
// Creates missing parent directories; throws std::runtime_error naming the path when it cannot write.
void write_capture_map_png(const CaptureMapResult& result, const std::filesystem::path& png,
                           const MapFigureLayout& layout = {});

}  // namespace hjarl::eval
