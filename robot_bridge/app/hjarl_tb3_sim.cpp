// hjarl-tb3-sim: simulated TurtleBot3 Burgers on the robots' own ROS 2 topics (one per --ns). Parses the CLI,
// builds the Tb3SimApp and routes SIGINT/SIGTERM to stop().
#include <csignal>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hjarl/bridge/cli_parsing.hpp"
#include "hjarl/bridge/tb3_sim.hpp"

namespace {
hjarl::bridge::Tb3SimApp* g_app = nullptr;
extern "C" void on_signal(int) {
  if (g_app) g_app->stop();
}
}  // namespace

int main(int argc, char** argv) {
  using namespace hjarl::bridge;
  CLI::App cli{"hjarl-tb3-sim: simulated TurtleBot3 Burgers publishing rt/<ns>/odom and obeying rt/<ns>/cmd_vel"};
  Tb3SimOptions o;
  int domain = -1;
  std::string transport = "automatic";
  std::vector<std::string> namespaces, poses, faults;
  cli.add_option("--domain", domain, "DDS domain id (default: ROS_DOMAIN_ID, else 0)");
  cli.add_option("--transport", transport, "automatic | udp | shm");
  cli.add_option("--profiles", o.profiles_file, "Fast DDS XML profiles file");
  cli.add_option("--ns", namespaces, "robot namespace (repeat for several robots; \"\" for rt/odom)")->required();
  cli.add_option("--pose", poses, "x,y,yaw initial odometry pose per --ns, in the same order (default 0,0,0)");
  cli.add_option("--odom-rate", o.odom_rate, "Hz")->capture_default_str();
  cli.add_option("--physics-rate", o.physics_rate, "Hz")->capture_default_str();
  cli.add_option("--noise-xy", o.noise_xy, "odometry noise, m (standard deviation)")->capture_default_str();
  cli.add_option("--noise-yaw", o.noise_yaw, "odometry noise, rad")->capture_default_str();
  cli.add_option("--latency", o.latency, "odometry latency, s")->capture_default_str();
  cli.add_option("--seed", o.seed, "noise seed")->capture_default_str();
  cli.add_option("--duration", o.duration, "s to run (0: until SIGINT/SIGTERM)")->capture_default_str();
  cli.add_option("--fault", faults, "NS:nan@T | NS:silence@T | NS:push:DX,DY@T (repeatable): rehearse safety stops");
  CLI11_PARSE(cli, argc, argv);
  // stdout carries the JSON lines; every log line goes to stderr.
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl-tb3-sim"));
  try {
    o.domain_id = resolve_domain_id(domain);
    o.transport = hjarl::dds::transport_from_string(transport);
    if (poses.size() > namespaces.size())
      throw std::invalid_argument("--pose given " + std::to_string(poses.size()) + " times for " +
                                  std::to_string(namespaces.size()) + " --ns");
    for (std::size_t i = 0; i < namespaces.size(); ++i) {
      SimRobotOptions r;
      r.ns = namespaces[i];
      if (i < poses.size()) {
        const auto p = parse_numbers("--pose", poses[i], 3);
        r.initial = {p[0], p[1], p[2]};
      }
      o.robots.push_back(r);
    }
    for (const auto& f : faults) o.faults.push_back(parse_fault(f));
    Tb3SimApp app(o);
    g_app = &app;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const int code = app.run();
    g_app = nullptr;
    return code;
  } catch (const std::exception& e) {
    spdlog::error("hjarl-tb3-sim: {}", e.what());
    return 1;
  }
}
