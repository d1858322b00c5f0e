// src/store/chunk_filter.hpp — libhdf5's shuffle and deflate filters, applied by the run-file
// writer itself to the chunks it writes with H5Dwrite_chunk (internal to the engine).
//
// libhdf5's own pipeline makes, and clears, a new zlib stream (~256 KB) for every chunk, and
// needs a chunk buffer and a fill of its own; a writer that filters its chunks here keeps one
// compressor per thread. Deflate is libdeflate's (1.8x faster than zlib's level 1 on the
// per-attempt table, and 6 % smaller, measured over the chunks of real SE1b run files). Its
// streams are in the zlib format that libhdf5's deflate filter reads, so any HDF5 reader reads
// the chunks through its usual filters (a test inflates every chunk and reads every dataset
// back through libhdf5); they are not the bytes zlib would make.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

struct libdeflate_compressor;

namespace ilgm::engine {

/// libhdf5's shuffle filter (H5Z_FILTER_SHUFFLE): the `n` bytes at `in`, elements of
/// `element_size` bytes, regrouped into `out` (n bytes) by byte position — every element's
/// first byte, then every element's second byte, ...; the bytes of a last partial element stay
/// at the end as they are.
void shuffle_bytes(const unsigned char* in, std::size_t n, std::size_t element_size,
                   unsigned char* out);

/// Deflate (libdeflate) in the zlib format that libhdf5's deflate filter (H5Z_FILTER_DEFLATE)
/// reads, with one compressor per level, made at its first use and kept.
class Deflater {
 public:
  Deflater() = default;
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
  ~Deflater();

  /// Deflates the `n` bytes at `in` at `level` (1..9) into data() / size(). Returns false,
  /// leaving those unspecified, when the result would not be smaller than the input (the
  /// caller then stores the chunk unfiltered). Errors throw RunError naming `where`.
  bool compress(const unsigned char* in, std::size_t n, int level, const std::string& where);
  /// The last compress()'s result, valid until the next call.
  const unsigned char* data() const { return out_.data(); }
  std::size_t size() const { return size_; }

 private:
  std::array<libdeflate_compressor*, 10> compressors_{};  ///< by level; null until first used
  std::vector<unsigned char> out_;  ///< grows to the largest chunk, never shrinks or clears
  std::size_t size_ = 0;
};

/// The calling thread's Deflater (the writer thread's, or a learner's for the attempt table's
/// chunks, in a sweep).
Deflater& thread_deflater();

/// A chunk as it is stored: the bytes (and their count) and the filter mask of H5Dwrite_chunk.
struct StoredChunk {
  std::uint32_t filter_mask = 0;  ///< bit i set: filter i of the dataset's pipeline skipped
  const unsigned char* data = nullptr;
  std::size_t size = 0;
};

/// The `n` bytes of a whole chunk (elements of `element_size` bytes) as a dataset whose
/// pipeline is [shuffle, deflate(`level`)] (`shuffle`), [deflate(`level`)], or none
/// (`level` 0) stores them: what libhdf5's filters read back (libhdf5's shuffle, then a zlib
/// stream of Deflater's). A chunk that deflate would not make smaller is stored as it is,
/// every filter of the pipeline marked as skipped (they are optional). Shuffling one-byte elements
/// changes nothing and is not done, but the shuffle filter is in the pipeline all the same and is
/// marked with the rest. The result points into `chunk`, `shuffled` (resized as needed) or the
/// thread's Deflater, and is valid until the next call on this thread.
StoredChunk encode_chunk(const unsigned char* chunk, std::size_t n, std::size_t element_size,
                         bool shuffle, int level, std::vector<unsigned char>& shuffled,
                         const std::string& where);

}  // namespace ilgm::engine
