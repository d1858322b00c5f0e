// ilgm/store/index.hpp — `index.h5` and `summary.csv` of a results directory
// (layout in docs/HDF5.md).
//
// index.h5 holds every run's curves copied into stacks along a first axis `run`: `/curves`
// [run, block, metric], `/test_curves` [run, snapshot, metric], `/conditions` and
// `/test_conditions` (NaN where a run is not complete or shorter), next to a run table
// (`/run_table`: key, replicate, seed, status, wall time, one column per varied key) and external
// links `/runs/<key>` to every complete run file. All paths inside are relative to the results
// directory, so the directory can be moved or copied as a whole.
//
// summary.csv is a tidy table: one row per (configuration, curve, step, metric) with the number
// of complete seeds, their mean, standard deviation and Student-t 95% confidence interval.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "ilgm/sweep/run_spec.hpp"

namespace ilgm::engine {

inline constexpr const char* kIndexFormat = "ilgm-index";  ///< root attribute `format`
inline constexpr std::int64_t kIndexFormatVersion = 3;

struct IndexOptions {
  std::string sweep_name;         ///< root attribute `sweep` of index.h5
  std::vector<std::string> axes;  ///< order of the varied-key columns; other varied keys follow
                                  ///< in name order
};

struct IndexReport {
  std::size_t runs = 0, complete = 0, incomplete = 0, failed = 0, corrupt = 0, missing = 0;
  std::string index_path;    ///< <results_dir>/index.h5
  std::string summary_path;  ///< <results_dir>/summary.csv
};

/// Names of the metric axis of `/curves` (the `/curve` datasets except `block`, which is the
/// block axis itself) and of `/test_curves` (every `/test` dataset), in axis order.
std::vector<std::string> curve_metric_names();
std::vector<std::string> test_metric_names();

/// Builds `<results_dir>/index.h5` and `<results_dir>/summary.csv` for `runs` (one table row
/// per run, in this order; keys must be unique). Each run's state is taken from its files
/// (run_status()); only complete runs are copied and summarised. Both files are written under
/// temporary names and renamed, so a reader never sees a half-built index. Run files are only
/// read. Throws RunError naming the file and object when something cannot be written.
///
/// Streams: each run file is checked against its record (on a second thread, 1024 runs ahead;
/// a file unchanged since it was last verified is not hashed again, see run_status()),
/// opened once, its tables copied and let go; the run table is written 1024 rows at a time;
/// summary.csv is computed from the copies one configuration at a time with one-pass
/// accumulators. Memory beyond `runs` does not grow with their number but for 16 bytes per run
/// and 16 per configuration (hash and position, to group the summary by configuration in any
/// order of the runs); the rest is bounded by the shape of one run: its tables, one
/// configuration's accumulators, 2048 run states, 1024 rows of each run table column, four
/// chunks (about 64 KiB each) of libhdf5's chunk cache per dataset with a run axis, and its
/// metadata cache. Time is linear.
IndexReport build_index(const std::string& results_dir, const RunTable& runs,
                        const IndexOptions& options = {});

}  // namespace ilgm::engine
