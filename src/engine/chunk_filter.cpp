// src/engine/chunk_filter.cpp — see chunk_filter.hpp.
#include "chunk_filter.hpp"

#include <cstring>
#include <limits>

#include "ilgm/core/error.hpp"

namespace ilgm::engine {

void shuffle_bytes(const unsigned char* in, std::size_t n, std::size_t element_size,
                   unsigned char* out) {
  if (element_size <= 1) {
    std::memcpy(out, in, n);
    return;
  }
  const std::size_t elements = n / element_size;
  for (std::size_t b = 0; b < element_size; ++b) {
    unsigned char* plane = out + b * elements;
    for (std::size_t e = 0; e < elements; ++e) plane[e] = in[e * element_size + b];
  }
  const std::size_t whole = elements * element_size;
  std::memcpy(out + whole, in + whole, n - whole);
}

Deflater::~Deflater() {
  if (level_ > 0) deflateEnd(&z_);
}

bool Deflater::compress(const unsigned char* in, std::size_t n, int level,
                        const std::string& where) {
  if (level < 1 || level > 9) throw RunError(where + ": deflate level outside 1..9");
  if (n == 0 || n > std::numeric_limits<uInt>::max()) {
    throw RunError(where + ": chunk of " + std::to_string(n) + " bytes cannot be deflated");
  }
  if (level != level_) {
    if (level_ > 0) deflateEnd(&z_);
    level_ = 0;
    z_ = z_stream{};
    if (deflateInit(&z_, level) != Z_OK) throw RunError(where + ": zlib deflateInit failed");
    level_ = level;
  } else if (deflateReset(&z_) != Z_OK) {
    throw RunError(where + ": zlib deflateReset failed");
  }
  if (out_.size() < n) out_.resize(n);  // (resized, not cleared, per chunk: deflate writes it)
  size_ = 0;
  z_.next_in = const_cast<Bytef*>(in);  // NOLINT: zlib's input is not const but only read
  z_.avail_in = static_cast<uInt>(n);
  z_.next_out = out_.data();
  z_.avail_out = static_cast<uInt>(n - 1);  // at least one byte smaller, or not at all
  const int status = deflate(&z_, Z_FINISH);
  if (status == Z_STREAM_END) {
    size_ = static_cast<std::size_t>(z_.total_out);
    return true;
  }
  if (status == Z_OK || status == Z_BUF_ERROR) return false;  // out of room: not smaller
  throw RunError(where + ": zlib deflate failed (" + std::to_string(status) + ")");
}

Deflater& thread_deflater() {
  thread_local Deflater deflater;
  return deflater;
}

StoredChunk encode_chunk(const unsigned char* chunk, std::size_t n, std::size_t element_size,
                         bool shuffle, int level, std::vector<unsigned char>& shuffled,
                         const std::string& where) {
  if (level <= 0) return {0, chunk, n};
  // libhdf5's pipeline: shuffle (filter 0, if any), then deflate.
  const unsigned char* input = chunk;
  if (shuffle && element_size > 1) {
    shuffled.resize(n);
    shuffle_bytes(chunk, n, element_size, shuffled.data());
    input = shuffled.data();
  }
  Deflater& deflater = thread_deflater();
  if (deflater.compress(input, n, level, where)) return {0, deflater.data(), deflater.size()};
  return {shuffle ? 0b11U : 0b1U, chunk, n};
}

}  // namespace ilgm::engine
