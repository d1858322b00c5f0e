// src/store/attempt_chunks.cpp — see ilgm/store/attempt_chunks.hpp.
#include "ilgm/store/attempt_chunks.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "chunk_filter.hpp"
#include "ilgm/core/error.hpp"

namespace ilgm::engine {
namespace {

constexpr std::int64_t kMaxAttemptChunkRows = 4096;

// The table's columns, in the order of layout::attempt_columns(), by the size of their values
// (RunFileWriter checks every chunk's sizes against its datasets' types).
constexpr std::size_t kColumnBytes[] = {
    sizeof(std::int64_t),  // attempt
    sizeof(std::int32_t),  // condition
    sizeof(std::int32_t),  // h_unit
    sizeof(std::int32_t),  // v_unit
    sizeof(std::int32_t),  // r_unit
    sizeof(std::int8_t),   // outcome (enum, 1 byte)
    sizeof(double),        // E
    sizeof(double),        // reward
    sizeof(std::int32_t),  // n_contacts
    sizeof(std::int8_t),   // grasp_type (enum, 1 byte)
};

}  // namespace

std::int64_t attempt_chunk_rows(const Config& config) {
  const std::int64_t rows = std::max<std::int64_t>(1, config.MAXBABBLE);
  const std::int64_t chunks = (rows + kMaxAttemptChunkRows - 1) / kMaxAttemptChunkRows;
  return (rows + chunks - 1) / chunks;
}

std::size_t AttemptChunk::bytes() const {
  std::size_t n = columns.capacity() * sizeof(Column);
  for (const auto& c : columns) n += c.bytes.capacity();
  return n;
}

AttemptChunkEncoder::AttemptChunkEncoder(const Config& config, int compression)
    : chunk_rows_(attempt_chunk_rows(config)), compression_(compression) {
  ILGM_DEMAND(compression >= 0 && compression <= 9, "attempt table: deflate level outside 0..9");
  for (const std::size_t bytes : kColumnBytes) {
    columns_.push_back(
        {bytes, std::vector<unsigned char>(static_cast<std::size_t>(chunk_rows_) * bytes)});
  }
}

template <class T>
void AttemptChunkEncoder::put(std::size_t column, std::int64_t row, T value) {
  static_assert(std::is_trivially_copyable_v<T>);
  Column& c = columns_[column];
  std::memcpy(c.raw.data() + static_cast<std::size_t>(row) * sizeof(T), &value, sizeof(T));
}

bool AttemptChunkEncoder::add(const learn::AttemptRecord& r) {
  ILGM_DEMAND(rows() < chunk_rows_, "attempt table: a full chunk was not taken");
  if (pending_.capacity() == 0) pending_.reserve(static_cast<std::size_t>(chunk_rows_));
  pending_.push_back(r);
  return rows() == chunk_rows_;
}

void AttemptChunkEncoder::split_into_columns() {
  for (std::int64_t i = 0; i < rows(); ++i) {
    const learn::AttemptRecord& r = pending_[static_cast<std::size_t>(i)];
    put<std::int64_t>(0, i, r.attempt);
    put<std::int32_t>(1, i, r.condition);
    put<std::int32_t>(2, i, r.h_unit);
    put<std::int32_t>(3, i, r.v_unit);
    put<std::int32_t>(4, i, r.r_unit);
    put<std::int8_t>(5, i, static_cast<std::int8_t>(r.outcome));
    put<double>(6, i, r.E);
    put<double>(7, i, r.reward);
    put<std::int32_t>(8, i, r.n_contacts);
    put<std::int8_t>(9, i, static_cast<std::int8_t>(r.grasp_type));
  }
  pending_.clear();
}

AttemptChunk AttemptChunkEncoder::take() {
  AttemptChunk chunk;
  if (rows() == 0) return chunk;
  chunk.rows = rows();
  chunk.compression = compression_;
  chunk.columns.reserve(columns_.size());
  split_into_columns();
  for (Column& c : columns_) {
    const std::size_t used = static_cast<std::size_t>(chunk.rows) * c.element_bytes;
    std::fill(c.raw.begin() + static_cast<std::ptrdiff_t>(used), c.raw.end(), 0);
    const StoredChunk stored =
        encode_chunk(c.raw.data(), c.raw.size(), c.element_bytes,
                     /*shuffle=*/true, compression_, shuffled_, "per-attempt table");
    chunk.columns.push_back({c.element_bytes, stored.filter_mask,
                             std::vector<unsigned char>(stored.data, stored.data + stored.size)});
  }
  return chunk;
}

}  // namespace ilgm::engine
