// ilgm/store/attempt_chunks.hpp — the per-attempt table's chunks, encoded where the rows are
// made.
//
// A run file stores its per-attempt table (record_attempts = true) as chunks of every column,
// shuffled and deflated (docs/HDF5.md). That filtering is most of what the table costs, and on
// the one writer thread it would take its CPU time from whichever learner shares the writer's
// core, so the sweep would wait for that learner. An
// AttemptChunkEncoder, which calls no HDF5 function, lets each learner thread encode its own
// rows; the writer only stores the chunks (RunFileWriter::on_attempt_chunk), byte for byte
// what it would have made of the rows itself (it uses the same encoder for rows).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/learn/results.hpp"

namespace ilgm::engine {

/// Rows per chunk of the per-attempt table, one row per babbling attempt (MAXBABBLE rows): as
/// few chunks of at most 4096 rows as hold them, split evenly. A chunk is filtered whole, fill
/// included, so a fixed 4096 rows would make an SE1a table (1000 rows) compress four times the
/// bytes it holds.
std::int64_t attempt_chunk_rows(const Config& config);

/// One chunk of every column of the table, as the run file stores it.
struct AttemptChunk {
  struct Column {
    std::size_t element_bytes = 0;  ///< of the column's type
    std::uint32_t filter_mask = 0;  ///< H5Dwrite_chunk's: the filters skipped for this chunk
    std::vector<unsigned char> bytes;
  };
  std::int64_t rows = 0;        ///< rows it holds: attempt_chunk_rows, but in a run's last chunk
  int compression = 0;          ///< the deflate level it was encoded at
  std::vector<Column> columns;  ///< in the table's column order (docs/HDF5.md)

  /// The heap memory it holds (its columns), for the writer queue's byte bound; not its own
  /// size, which the message that carries it counts.
  std::size_t bytes() const;
};

/// Encodes one run's attempt rows into AttemptChunks: `config`'s chunk size, the table's column
/// types, deflated at `compression` (OutputSettings::compression, 0..9; shuffled first).
class AttemptChunkEncoder {
 public:
  AttemptChunkEncoder(const Config& config, int compression);

  /// Adds one row; true when that filled the chunk (take() it before the next add()).
  bool add(const learn::AttemptRecord& record);
  /// The rows added since the last take(), encoded, the rest of the chunk zeros as libhdf5
  /// fills it; `rows` 0 and no columns if there were none. Errors of deflate throw RunError.
  AttemptChunk take();
  /// Rows added since the last take().
  std::int64_t rows() const { return static_cast<std::int64_t>(pending_.size()); }
  std::int64_t chunk_rows() const { return chunk_rows_; }

 private:
  struct Column {
    std::size_t element_bytes;
    std::vector<unsigned char> raw;  ///< one chunk of values
  };
  template <class T>
  void put(std::size_t column, std::int64_t row, T value);
  /// The pending rows into the columns' chunks (and pending_ emptied).
  void split_into_columns();

  std::int64_t chunk_rows_;
  int compression_;
  std::vector<Column> columns_;
  /// The rows since the last take(), as they came: a learner adds one between two attempts,
  /// which leave little of the columns' ten buffers in its caches, so rows are copied into
  /// the columns only when the chunk is encoded.
  std::vector<learn::AttemptRecord> pending_;
  std::vector<unsigned char> shuffled_;
};

}  // namespace ilgm::engine
