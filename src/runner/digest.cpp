#include "extract_qd/runner/digest.hpp"

#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <stdexcept>

namespace eqd {

Digest sha256(const void* data, std::size_t size) {
  Digest out{};
  unsigned int length = 0;
  if (EVP_Digest(data, size, out.data(), &length, EVP_sha256(), nullptr) != 1 || length != out.size())
    throw std::runtime_error("libcrypto: SHA-256 failed");
  return out;
}

Digest hmac_sha256(const std::string& key, const void* data, std::size_t size) {
  Digest out{};
  unsigned int length = 0;
  if (!HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), static_cast<const unsigned char*>(data), size,
            out.data(), &length) ||
      length != out.size())
    throw std::runtime_error("libcrypto: HMAC-SHA256 failed");
  return out;
}

bool constant_time_equal(const std::uint8_t* a, std::size_t a_size, const std::uint8_t* b, std::size_t b_size) {
  if (a_size != b_size) return false;
  std::uint8_t diff = 0;
  for (std::size_t i = 0; i < a_size; ++i) diff |= static_cast<std::uint8_t>(a[i] ^ b[i]);
  return diff == 0;
}

std::string to_hex(const Digest& digest) {
  static const char* const kHex = "0123456789abcdef";
  std::string out;
  out.reserve(2 * digest.size());
  for (std::uint8_t b : digest) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

Sha256Stream::Sha256Stream() : context_(EVP_MD_CTX_new()) {
  if (!context_ || EVP_DigestInit_ex(static_cast<EVP_MD_CTX*>(context_), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("libcrypto: cannot start a SHA-256 digest");
}

Sha256Stream::~Sha256Stream() { EVP_MD_CTX_free(static_cast<EVP_MD_CTX*>(context_)); }

void Sha256Stream::update(const void* data, std::size_t size) {
  if (EVP_DigestUpdate(static_cast<EVP_MD_CTX*>(context_), data, size) != 1)
    throw std::runtime_error("libcrypto: SHA-256 update failed");
}

Digest Sha256Stream::finish() {
  Digest out{};
  unsigned int length = 0;
  if (EVP_DigestFinal_ex(static_cast<EVP_MD_CTX*>(context_), out.data(), &length) != 1 || length != out.size())
    throw std::runtime_error("libcrypto: SHA-256 failed");
  return out;
}

}  // namespace eqd
