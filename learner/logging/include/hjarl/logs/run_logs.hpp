#pragma once
// A run's statistics as files people open with their own tools, one StatsSink each (channels.hpp):
//   CsvStatsSink          stats.csv: one row per update; the columns are fixed by the first sample (the
//                         counters, then outcome rates, losses and timings by name); later names are dropped
//                         with one warning, missing ones are left empty.
//   TensorBoardStatsSink  events.out.tfevents.<unix time>.<host>: TensorBoard's record format (little-endian
//                         length, masked CRC-32C of the length, an Event protocol buffer, masked CRC-32C of
//                         it); one Event per update with scalar summaries at step = total environment steps.
//                         `tensorboard --logdir results/train` shows the run.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hjarl/rl/channels.hpp"

namespace hjarl::logs {

class CsvStatsSink final : public rl::StatsSink {
 public:
  // append: continue an existing file (a resumed run) without a second header.
  CsvStatsSink(const std::filesystem::path& path, bool append);
  void publish(const rl::LearnerStatsData& stats) override;

 private:
  std::ofstream out_;
  bool header_written_ = false;
  bool warned_ = false;
  std::vector<std::string> named_columns_;  // "outcome/<name>", "loss/<name>", "time/<name>"
};

class TensorBoardStatsSink final : public rl::StatsSink {
 public:
  // Creates dir and a new event file in it (TensorBoard reads every file of a folder, so a resumed run adds one).
  explicit TensorBoardStatsSink(const std::filesystem::path& dir);
  void publish(const rl::LearnerStatsData& stats) override;
  const std::filesystem::path& path() const { return path_; }

 private:
  void write_record(const std::string& event);
  std::filesystem::path path_;
  std::ofstream out_;
};

// The scalars of one sample as (tag, value) pairs, the same for both files: "rollout/episode_return_mean",
// "rollout/steps_per_second", "outcome/captured", "loss/approx_kl", "time/update_seconds", ... (NaNs skipped).
std::vector<std::pair<std::string, double>> scalars_of(const rl::LearnerStatsData& stats);

// TensorBoard's record checksum: CRC-32C, rotated right by 15 bits, plus 0xa282ead8.
std::uint32_t masked_crc32c(const void* data, std::size_t bytes);

}  // namespace hjarl::logs
