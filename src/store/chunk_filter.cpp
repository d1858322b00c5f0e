// src/store/chunk_filter.cpp — see chunk_filter.hpp.
#include "chunk_filter.hpp"

#include <libdeflate.h>

#include <cstring>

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
  for (libdeflate_compressor* c : compressors_) {
    if (c != nullptr) libdeflate_free_compressor(c);
  }
}

bool Deflater::compress(const unsigned char* in, std::size_t n, int level,
                        const std::string& where) {
  if (level < 1 || level > 9) throw RunError(where + ": deflate level outside 1..9");
  if (n == 0) throw RunError(where + ": a chunk of 0 bytes cannot be deflated");
  libdeflate_compressor*& compressor = compressors_[static_cast<std::size_t>(level)];
  if (compressor == nullptr) {
    compressor = libdeflate_alloc_compressor(level);
    if (compressor == nullptr) throw RunError(where + ": out of memory for a deflate compressor");
  }
  if (out_.size() < n) out_.resize(n);  // (resized, not cleared, per chunk: deflate writes it)
  // At least one byte smaller, or not at all: 0 means it did not fit.
  size_ = libdeflate_zlib_compress(compressor, in, n, out_.data(), n - 1);
  return size_ > 0;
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
