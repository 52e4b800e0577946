#pragma once
// SHA-256 and HMAC-SHA256 from OpenSSL's libcrypto (Debian libssl-dev), behind a header that does
// not include OpenSSL: checkpoint checksums and the signed evaluation traffic use them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace eqd {

using Digest = std::array<std::uint8_t, 32>;

Digest sha256(const void* data, std::size_t size);
inline Digest sha256(const std::string& data) { return sha256(data.data(), data.size()); }

// HMAC-SHA256 of `data` under `key` (any length; RFC 2104).
Digest hmac_sha256(const std::string& key, const void* data, std::size_t size);
inline Digest hmac_sha256(const std::string& key, const std::string& data) {
  return hmac_sha256(key, data.data(), data.size());
}

// Compares two byte strings in time independent of where they differ (tags must not leak
// how many leading bytes a forger got right).
bool constant_time_equal(const std::uint8_t* a, std::size_t a_size, const std::uint8_t* b, std::size_t b_size);

std::string to_hex(const Digest& digest);

// Incremental SHA-256, for data written piece by piece.
class Sha256Stream {
 public:
  Sha256Stream();
  ~Sha256Stream();
  Sha256Stream(const Sha256Stream&) = delete;
  Sha256Stream& operator=(const Sha256Stream&) = delete;
  void update(const void* data, std::size_t size);
  Digest finish();

 private:
  void* context_;  // EVP_MD_CTX
};

}  // namespace eqd
