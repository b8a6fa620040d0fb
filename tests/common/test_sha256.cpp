#include "hjarl/common/sha256.hpp"

#include <algorithm>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

// FIPS 180-2 / NIST CAVS example vectors.
constexpr const char* kEmpty = "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855";
constexpr const char* kAbc = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
constexpr const char* k448 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
constexpr const char* k448Hash = "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1";
constexpr const char* k896 =
    "abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu";
constexpr const char* k896Hash = "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1";
constexpr const char* kMillionA = "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0";

TEST(Sha256, NistVectors) {
  EXPECT_EQ(hjarl::sha256_hex(""), kEmpty);
  EXPECT_EQ(hjarl::sha256_hex(nullptr, 0), kEmpty);
  EXPECT_EQ(hjarl::sha256_hex("abc"), kAbc);
  EXPECT_EQ(hjarl::sha256_hex(k448), k448Hash);
  EXPECT_EQ(hjarl::sha256_hex(k896), k896Hash);
  const std::string bytes = "abc";
  EXPECT_EQ(hjarl::sha256_hex(bytes.data(), bytes.size()), kAbc);
}

TEST(Sha256, MillionAStreamedInUnevenChunks) {
  // Chunk sizes that straddle the 64-byte block boundary exercise the buffering.
  const std::string chunk(997, 'a');
  hjarl::Sha256 h;
  std::size_t left = 1'000'000;
  for (std::size_t step = 1; left > 0; step = step % 997 + 63) {
    const std::size_t n = std::min({step, left, chunk.size()});
    h.update(chunk.data(), n);
    left -= n;
  }
  EXPECT_EQ(h.final_hex(), kMillionA);
  EXPECT_EQ(hjarl::sha256_hex(std::string(1'000'000, 'a')), kMillionA);
}

TEST(Sha256, FinalResetsForReuse) {
  hjarl::Sha256 h;
  h.update("a").update("bc");
  EXPECT_EQ(h.final_hex(), kAbc);
  EXPECT_EQ(h.final_hex(), kEmpty);
  hjarl::Sha256 moved = std::move(h);
  EXPECT_EQ(moved.update("abc").final_hex(), kAbc);
}

TEST(CanonicalJsonHash, IndependentOfKeyInsertionOrder) {
  nlohmann::json a, b;
  a["x"] = 1.5;
  a["a"] = {{"k", 2}, {"j", true}};
  b["a"] = {{"j", true}, {"k", 2}};
  b["x"] = 1.5;
  EXPECT_EQ(hjarl::canonical_json_hash(a), hjarl::canonical_json_hash(b));
  EXPECT_EQ(hjarl::canonical_json_hash(a), hjarl::sha256_hex(a.dump()));
  const auto parsed = nlohmann::json::parse(R"({"b": [true, null], "a": 1})");
  // sha256 of the canonical text {"a":1,"b":[true,null]}
  EXPECT_EQ(hjarl::canonical_json_hash(parsed), "1cc69c7fa23616ca2ec3ee70d24390a6225c8832db8a4c814c7e0e7f942f8668");
  // The number type is part of the text: documented, and relied on by callers to keep types fixed.
  EXPECT_NE(hjarl::canonical_json_hash(nlohmann::json(1)), hjarl::canonical_json_hash(nlohmann::json(1.0)));
}

}  // namespace
