// ilgm/sweep/run_spec.hpp — one run of a sweep, and the sweep's output settings.
//
// A run is one independent learner: one resolved configuration plus one replicate index
// (docs/SWEEPS.md "Run identity"). Its key names its files and is a content hash of the
// configuration's Science keys and the replicate; its seed derives from (master seed,
// configuration hash, replicate). Neither depends on time, order, a counter or a run option.
#pragma once

#include <cstdint>
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ilgm/core/config.hpp"

namespace ilgm::engine {

/// What names a run and sets it apart in its sweep, without its configuration: enough for
/// status, verify, the index and the plan's table.
struct RunId {
  std::string key;                ///< hex content hash of (canonical config, replicate); file stem
  std::uint64_t config_hash = 0;  ///< 64-bit content hash of identity_json(config)
  std::int64_t replicate = 0;     ///< replicate index from the seeds axis
  std::uint64_t seed = 0;         ///< derive_seed({master_seed, config_hash, replicate})
  /// The keys whose values differ from the sweep's base (after fixed overrides are NOT counted:
  /// only the swept axes), as written in a sweep file: the columns of `ilgm plan` and of the
  /// run table in index.h5.
  std::map<std::string, Value> varied;
};

/// A run with its resolved configuration: what a learner needs.
struct RunSpec : RunId {
  Config config;            ///< the resolved configuration
  std::string config_json;  ///< canonical_json(config): every key, run options too
};

/// The runs of a sweep, of a shard or of a manifest, each made when it is asked for: a sweep
/// of a million runs holds 8 bytes per run (its key), not a million configurations. Copies
/// share their runs. Iteration yields RunSpec by value.
class RunTable {
 public:
  /// Where the runs come from: a sweep's expansion (ilgm/sweep/sweep.hpp), a manifest
  /// (ilgm/sweep/manifest.hpp) or a vector.
  class Source {
   public:
    virtual ~Source() = default;
    virtual std::size_t size() const = 0;
    virtual RunSpec run(std::size_t i) const = 0;
    virtual RunId id(std::size_t i) const { return run(i); }
    virtual std::string key(std::size_t i) const { return id(i).key; }
  };

  RunTable() = default;
  /// A table holding `runs` (tests and small lists).
  RunTable(std::vector<RunSpec> runs);  // NOLINT: a vector of runs is a table of them
  explicit RunTable(std::shared_ptr<const Source> source) : source_(std::move(source)) {}

  std::size_t size() const { return subset_ ? subset_->size() : source_ ? source_->size() : 0; }
  bool empty() const { return size() == 0; }
  /// Run i with its configuration (made anew on each call).
  RunSpec operator[](std::size_t i) const { return source_->run(at(i)); }
  /// Run i without its configuration (cheaper).
  RunId id(std::size_t i) const { return source_->id(at(i)); }
  std::string key(std::size_t i) const { return source_->key(at(i)); }
  /// The runs at `positions` (into this table), in that order.
  RunTable subset(std::vector<std::size_t> positions) const;

  class iterator {
   public:
    using value_type = RunSpec;
    using difference_type = std::ptrdiff_t;
    using reference = RunSpec;
    using pointer = void;
    using iterator_category = std::input_iterator_tag;
    iterator(const RunTable* t, std::size_t i) : t_(t), i_(i) {}
    RunSpec operator*() const { return (*t_)[i_]; }
    iterator& operator++() { return ++i_, *this; }
    bool operator==(const iterator& o) const { return i_ == o.i_; }
    bool operator!=(const iterator& o) const { return i_ != o.i_; }

   private:
    const RunTable* t_;
    std::size_t i_;
  };
  iterator begin() const { return {this, 0}; }
  iterator end() const { return {this, size()}; }

 private:
  std::size_t at(std::size_t i) const { return subset_ ? (*subset_)[i] : i; }
  std::shared_ptr<const Source> source_;
  std::shared_ptr<const std::vector<std::size_t>> subset_;  ///< positions in source_, or all
};

struct OutputSettings {
  std::string dir;              ///< results directory (default results/<sweep name>)
  bool enabled = true;          ///< false: run without writing run files (benchmarks only)
  bool write_weights = true;    ///< weight snapshots in the run files
  /// Deflate level 0..9 of the per-attempt table (the small tables are never filtered). 1:
  /// on real SE1b tables it stores 6 % more bytes than level 4 (4.64x against 4.92x) for
  /// about 2 ms less CPU per run.
  int compression = 1;
  /// Deflate level 0..9 for weight snapshots (deflate without shuffle). Default 0: level 1
  /// stores SE1a's weights 7.4x smaller, but those of longer runs (SE1b, SE2, SE4), where most
  /// weights change between snapshots, only 1.16-1.36x for 9-160 ms of CPU per run
  /// (docs/HDF5.md).
  int weights_compression = 0;
};

/// A sweep expanded into its runs.
struct Sweep {
  std::string name;             ///< sweep name (the `name` key, else the file stem)
  std::string file;             ///< path of the sweep file as given
  std::string base;             ///< preset name or base sweep file
  std::string description;      ///< the sweep file's `description` ("" if none)
  std::uint64_t master_seed = 0;
  OutputSettings output;
  std::vector<std::string> axes;  ///< names of the varied keys, in file order
  RunTable runs;                  ///< in expansion order (product, then zip, then replicate)
  /// The configuration every run starts from: the base with [set] and single-valued --set
  /// applied; a run's configuration is this with its `varied` values set.
  Config fixed;
  /// The text of the sweep file as read ("" for a sweep of a preset given on the command line).
  std::string source_text;
  /// The whole sweep as one self-contained sweep file (a preset base, every fixed key in [set],
  /// the axes, seeds and output settings, base files and flags applied): loading it gives the
  /// same runs, keys and seeds. `ilgm run` writes it to <dir>/sweep.toml.
  std::string expanded;
};

}  // namespace ilgm::engine
