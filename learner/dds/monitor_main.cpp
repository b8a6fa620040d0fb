// hjarl-monitor: watches a learner's statistics (hjarl/learner/stats) from any machine on the DDS domain and
// shows them live: progress bar, throughput, returns, outcome rates, losses, HJ level histogram, workers.
//   hjarl-monitor [--domain N] [--transport automatic|udp|shm] [--plain] [--once] [--timeout S]
// --once prints the next sample as one JSON line and exits (for scripts); --plain prints one line per update
// instead of redrawing the screen (also the default when stdout is not a terminal).
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hjarl/rl/dds_channels.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void request_stop(int) { g_stop = 1; }

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "-";
  char buf[32];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

std::string bar(double fraction, int width) {
  fraction = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  const int full = static_cast<int>(fraction * width + 0.5);
  return "[" + std::string(full, '#') + std::string(width - full, '.') + "]";
}

nlohmann::json to_json(const hjarl::rl::LearnerStatsData& s) {
  auto named = [](const std::vector<hjarl::rl::NamedValue>& v) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& n : v) j[n.name] = std::isfinite(n.value) ? nlohmann::json(n.value) : nlohmann::json();
    return j;
  };
  auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  return {{"run_id", s.run_id}, {"algorithm", s.algorithm}, {"sender_id", s.sender_id},
          {"update", s.update}, {"policy_version", s.policy_version}, {"total_steps", s.total_steps},
          {"target_steps", s.target_steps}, {"steps_per_second", number(s.steps_per_second)},
          {"elapsed_seconds", number(s.elapsed_seconds)}, {"episode_return_mean", number(s.episode_return_mean)},
          {"episode_length_mean", number(s.episode_length_mean)}, {"episodes", s.episodes},
          {"outcome_rates", named(s.outcome_rates)}, {"losses", named(s.losses)}, {"level_edges", s.level_edges},
          {"level_counts", s.level_counts}, {"policy_lag_mean", number(s.policy_lag_mean)},
          {"stale_steps_dropped", s.stale_steps_dropped}, {"workers_alive", s.workers_alive},
          {"timings", named(s.timings)}};
}

std::string plain_line(const hjarl::rl::LearnerStatsData& s) {
  std::ostringstream o;
  const double fraction = s.target_steps ? static_cast<double>(s.total_steps) / s.target_steps : 0.0;
  const double eta = s.steps_per_second > 0 ? (static_cast<double>(s.target_steps) - s.total_steps) / s.steps_per_second : NAN;
  o << s.run_id << " " << s.algorithm << " update " << s.update << " " << bar(fraction, 20) << " "
    << s.total_steps << "/" << s.target_steps << " steps, " << static_cast<long long>(s.steps_per_second)
    << " steps/s, ETA " << duration_text(eta) << ", return " << s.episode_return_mean;
  for (const auto& r : s.outcome_rates) o << ", " << r.name << " " << static_cast<int>(std::lround(100 * r.value)) << "%";
  o << ", workers " << s.workers_alive;
  return o.str();
}

