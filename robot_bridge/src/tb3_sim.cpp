#include "hjarl/bridge/tb3_sim.hpp"

#include <chrono>
#include <cmath>
#include <deque>
#include <iostream>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "hjarl/bridge/ros2_wire.hpp"
#include "hjarl/bridge/unicycle.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"

namespace hjarl::bridge {

namespace {
using Twist = geometry_msgs::msg::Twist;
using Odometry = nav_msgs::msg::Odometry;
double system_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

SimFault parse_fault(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("--fault " + text + ": " + why + " (expected NS:nan@T, NS:silence@T or NS:push:DX,DY@T)");
  };
  const auto colon = text.find(':'), at = text.rfind('@');
  if (colon == std::string::npos || at == std::string::npos || at < colon) throw bad("malformed");
  SimFault f;
  f.ns = text.substr(0, colon);
  const std::string kind = text.substr(colon + 1, at - colon - 1);
  try {
    std::size_t used = 0;
    f.at = std::stod(text.substr(at + 1), &used);
    if (used != text.size() - at - 1 || !(f.at >= 0)) throw bad("T must be a time >= 0");
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).rfind("--fault", 0) == 0) throw;
    throw bad("T must be a time >= 0");
  }
  if (kind == "nan") {
    f.kind = SimFault::Kind::nan;
  } else if (kind == "silence") {
    f.kind = SimFault::Kind::silence;
  } else if (kind.rfind("push:", 0) == 0) {
    f.kind = SimFault::Kind::push;
    const auto comma = kind.find(',');
    try {
      if (comma == std::string::npos) throw std::invalid_argument("");
      std::size_t u1 = 0, u2 = 0;
      const std::string sx = kind.substr(5, comma - 5), sy = kind.substr(comma + 1);
      f.dx = std::stod(sx, &u1);
      f.dy = std::stod(sy, &u2);
      if (u1 != sx.size() || u2 != sy.size() || !std::isfinite(f.dx) || !std::isfinite(f.dy)) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw bad("push needs DX,DY in metres");
    }
  } else {
    throw bad("unknown fault \"" + kind + "\"");
  }
  return f;
}

void Tb3SimOptions::validate() const {
  if (robots.empty()) throw std::invalid_argument("--ns: at least one robot namespace is required");
  std::set<std::string> seen;
  for (const auto& r : robots) {
    const std::string n = normalise_namespace(r.ns);
    if (!seen.insert(n).second) throw std::invalid_argument("--ns " + r.ns + " given twice");
    if (!std::isfinite(r.initial.x) || !std::isfinite(r.initial.y) || !std::isfinite(r.initial.yaw))
      throw std::invalid_argument("--pose of " + r.ns + " is not finite");
  }
  if (!(odom_rate > 0 && odom_rate <= 1000)) throw std::invalid_argument("--odom-rate must be in (0, 1000] Hz");
  if (!(physics_rate >= odom_rate && physics_rate <= 10000))
    throw std::invalid_argument("--physics-rate must be in [--odom-rate, 10000] Hz");
  if (!(noise_xy >= 0 && noise_yaw >= 0)) throw std::invalid_argument("--noise-xy and --noise-yaw must be >= 0");
  if (!(latency >= 0 && latency <= 10)) throw std::invalid_argument("--latency must be in [0, 10] s");
  if (!(duration >= 0)) throw std::invalid_argument("--duration must be >= 0");
  for (const auto& f : faults)
    if (!seen.count(normalise_namespace(f.ns))) throw std::invalid_argument("--fault for namespace \"" + f.ns + "\", which no --ns names");
}

Tb3SimApp::Tb3SimApp(Tb3SimOptions options) : options_(std::move(options)) { options_.validate(); }

