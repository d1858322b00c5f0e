// ilgm/core/hash.hpp — content hashes (SHA-256, FIPS 180-4).
//
// Used for run keys (hash of the canonical configuration and replicate), configuration hashes
// (seed derivation) and dataset content hashes (determinism checks). Written here so the result
// is the same on every machine; it is not used for security.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace ilgm {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  /// The digest; the object must not be updated afterwards.
  std::array<std::uint8_t, 32> finish();

 private:
  void compress(const std::uint8_t* block);
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
};

/// Lower-case hex SHA-256 of `data`.
std::string sha256_hex(std::string_view data);
/// The first 8 bytes of the SHA-256 digest of `data`, big-endian, as an integer.
std::uint64_t sha256_u64(std::string_view data);
/// Lower-case hex of bytes.
std::string to_hex(const std::uint8_t* bytes, std::size_t size);

}  // namespace ilgm