std::string screen(const hjarl::rl::LearnerStatsData& s) {
  std::ostringstream o;
  const double fraction = s.target_steps ? static_cast<double>(s.total_steps) / s.target_steps : 0.0;
  const double eta = s.steps_per_second > 0 ? (static_cast<double>(s.target_steps) - s.total_steps) / s.steps_per_second : NAN;
  char line[256];
  o << "\x1b[H\x1b[2J";  // home, clear
  o << "hjarl-monitor   run " << s.run_id << "   " << s.algorithm << "   learner " << s.sender_id << "\n\n";
  std::snprintf(line, sizeof line, "  %s %5.1f%%   %llu / %llu steps\n", bar(fraction, 40).c_str(), 100 * fraction,
                static_cast<unsigned long long>(s.total_steps), static_cast<unsigned long long>(s.target_steps));
  o << line;
  std::snprintf(line, sizeof line, "  update %llu (policy v%llu)   %.0f steps/s   elapsed %s   ETA %s\n\n",
                static_cast<unsigned long long>(s.update), static_cast<unsigned long long>(s.policy_version),
                s.steps_per_second, duration_text(s.elapsed_seconds).c_str(), duration_text(eta).c_str());
  o << line;
  std::snprintf(line, sizeof line, "  episodes %llu   return %.2f   length %.1f\n",
                static_cast<unsigned long long>(s.episodes), s.episode_return_mean, s.episode_length_mean);
  o << line;
  for (const auto& r : s.outcome_rates) {
    std::snprintf(line, sizeof line, "    %-18s %s %5.1f%%\n", r.name.c_str(), bar(r.value, 30).c_str(), 100 * r.value);
    o << line;
  }
  o << "\n  losses\n";
  for (const auto& l : s.losses) {
    std::snprintf(line, sizeof line, "    %-22s % .5g\n", l.name.c_str(), l.value);
    o << line;
  }
  if (!s.level_counts.empty() && s.level_edges.size() == s.level_counts.size() + 1) {
    o << "\n  HJ disturbance levels of the episodes\n";
    std::uint64_t most = 1;
    for (auto c : s.level_counts) most = std::max(most, c);
    for (std::size_t i = 0; i < s.level_counts.size(); ++i) {
      std::snprintf(line, sizeof line, "    [%4.2f, %4.2f) %-30s %llu\n", s.level_edges[i], s.level_edges[i + 1],
                    std::string(static_cast<std::size_t>(30.0 * s.level_counts[i] / most), '#').c_str(),
                    static_cast<unsigned long long>(s.level_counts[i]));
      o << line;
    }
  }
  std::snprintf(line, sizeof line, "\n  workers alive %u   policy lag %.2f versions   stale steps dropped %llu\n",
                s.workers_alive, s.policy_lag_mean, static_cast<unsigned long long>(s.stale_steps_dropped));
  o << line;
  for (const auto& t : s.timings) {
    std::snprintf(line, sizeof line, "    %-22s %.3f s\n", t.name.c_str(), t.value);
    o << line;
  }
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl-monitor"));
  CLI::App app{"hjarl-monitor: live view of a learner's statistics over DDS"};
  int domain = -1;
  std::string transport = "automatic";
  bool plain = !isatty(STDOUT_FILENO), once = false;
  double timeout = 0;
  app.add_option("--domain", domain, "DDS domain id (default: HJARL_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  app.add_option("--transport", transport, "automatic, udp or shm")->check(CLI::IsMember({"automatic", "auto", "udp", "shm"}));
  app.add_flag("--plain", plain, "One line per update instead of a redrawn screen");
  app.add_flag("--once", once, "Print the next sample as a JSON line and exit");
  app.add_option("--timeout", timeout, "Exit with an error when no sample arrives for this many seconds (0: wait)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    hjarl::dds::ParticipantOptions options;
    options.domain_id = domain;
    options.name = "monitor";
    options.transport = hjarl::dds::transport_from_string(transport);
    hjarl::dds::Participant participant(options);
    hjarl::rl::DdsStatsSource source(participant);
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    if (!plain && !once) std::cout << "waiting for a learner on domain " << participant.domain_id() << "...\n" << std::flush;
    auto last = std::chrono::steady_clock::now();
    while (!g_stop) {
      const auto sample = source.receive(std::chrono::milliseconds(200));
      if (!sample) {
        if (timeout > 0 && std::chrono::steady_clock::now() - last > std::chrono::duration<double>(timeout)) {
          spdlog::error("no learner statistics on domain {} for {} s", participant.domain_id(), timeout);
          return 1;
        }
        continue;
      }
      last = std::chrono::steady_clock::now();
      if (once) {
        std::cout << to_json(*sample).dump() << std::endl;
        return 0;
      }
      std::cout << (plain ? plain_line(*sample) + "\n" : screen(*sample)) << std::flush;
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
