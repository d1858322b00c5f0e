// ilgm/core/hash.hpp — content hashes (SHA-256, FIPS 180-4, computed by OpenSSL's libcrypto).
//
// Used for run keys (hash of the canonical configuration and replicate), configuration hashes
// (seed derivation) and dataset content hashes (determinism checks). SHA-256 is a fixed
// function, so the result is the same on every machine; it is not used for security. The
// known-answer tests (tests/core/hash_test.cpp) pin the digests the run keys depend on.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ilgm {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(Sha256&& other) noexcept;
  Sha256& operator=(Sha256&& other) noexcept;
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  /// The digest; the object must not be updated afterwards.
  std::array<std::uint8_t, 32> finish();

 private:
  void* ctx_;  ///< OpenSSL's EVP_MD_CTX (kept out of this header)
};

/// Lower-case hex SHA-256 of `data`.
std::string sha256_hex(std::string_view data);
/// The first 8 bytes of the SHA-256 digest of `data`, big-endian, as an integer.
std::uint64_t sha256_u64(std::string_view data);
/// Lower-case hex of bytes.
std::string to_hex(const std::uint8_t* bytes, std::size_t size);
/// `value` as 16 lower-case hex digits (leading zeros kept).
std::string hex16(std::uint64_t value);
/// The value of 16 lower-case hex digits; nullopt for anything else.
std::optional<std::uint64_t> parse_hex16(std::string_view text);

}  // namespace ilgm
