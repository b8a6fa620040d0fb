// hjarl-bridge: plays the Dubins reach-avoid game with two ROS 2 robots (TurtleBot3 Burgers or hjarl-tb3-sim)
// over plain DDS. Parses the CLI, builds the BridgeApp and routes SIGINT/SIGTERM to stop(); the app sends zero
// velocity on every exit path.
#include <algorithm>
#include <csignal>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hjarl/bridge/bridge_app.hpp"
#include "hjarl/bridge/cli_parsing.hpp"
#include "hjarl/common/config.hpp"

namespace {
hjarl::bridge::BridgeApp* g_app = nullptr;
extern "C" void on_signal(int) {
  if (g_app) g_app->stop();
}

// Feeds the `bridge:` map of a YAML file into the options not given on the command line, through CLI11's own
// conversions (so a YAML value is checked exactly as the flag would be). Unknown keys are errors.
void apply_config(CLI::App& cli, const std::string& path) {
  auto doc = hjarl::config::load_file(path);
  const auto bridge = doc.root().child("bridge");
  for (CLI::Option* opt : cli.get_options()) {
    std::string key = opt->get_single_name();
    if (key == "help" || key == "config" || key == "dry-run") continue;
    std::replace(key.begin(), key.end(), '-', '_');
    if (!bridge.has(key) || opt->count() > 0) continue;  // absent, or the command line wins
    const auto node = bridge.at(key);
    std::string value;
    if (node.is_sequence()) {
      for (double v : node.as<std::vector<double>>()) value += (value.empty() ? "" : ",") + CLI::detail::to_string(v);
    } else {
      value = node.as<std::string>();
    }
    try {
      opt->add_result(value);
      opt->run_callback();
    } catch (const CLI::Error& e) {
      throw std::invalid_argument(path + ": bridge." + key + ": " + e.what());
    }
  }
  doc.check_all_used();
}

hjarl::bridge::ArenaFrame frame_from(const std::string& flag, const std::string& text) {
  const auto v = hjarl::bridge::parse_numbers(flag, text, 3);
  return {v[0], v[1], v[2]};
}
}  // namespace