int Tb3SimApp::run() {
  dds::ParticipantOptions po;
  po.domain_id = options_.domain_id;
  po.name = "hjarl-tb3-sim";
  po.transport = options_.transport;
  po.profiles_file = options_.profiles_file;
  dds::Participant participant(po);

  struct Pending {
    double release;  // steady seconds
    Odometry message;
  };
  struct SimRobot {
    std::string ns, frame, child;
    UnicycleRobot model;
    Command last_received;
    std::uint64_t commands = 0;
    std::unique_ptr<dds::Writer<Odometry>> odom;
    std::unique_ptr<dds::Reader<Twist>> cmd;
    std::deque<Pending> queue;
    bool nan = false, silent = false;
    // Round trip seen by the robot: from publishing an odometry sample to the next command's arrival.
    double last_publish = -1.0;  // steady seconds
    bool answered = true;
    double round_trip_sum = 0.0, round_trip_max = 0.0;
    std::uint64_t round_trips = 0;
  };
  std::mutex mutex;  // the command callbacks run on Fast DDS threads
  std::vector<std::unique_ptr<SimRobot>> robots;
  for (const auto& r : options_.robots) {
    auto robot = std::make_unique<SimRobot>();
    robot->ns = normalise_namespace(r.ns);
    robot->frame = robot->ns.empty() ? "odom" : robot->ns + "/odom";
    robot->child = robot->ns.empty() ? "base_footprint" : robot->ns + "/base_footprint";
    robot->model = UnicycleRobot(r.initial);
    robot->odom = std::make_unique<dds::Writer<Odometry>>(participant, ros2_topic(r.ns, "odom"), dds::TopicKind::ros2_default);
    SimRobot* self = robot.get();
    robot->cmd = std::make_unique<dds::Reader<Twist>>(
        participant, ros2_topic(r.ns, "cmd_vel"), dds::TopicKind::ros2_default, [self, &mutex](Twist& t, const dds::SampleInfo&) {
          const double now = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
          std::lock_guard lock(mutex);
          if (!self->answered && self->last_publish >= 0) {
            const double rt = now - self->last_publish;
            self->round_trip_sum += rt;
            self->round_trip_max = std::max(self->round_trip_max, rt);
            ++self->round_trips;
            self->answered = true;
          }
          self->last_received = command_of(t);
          self->model.command(self->last_received);
          ++self->commands;
        });
    robots.push_back(std::move(robot));
  }
  std::vector<bool> fault_done(options_.faults.size(), false);
  nlohmann::json ready = {{"ready", true}, {"domain", participant.domain_id()}, {"robots", nlohmann::json::array()}};
  for (const auto& r : robots) ready["robots"].push_back(ros2_topic(r->ns, "odom"));
  std::cout << ready.dump() << std::endl;
  spdlog::info("tb3-sim: {} robot(s) on domain {}, odometry {} Hz, noise {} m / {} rad, latency {} s", robots.size(),
               participant.domain_id(), options_.odom_rate, options_.noise_xy, options_.noise_yaw, options_.latency);

  std::mt19937_64 rng(options_.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double dt = 1.0 / options_.physics_rate;
  const int steps_per_odom = std::max(1, static_cast<int>(std::lround(options_.physics_rate / options_.odom_rate)));
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt));
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  for (long k = 0; !stop_requested_.load(); ++k) {
    next += period;
    std::this_thread::sleep_until(next);
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (options_.duration > 0 && now >= options_.duration) break;
    std::vector<std::pair<SimRobot*, Odometry>> due;
    {
      std::lock_guard lock(mutex);
      for (std::size_t i = 0; i < options_.faults.size(); ++i) {
        const SimFault& f = options_.faults[i];
        if (fault_done[i] || now < f.at) continue;
        fault_done[i] = true;
        for (auto& r : robots) {
          if (r->ns != normalise_namespace(f.ns)) continue;
          spdlog::warn("tb3-sim: fault on {} at {:.2f} s", r->ns, now);
          if (f.kind == SimFault::Kind::nan) r->nan = true;
          if (f.kind == SimFault::Kind::silence) r->silent = true;
          if (f.kind == SimFault::Kind::push) {
            Pose2D p = r->model.pose();
            p.x += f.dx;
            p.y += f.dy;
            r->model.set_pose(p);
          }
        }
      }
      for (auto& r : robots) {
        r->model.step(dt);
        if (k % steps_per_odom == 0 && !r->silent) {
          Pose2D measured = r->model.pose();
          if (r->nan) measured.x = measured.y = NAN;
          if (options_.noise_xy > 0) {
            measured.x += options_.noise_xy * normal(rng);
            measured.y += options_.noise_xy * normal(rng);
          }
          if (options_.noise_yaw > 0) measured.yaw = wrap_angle(measured.yaw + options_.noise_yaw * normal(rng));
          Pending p{now + options_.latency, {}};
          fill_odometry(p.message, measured, r->model.applied(), system_seconds(), r->frame, r->child);
          r->queue.push_back(std::move(p));
        }
        while (!r->queue.empty() && r->queue.front().release <= now) {
          due.emplace_back(r.get(), std::move(r->queue.front().message));
          r->queue.pop_front();
        }
      }
    }
    for (auto& [r, m] : due) {
      r->odom->write(m);
      std::lock_guard lock(mutex);
      r->last_publish = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
      r->answered = false;
    }
  }
  for (auto& r : robots) r->cmd.reset();  // no callback may run into a robot being destroyed (outside the lock:
                                          // deleting a reader waits for a callback that may wait for it)
  for (const auto& r : robots) {
    nlohmann::json j = {{"ns", r->ns},
                        {"pose", {r->model.pose().x, r->model.pose().y, r->model.pose().yaw}},
                        {"last_command", {r->last_received.linear, r->last_received.angular}},
                        {"applied", {r->model.applied().linear, r->model.applied().angular}},
                        {"commands_received", r->commands},
                        {"odom_to_command_mean_ms", r->round_trips ? 1e3 * r->round_trip_sum / static_cast<double>(r->round_trips) : 0.0},
                        {"odom_to_command_max_ms", 1e3 * r->round_trip_max},
                        {"odom_to_command_samples", r->round_trips}};
    std::cout << j.dump() << std::endl;
  }
  return 0;
}

}  // namespace hjarl::bridge
