// The run logs read back by independent decoders: TensorBoard records checked with a bit-by-bit CRC-32C and
// a hand-written protocol-buffer reader; the CSV parsed by column name.
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "hjarl/logs/run_logs.hpp"

namespace hjarl::logs {
namespace {

// CRC-32C (Castagnoli, reflected 0x82F63B78), one bit at a time: slow and obviously right.
std::uint32_t crc32c_bitwise(const std::uint8_t* p, std::size_t n) {
  std::uint32_t crc = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0x82f63b78u & (0u - (crc & 1u)));
  }
  return ~crc;
}
std::uint32_t masked(const std::uint8_t* p, std::size_t n) {
  const std::uint32_t c = crc32c_bitwise(p, n);
  return ((c >> 15) | (c << 17)) + 0xa282ead8u;
}

struct Field {
  int number, wire;
  std::uint64_t varint = 0;
  std::string bytes;  // length-delimited, fixed32 or fixed64 raw bytes
};

std::vector<Field> parse(const std::string& m) {
  std::vector<Field> out;
  std::size_t i = 0;
  auto varint = [&] {
    std::uint64_t v = 0;
    for (int shift = 0;; shift += 7) {
      const auto b = static_cast<std::uint8_t>(m.at(i++));
      v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
  };
  while (i < m.size()) {
    const auto key = varint();
    Field f{static_cast<int>(key >> 3), static_cast<int>(key & 7), 0, {}};
    if (f.wire == 0) f.varint = varint();
    else if (f.wire == 1) f.bytes = m.substr((i += 8) - 8, 8);
    else if (f.wire == 5) f.bytes = m.substr((i += 4) - 4, 4);
    else if (f.wire == 2) {
      const auto n = varint();
      f.bytes = m.substr(i, n);
      i += n;
    } else ADD_FAILURE() << "wire type " << f.wire;
    out.push_back(f);
  }
  return out;
}

std::vector<std::string> records(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), {});
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < all.size()) {
    std::uint64_t n;
    std::uint32_t length_crc, data_crc;
    std::memcpy(&n, &all[i], 8);
    std::memcpy(&length_crc, &all[i + 8], 4);
    EXPECT_EQ(length_crc, masked(reinterpret_cast<const std::uint8_t*>(&all[i]), 8));
    const std::string data = all.substr(i + 12, n);
    std::memcpy(&data_crc, &all[i + 12 + n], 4);
    EXPECT_EQ(data_crc, masked(reinterpret_cast<const std::uint8_t*>(data.data()), data.size()));
    out.push_back(data);
    i += 12 + n + 4;
  }
  return out;
}

rl::LearnerStatsData sample(std::uint64_t update) {
  rl::LearnerStatsData s;
  s.update = update;
  s.total_steps = update * 8192;
  s.target_steps = 10000000;
  s.steps_per_second = 640000;
  s.episode_return_mean = update == 1 ? NAN : -3.5;
  s.outcome_rates = {{"captured", 0.75}, {"attacker_arrived", 0.25}};
  s.losses = {{"approx_kl", 0.0125}};
  s.timings = {{"update_seconds", 0.5}};
  return s;
}

TEST(RunLogs, TensorBoardRecordsDecodeToTheScalars) {
  const auto dir = std::filesystem::temp_directory_path() / ("hjarl_tb_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::path file;
  {
    TensorBoardStatsSink tb(dir);
    file = tb.path();
    tb.publish(sample(1));
    tb.publish(sample(2));
  }
  EXPECT_EQ(file.filename().string().rfind("events.out.tfevents.", 0), 0u);
  const auto recs = records(file);
  ASSERT_EQ(recs.size(), 3u);
  const auto first = parse(recs[0]);
  bool version = false;
  for (const auto& f : first) version |= f.number == 3 && f.bytes == "brain.Event:2";
  EXPECT_TRUE(version) << "the first event names the file version";
  for (int k = 1; k <= 2; ++k) {
    std::map<std::string, float> scalars;
    std::uint64_t step = 0;
    for (const auto& f : parse(recs[k])) {
      if (f.number == 2) step = f.varint;
      if (f.number != 5) continue;
      for (const auto& value : parse(f.bytes)) {
        std::string tag;
        float v = NAN;
        for (const auto& g : parse(value.bytes)) {
          if (g.number == 1) tag = g.bytes;
          if (g.number == 2) std::memcpy(&v, g.bytes.data(), 4);
        }
        scalars[tag] = v;
      }
    }
    EXPECT_EQ(step, static_cast<std::uint64_t>(k) * 8192);
    EXPECT_FLOAT_EQ(scalars.at("outcome/captured"), 0.75f);
    EXPECT_FLOAT_EQ(scalars.at("loss/approx_kl"), 0.0125f);
    EXPECT_FLOAT_EQ(scalars.at("time/update_seconds"), 0.5f);
    EXPECT_FLOAT_EQ(scalars.at("rollout/steps_per_second"), 640000.0f);
    EXPECT_EQ(scalars.count("rollout/episode_return_mean"), k == 1 ? 0u : 1u) << "NaN is not a scalar";
  }
  std::filesystem::remove_all(dir);
}

TEST(RunLogs, CsvHasOneRowPerUpdateUnderNamedColumns) {
  const auto file = std::filesystem::temp_directory_path() / ("hjarl_stats_" + std::to_string(getpid()) + ".csv");
  {
    CsvStatsSink csv(file, false);
    csv.publish(sample(1));
    csv.publish(sample(2));
  }
  {
    CsvStatsSink resumed(file, true);  // no second header
    resumed.publish(sample(3));
  }
  std::ifstream in(file);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> names;
  {
    std::stringstream ss(header);
    for (std::string c; std::getline(ss, c, ',');) names.push_back(c);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::map<std::string, std::string> row;
    std::size_t k = 0;
    for (std::string c; std::getline(ss, c, ',');) row[names.at(k++)] = c;
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["update"], "1");
  EXPECT_EQ(rows[2]["total_steps"], "24576");
  EXPECT_EQ(rows[0]["episode_return_mean"], "") << "NaN is an empty cell";
  EXPECT_EQ(rows[1]["episode_return_mean"], "-3.5");
  EXPECT_EQ(rows[1]["outcome/captured"], "0.75");
  EXPECT_EQ(rows[2]["loss/approx_kl"], "0.0125");
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace hjarl::logs