int main(int argc, char** argv) {
  using namespace hjarl::bridge;
  CLI::App cli{"hjarl-bridge: the Dubins reach-avoid game on two ROS 2 robots (rt/<ns>/odom in, rt/<ns>/cmd_vel out)"};
  BridgeOptions o;
  int domain = -1;
  std::string transport = "automatic", arena = "0,0,0", defender_frame, attacker_frame, destination;
  double turn_rate = 1.0, attacker_turn_rate = -1.0, speed = 0.22, time_limit = 15.0, capture = 0.30;
  cli.add_option("--domain", domain, "DDS domain id (default: ROS_DOMAIN_ID, else 0)");
  cli.add_option("--transport", transport, "automatic | udp | shm");
  cli.add_option("--profiles", o.profiles_file, "Fast DDS XML profiles file");
  cli.add_option("--defender-ns", o.defender_ns, "defender's ROS 2 namespace (empty: rt/odom, rt/cmd_vel)")->capture_default_str();
  cli.add_option("--attacker-ns", o.attacker_ns, "attacker's ROS 2 namespace")->capture_default_str();
  cli.add_option("--defender", o.defender, "pursuit (rehearsal) or an exported policy folder (hjarl train)")->capture_default_str();
  cli.add_option("--attacker", o.attacker, "hj (1v0 value function, bang-bang) | scripted | manual (observed only)")->capture_default_str();
  cli.add_option("--value-function", o.value_function, "dubins_1v0 file for --attacker hj");
  cli.add_option("--turn-rate", turn_rate, "turn-rate limit of the defender (and attacker), rad/s, <= 2.84")->capture_default_str();
  cli.add_option("--attacker-turn-rate", attacker_turn_rate, "attacker's turn-rate limit (default: --turn-rate)");
  cli.add_option("--speed", speed, "constant forward speed, m/s, <= 0.22")->capture_default_str();
  cli.add_option("--arena", arena, "x,y,rotation: the arena centre and game x axis in both robots' odometry frames")->capture_default_str();
  cli.add_option("--defender-frame", defender_frame, "x,y,rotation for the defender's odometry frame only");
  cli.add_option("--attacker-frame", attacker_frame, "x,y,rotation for the attacker's odometry frame only");
  std::string defender_start, attacker_start;
  auto* ds = cli.add_option("--defender-start", defender_start,
                            "x,y,heading in the game frame where the defender's odometry was zeroed (booted)");
  auto* as = cli.add_option("--attacker-start", attacker_start, "the same for the attacker");
  cli.get_option("--defender-frame")->excludes(ds);
  cli.get_option("--attacker-frame")->excludes(as);
  std::string starts;
  cli.add_option("--starts", starts, "protocol file (configs/bridge/seven_games.csv): one game per start state, each "
                                     "begun once the robots stand still at it");
  cli.add_option("--start-tolerance", o.start_tolerance_xy, "m from a protocol start")->capture_default_str();
  cli.add_option("--start-heading-tolerance", o.start_tolerance_heading, "rad from a protocol start")->capture_default_str();
  cli.add_option("--destination", destination, "xmin,xmax,ymin,ymax of the destination (game frame)");
  cli.add_option("--capture-radius", capture, "m")->capture_default_str();
  cli.add_option("--time-limit", time_limit, "s per game")->capture_default_str();
  cli.add_option("--stale-after", o.game.safety.stale_after, "s without odometry before stopping")->capture_default_str();
  cli.add_option("--estop-topic", o.estop_topic, "std_msgs/Bool: data true stops both robots (latched)")->capture_default_str();
  cli.add_option("--log", o.log_path, "JSON-lines file, one line per game (appended)")->capture_default_str();
  cli.add_option("--games", o.games, "games to play")->capture_default_str();
  cli.add_option("--pause", o.pause_between_games, "s of zero commands between games")->capture_default_str();
  cli.add_option("--start-timeout", o.start_timeout, "s to wait for both robots' odometry")->capture_default_str();
  cli.add_option("--rate", o.rate, "control rate, Hz")->capture_default_str();
  std::string config_path;
  bool dry_run = false;
  cli.add_option("--config", config_path,
                 "YAML file with a `bridge:` map of these options, keys as the flags with '_' (defender_ns, turn_rate, "
                 "arena: [x, y, rot], ...); flags on the command line win");
  cli.add_flag("--dry-run", dry_run, "print the effective options as JSON and exit before any DDS entity exists");
  CLI11_PARSE(cli, argc, argv);
  // stdout carries the JSON lines; every log line goes to stderr.
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl-bridge"));

  try {
    if (!config_path.empty()) apply_config(cli, config_path);
    if (!defender_frame.empty() && !defender_start.empty())
      throw std::invalid_argument("defender_frame and defender_start both given: they set the same frame");
    if (!attacker_frame.empty() && !attacker_start.empty())
      throw std::invalid_argument("attacker_frame and attacker_start both given: they set the same frame");
    o.domain_id = resolve_domain_id(domain);
    o.transport = hjarl::dds::transport_from_string(transport);
    o.defender_frame = o.attacker_frame = frame_from("--arena", arena);
    if (!defender_frame.empty()) o.defender_frame = frame_from("--defender-frame", defender_frame);
    if (!attacker_frame.empty()) o.attacker_frame = frame_from("--attacker-frame", attacker_frame);
    if (!defender_start.empty()) {
      const auto v = parse_numbers("--defender-start", defender_start, 3);
      o.defender_frame = frame_from_start_pose({v[0], v[1], v[2]});
    }
    if (!attacker_start.empty()) {
      const auto v = parse_numbers("--attacker-start", attacker_start, 3);
      o.attacker_frame = frame_from_start_pose({v[0], v[1], v[2]});
    }
    const auto check = [](const char* flag, double value, double limit) {
      if (!(value > 0 && value <= limit))
        throw std::invalid_argument(std::string(flag) + " " + CLI::detail::to_string(value) + ": must be in (0, " +
                                    CLI::detail::to_string(limit) + "] (the TurtleBot3 Burger's limit)");
    };
    check("--speed", speed, kBurgerMaxLinear);
    check("--turn-rate", turn_rate, kBurgerMaxAngular);
    if (attacker_turn_rate != -1.0) check("--attacker-turn-rate", attacker_turn_rate, kBurgerMaxAngular);
    o.game.defender_limits = {speed, turn_rate};
    o.game.attacker_limits = {speed, attacker_turn_rate > 0 ? attacker_turn_rate : turn_rate};
    o.game.game.speed = speed;
    if (!(capture > 0)) throw std::invalid_argument("--capture-radius must be > 0");
    o.game.game.capture_radius = capture;
    if (!(time_limit > 0)) throw std::invalid_argument("--time-limit must be > 0");
    o.game.game.max_steps = static_cast<int>(std::lround(time_limit / o.game.game.dt));
    if (!destination.empty()) {
      const auto d = parse_numbers("--destination", destination, 4);
      if (!(d[0] < d[1] && d[2] < d[3])) throw std::invalid_argument("--destination " + destination + ": need xmin < xmax, ymin < ymax");
      o.game.game.destinations = {{d[0], d[1], d[2], d[3]}};
    }
    if (!(o.game.safety.stale_after > 0)) throw std::invalid_argument("--stale-after must be > 0");
    if (!starts.empty()) {
      o.starts = load_start_states(starts);
      // The operator repositions the robots before every game: give them ten minutes unless told otherwise.
      if (cli.count("--start-timeout") == 0) o.start_timeout = 600.0;
    }
    if (!(o.start_tolerance_xy > 0 && o.start_tolerance_heading > 0))
      throw std::invalid_argument("--start-tolerance and --start-heading-tolerance must be > 0");
    if (dry_run) {
      const auto frame = [](const ArenaFrame& f) { return nlohmann::json{f.origin_x, f.origin_y, f.rotation}; };
      std::vector<nlohmann::json> dest;
      for (const auto& r : o.game.game.destinations) dest.push_back({r.x_min, r.x_max, r.y_min, r.y_max});
      std::cout << nlohmann::json{{"domain", o.domain_id},
                                  {"defender_ns", o.defender_ns},
                                  {"attacker_ns", o.attacker_ns},
                                  {"defender", o.defender},
                                  {"attacker", o.attacker},
                                  {"value_function", o.value_function.string()},
                                  {"defender_frame", frame(o.defender_frame)},
                                  {"attacker_frame", frame(o.attacker_frame)},
                                  {"speed", o.game.game.speed},
                                  {"turn_rate", o.game.defender_limits.max_angular},
                                  {"attacker_turn_rate", o.game.attacker_limits.max_angular},
                                  {"capture_radius", o.game.game.capture_radius},
                                  {"time_limit", o.game.game.max_steps * o.game.game.dt},
                                  {"destinations", dest},
                                  {"stale_after", o.game.safety.stale_after},
                                  {"estop_topic", o.estop_topic},
                                  {"log", o.log_path.string()},
                                  {"games", o.starts.empty() ? o.games : static_cast<int>(o.starts.size())},
                                  {"starts", o.starts.size()},
                                  {"rate", o.rate}}
                       .dump()
                << std::endl;
      return 0;
    }
    BridgeApp app(o);
    g_app = &app;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const int code = app.run();
    g_app = nullptr;
    return code;
  } catch (const std::exception& e) {
    spdlog::error("hjarl-bridge: {}", e.what());
    return 1;
  }
}
