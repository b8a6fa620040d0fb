#pragma once
// The training progress line of `hjarl train` and `hjarl experiment` (stderr).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include <unistd.h>

#include "hjarl/rl/channels.hpp"

namespace hjarl::app {

inline std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

// One line per update on stderr (rewritten in place on a terminal): steps, throughput, return, the task's
// outcome rate, ETA.
class ProgressLine final : public hjarl::rl::StatsSink {
 public:
  // outcome: the outcome whose rate is shown ("captured" in the games, "crashed" for the quadrotor), or empty.
  explicit ProgressLine(std::string outcome) : outcome_(std::move(outcome)), tty_(isatty(fileno(stderr)) != 0) {}
  void publish(const hjarl::rl::LearnerStatsData& s) override {
    const double eta = s.steps_per_second > 0 ? (static_cast<double>(s.target_steps) - static_cast<double>(s.total_steps)) /
                                                    s.steps_per_second
                                              : NAN;
    const double rate = s.outcome_rate(outcome_);
    char rate_text[64] = "";
    if (!outcome_.empty()) std::snprintf(rate_text, sizeof(rate_text), "  %s %.3f", outcome_.c_str(), std::isnan(rate) ? 0.0 : rate);
    // No protagonist update, no KL: RARL's and RAP's adversary phases.
    const double kl = s.loss("approx_kl");
    char kl_text[32] = "-";
    if (!std::isnan(kl)) std::snprintf(kl_text, sizeof(kl_text), "%.4f", kl);
    std::fprintf(stderr, "%supdate %llu  steps %llu/%llu (%.1f%%)  %.0f steps/s  return %.1f%s  kl %s  ETA %s%s",
                 tty_ ? "\r\033[K" : "", static_cast<unsigned long long>(s.update),
                 static_cast<unsigned long long>(s.total_steps), static_cast<unsigned long long>(s.target_steps),
                 100.0 * static_cast<double>(s.total_steps) / static_cast<double>(std::max<std::uint64_t>(1, s.target_steps)),
                 s.steps_per_second, s.episode_return_mean, rate_text, kl_text,
                 format_duration(eta).c_str(), tty_ ? "" : "\n");
    std::fflush(stderr);
  }
  void finish() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  std::string outcome_;
  bool tty_;
};

// The outcome whose rate the progress line shows for a task.
inline std::string progress_outcome(const std::string& task_name) {
  return task_name.rfind("reach_avoid", 0) == 0 ? "captured" : task_name == "quadrotor" ? "crashed" : "";
}

}  // namespace hjarl::app
