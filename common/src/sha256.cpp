#include "hjarl/common/sha256.hpp"

#include <stdexcept>

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

namespace hjarl {

namespace {

void check(int ok, const char* what) {
  if (ok != 1) throw std::runtime_error(std::string("sha256: OpenSSL ") + what + " failed");
}

}  // namespace

void Sha256::Free::operator()(evp_md_ctx_st* ctx) const noexcept { EVP_MD_CTX_free(ctx); }

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) {
  if (!ctx_) throw std::runtime_error("sha256: EVP_MD_CTX_new failed");
  check(EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr), "EVP_DigestInit_ex");
}

Sha256::~Sha256() = default;
Sha256::Sha256(Sha256&&) noexcept = default;
Sha256& Sha256::operator=(Sha256&&) noexcept = default;

Sha256& Sha256::update(const void* data, std::size_t bytes) {
  if (!ctx_) throw std::logic_error("sha256: update on a moved-from Sha256");
  // OpenSSL takes size_t, but feed bounded pieces anyway so no implementation limit is ever met.
  const auto* p = static_cast<const unsigned char*>(data);
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  while (bytes > 0) {
    const std::size_t n = bytes < kPiece ? bytes : kPiece;
    check(EVP_DigestUpdate(ctx_.get(), p, n), "EVP_DigestUpdate");
    p += n;
    bytes -= n;
  }
  return *this;
}

std::string Sha256::final_hex() {
  if (!ctx_) throw std::logic_error("sha256: final_hex on a moved-from Sha256");
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  check(EVP_DigestFinal_ex(ctx_.get(), digest, &length), "EVP_DigestFinal_ex");
  check(EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr), "EVP_DigestInit_ex");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(2 * length, '0');
  for (unsigned int i = 0; i < length; ++i) {
    out[2 * i] = kHex[digest[i] >> 4];
    out[2 * i + 1] = kHex[digest[i] & 0xF];
  }
  return out;
}

std::string sha256_hex(const void* data, std::size_t bytes) { return Sha256().update(data, bytes).final_hex(); }

std::string sha256_hex(std::string_view text) { return sha256_hex(text.data(), text.size()); }

std::string canonical_json_hash(const nlohmann::json& j) { return sha256_hex(j.dump()); }

}  // namespace hjarl
