#include "hjarl/logs/run_logs.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "hjarl/nn/serialisation.hpp"

namespace hjarl::logs {

namespace {

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Protocol-buffer wire format, just what an Event needs.
void put_varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}
void put_tag(std::string& out, int field, int wire_type) { put_varint(out, static_cast<std::uint64_t>(field) << 3 | wire_type); }
void put_double(std::string& out, int field, double v) {
  put_tag(out, field, 1);
  char b[8];
  std::memcpy(b, &v, 8);
  out.append(b, 8);
}
void put_float(std::string& out, int field, float v) {
  put_tag(out, field, 5);
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}
void put_bytes(std::string& out, int field, const std::string& bytes) {
  put_tag(out, field, 2);
  put_varint(out, bytes.size());
  out += bytes;
}

// Event { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
// Summary { repeated Value value = 1; }  Value { string tag = 1; float simple_value = 2; }
std::string event(double wall_time, std::int64_t step, const std::vector<std::pair<std::string, double>>& scalars,
                  const std::string& file_version = {}) {
  std::string e;
  put_double(e, 1, wall_time);
  if (step != 0) {
    put_tag(e, 2, 0);
    put_varint(e, static_cast<std::uint64_t>(step));
  }
  if (!file_version.empty()) put_bytes(e, 3, file_version);
  if (!scalars.empty()) {
    std::string summary;
    for (const auto& [tag, value] : scalars) {
      std::string v;
      put_bytes(v, 1, tag);
      put_float(v, 2, static_cast<float>(value));
      put_bytes(summary, 1, v);
    }
    put_bytes(e, 5, summary);
  }
  return e;
}

}  // namespace

std::uint32_t masked_crc32c(const void* data, std::size_t bytes) {
  const std::uint32_t crc = nn::crc32c(nn::ByteView(static_cast<const std::uint8_t*>(data), bytes));
  return ((crc >> 15) | (crc << 17)) + 0xa282ead8u;
}

std::vector<std::pair<std::string, double>> scalars_of(const rl::LearnerStatsData& s) {
  std::vector<std::pair<std::string, double>> out = {
      {"rollout/episode_return_mean", s.episode_return_mean},
      {"rollout/episode_length_mean", s.episode_length_mean},
      {"rollout/episodes", static_cast<double>(s.episodes)},
      {"rollout/steps_per_second", s.steps_per_second},
      {"rollout/policy_lag_mean", s.policy_lag_mean},
      {"rollout/stale_steps_dropped", static_cast<double>(s.stale_steps_dropped)},
      {"rollout/workers_alive", static_cast<double>(s.workers_alive)},
      {"time/elapsed_seconds", s.elapsed_seconds},
  };
  for (const auto& r : s.outcome_rates) out.emplace_back("outcome/" + r.name, r.value);
  for (const auto& l : s.losses) out.emplace_back("loss/" + l.name, l.value);
  for (const auto& t : s.timings) out.emplace_back("time/" + t.name, t.value);
  std::erase_if(out, [](const auto& p) { return !std::isfinite(p.second); });
  return out;
}

CsvStatsSink::CsvStatsSink(const std::filesystem::path& path, bool append)
    : out_(path, append ? std::ios::app : std::ios::trunc) {
  if (!out_) throw std::runtime_error("cannot write the stats CSV " + path.string());
  header_written_ = append && std::filesystem::file_size(path) > 0;
}

void CsvStatsSink::publish(const rl::LearnerStatsData& s) {
  std::map<std::string, double> named;
  for (const auto& r : s.outcome_rates) named["outcome/" + r.name] = r.value;
  for (const auto& l : s.losses) named["loss/" + l.name] = l.value;
  for (const auto& t : s.timings) named["time/" + t.name] = t.value;
  if (named_columns_.empty())
    for (const auto& [name, value] : named) named_columns_.push_back(name);
  if (!header_written_) {
    out_ << "update,policy_version,total_steps,target_steps,steps_per_second,elapsed_seconds,episode_return_mean,"
            "episode_length_mean,episodes,policy_lag_mean,stale_steps_dropped,workers_alive";
    for (const auto& c : named_columns_) out_ << ',' << c;
    out_ << '\n';
    header_written_ = true;
  }
  auto number = [&](double v) {
    if (std::isfinite(v)) out_ << v;
  };
  out_.precision(10);
  out_ << s.update << ',' << s.policy_version << ',' << s.total_steps << ',' << s.target_steps << ',';
  number(s.steps_per_second);
  out_ << ',';
  number(s.elapsed_seconds);
  out_ << ',';
  number(s.episode_return_mean);
  out_ << ',';
  number(s.episode_length_mean);
  out_ << ',' << s.episodes << ',';
  number(s.policy_lag_mean);
  out_ << ',' << s.stale_steps_dropped << ',' << s.workers_alive;
  std::size_t used = 0;
  for (const auto& c : named_columns_) {
    out_ << ',';
    if (const auto it = named.find(c); it != named.end()) {
      number(it->second);
      ++used;
    }
  }
  out_ << '\n';
  out_.flush();
  if (used < named.size() && !warned_) {
    warned_ = true;
    spdlog::warn("stats CSV: values that were not in the first row are not written (see stats.jsonl)");
  }
}

TensorBoardStatsSink::TensorBoardStatsSink(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  path_ = dir / ("events.out.tfevents." + std::to_string(static_cast<long long>(now_seconds())) + "." + host);
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot write the TensorBoard event file " + path_.string());
  write_record(event(now_seconds(), 0, {}, "brain.Event:2"));
}

void TensorBoardStatsSink::write_record(const std::string& e) {
  const std::uint64_t length = e.size();
  char header[8];
  std::memcpy(header, &length, 8);  // little-endian on every machine this builds for
  const std::uint32_t length_crc = masked_crc32c(header, 8), data_crc = masked_crc32c(e.data(), e.size());
  out_.write(header, 8);
  out_.write(reinterpret_cast<const char*>(&length_crc), 4);
  out_.write(e.data(), static_cast<std::streamsize>(e.size()));
  out_.write(reinterpret_cast<const char*>(&data_crc), 4);
  out_.flush();
}

void TensorBoardStatsSink::publish(const rl::LearnerStatsData& s) {
  write_record(event(now_seconds(), static_cast<std::int64_t>(s.total_steps), scalars_of(s)));
}

}  // namespace hjarl::logs
