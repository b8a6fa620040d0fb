#pragma once
// SHA-256 digests as lowercase hex strings: content hashes of value-function files and problem hashes.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX; forward-declared so users need no OpenSSL headers.

namespace hjarl {

// Incremental hashing, for data that is produced or read in pieces (large arrays, files).
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(Sha256&&) noexcept;
  Sha256& operator=(Sha256&&) noexcept;
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  Sha256& update(const void* data, std::size_t bytes);
  Sha256& update(std::string_view text) { return update(text.data(), text.size()); }
  // Digest of everything passed to update() since construction or the previous final_hex();
  // the object then starts over empty, so it can be reused.
  std::string final_hex();

 private:
  struct Free {
    void operator()(evp_md_ctx_st* ctx) const noexcept;
  };
  std::unique_ptr<evp_md_ctx_st, Free> ctx_;
};

std::string sha256_hex(const void* data, std::size_t bytes);
std::string sha256_hex(std::string_view text);

// SHA-256 of j.dump(). nlohmann::json keeps object keys in a std::map, so dump() lists them sorted
// and without whitespace, and prints every double in its shortest round-trip form: equal documents
// hash equally whatever order their keys were inserted in. The JSON number type is part of the text,
// so 1 (integer) and 1.0 (double) hash differently, as do 0.0 and -0.0; NaN and infinities dump as
// null. Callers building hashed documents should therefore store each quantity with a fixed type.
// Throws nlohmann::json::type_error if a string in j is not valid UTF-8.
std::string canonical_json_hash(const nlohmann::json& j);

}  // namespace hjarl
