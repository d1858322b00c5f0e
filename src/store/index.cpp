// index.h5 (run table, virtual curve stacks, external links) and summary.csv.
#include "ilgm/store/index.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include "h5.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/store/run_file.hpp"
#include "ilgm/store/statistics.hpp"

namespace ilgm::engine {

namespace fs = std::filesystem;

std::vector<std::string> curve_metric_names() {
  std::vector<std::string> names;
  for (const auto& c : curve_columns()) {
    if (std::string(c.name) != "block") names.emplace_back(c.name);
  }
  return names;
}

std::vector<std::string> test_metric_names() { return column_names(test_columns()); }

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// What the index needs to know of one run.
struct RunEntry {
  RunStatus status;
  hsize_t blocks = 0;     ///< rows of /curve (complete runs)
  hsize_t snapshots = 0;  ///< rows of /test (complete runs)
  hsize_t conditions = 0; ///< rows of /conditions (complete runs with a test)
  double wall_time_s = kNaN;
  std::string file;  ///< relative_run_file() (complete runs): what the links and `file` name
};

std::string hex16(std::uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value));
  return text;
}

/// Opens a complete run file and reads the lengths of its curves and its wall time.
void read_run_shape(const std::string& path, RunEntry& entry) {
  h5::Handle fapl = h5::file_access(H5F_LIBVER_EARLIEST, path);
  h5::Handle file = h5::file_handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), path, "open");
  {
    h5::Handle d = h5::open_dataset(file, "/curve", path);
    entry.blocks = h5::dataset_dims(d, path + ": /curve").at(0);
  }
  {
    h5::Handle d = h5::open_dataset(file, "/test", path);
    entry.snapshots = h5::dataset_dims(d, path + ": /test").at(0);
  }
  if (entry.snapshots > 0) {
    h5::Handle d = h5::open_dataset(file, "/conditions", path);
    entry.conditions = h5::dataset_dims(d, path + ": /conditions").at(0);
  }
  h5::Handle prov = h5::open_group(file, "provenance", path);
  if (h5::attribute_exists(prov, "wall_time_s")) {
    entry.wall_time_s = h5::read_attr_double(prov, "wall_time_s", path + ": /provenance");
  }
}

/// A contiguous 1-D (or [n, width]) dataset of `n` rows with description and units.
void write_column(hid_t group, const std::string& where, const std::string& name, hid_t file_type,
                  hid_t mem_type, std::vector<hsize_t> dims, const void* data,
                  const std::string& units, const std::string& description) {
  h5::write_dataset(group, name, file_type, mem_type, dims, data, units, description,
                    where + "/" + name);
}

void write_string_column(hid_t group, const std::string& where, const std::string& name,
                         const std::vector<std::string>& values, const std::string& description) {
  h5::Handle type = h5::string_type();
  std::vector<const char*> texts;
  for (const auto& v : values) texts.push_back(v.c_str());
  write_column(group, where, name, type, type, {values.size()}, texts.data(), "", description);
}

/// One column of the run table holding the value of configuration key `key` for every run.
void write_varied_column(hid_t group, const std::string& where, const std::string& key,
                         const std::vector<RunSpec>& runs) {
  const KeySpec* spec = find_key(key);
  ILGM_DEMAND(spec != nullptr, "index: varied key '" + key + "' is not a configuration key");
  const std::string description = "configuration key " + key + ": " + spec->meaning;
  const std::size_t n = runs.size();
  switch (spec->type) {
    case ValueType::Bool: {
      std::vector<std::int8_t> v;
      for (const auto& r : runs) v.push_back(std::get<bool>(get_value(r.config, key)) ? 1 : 0);
      h5::Handle type = h5::bool_type();
      write_column(group, where, key, type, type, {n}, v.data(), spec->unit, description);
      break;
    }
    case ValueType::Int: {
      std::vector<std::int64_t> v;
      for (const auto& r : runs) v.push_back(std::get<std::int64_t>(get_value(r.config, key)));
      write_column(group, where, key, H5T_STD_I64LE, H5T_NATIVE_INT64, {n}, v.data(), spec->unit,
                   description);
      break;
    }
    case ValueType::Real: {
      std::vector<double> v;
      for (const auto& r : runs) v.push_back(std::get<double>(get_value(r.config, key)));
      write_column(group, where, key, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, v.data(), spec->unit,
                   description);
      break;
    }
    case ValueType::String: {
      std::vector<std::string> v;
      for (const auto& r : runs) v.push_back(std::get<std::string>(get_value(r.config, key)));
      write_string_column(group, where, key, v, description);
      break;
    }
    case ValueType::RealList: {
      const std::size_t width = spec->list_length;
      std::vector<double> v;
      for (const auto& r : runs) {
        const auto list = std::get<std::vector<double>>(get_value(r.config, key));
        ILGM_DEMAND(list.size() == width, "index: list key '" + key + "' of the wrong length");
        v.insert(v.end(), list.begin(), list.end());
      }
      write_column(group, where, key, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, width}, v.data(),
                   spec->unit, description);
      break;
    }
  }
}

const std::vector<ColumnInfo>& table_columns(const std::string& table) {
  return table == "curve" ? curve_columns() : test_columns();
}

/// Position of column `name` in the run file's table `/<table>`.
std::size_t column_index(const std::string& table, const std::string& name) {
  const auto& columns = table_columns(table);
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (name == columns[i].name) return i;
  }
  ILGM_DEMAND(false, "index: no column " + table + ":" + name);
  return 0;
}

/// A virtual dataset [run, step, metric] mapping the columns `metrics` of the table
/// `/<group>` [step, column] of every complete run: one mapping per run (the metrics are
/// consecutive columns of the table), so libhdf5 holds one mapping per run, not one per metric.
void write_stack(hid_t file, const std::string& where, const std::string& name,
                 const std::string& group, const std::vector<std::string>& metrics,
                 const std::vector<RunSpec>& runs, const std::vector<RunEntry>& entries,
                 hsize_t RunEntry::*steps, const std::string& step_name,
                 const std::string& description) {
  const std::string w = where + ": /" + name;
  hsize_t max_steps = 0;
  for (const auto& e : entries) max_steps = std::max(max_steps, e.*steps);
  const std::vector<hsize_t> dims{runs.size(), max_steps, metrics.size()};
  h5::Handle space = h5::simple_space(dims, w);
  h5::Handle dcpl = h5::plist_handle(H5Pcreate(H5P_DATASET_CREATE), w, "H5Pcreate");
  h5::check(H5Pset_obj_track_times(dcpl, false), w, "H5Pset_obj_track_times");
  const double fill = kNaN;
  h5::check(H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &fill), w, "H5Pset_fill_value");
  const hsize_t first_column = column_index(group, metrics.at(0));
  const hsize_t columns = table_columns(group).size();
  for (std::size_t m = 0; m < metrics.size(); ++m) {
    ILGM_DEMAND(column_index(group, metrics[m]) == first_column + m,
                "index: the metrics of /" + name + " are not consecutive columns of /" + group);
  }
  h5::Handle selection = h5::simple_space(dims, w);
  const std::string source_dataset = "/" + group;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const hsize_t n = entries[r].*steps;
    if (!entries[r].status.complete() || n == 0) continue;
    const std::string& source_file = entries[r].file;
    const hsize_t start[3] = {r, 0, 0};
    const hsize_t count[3] = {1, n, metrics.size()};
    h5::check(H5Sselect_hyperslab(selection, H5S_SELECT_SET, start, nullptr, count, nullptr), w,
              "select mapping");
    h5::Handle source = h5::simple_space({n, columns}, w);
    const hsize_t source_start[2] = {0, first_column};
    const hsize_t source_count[2] = {n, metrics.size()};
    h5::check(
        H5Sselect_hyperslab(source, H5S_SELECT_SET, source_start, nullptr, source_count, nullptr),
        w, "select source columns");
    h5::check(H5Pset_virtual(dcpl, selection, source_file.c_str(), source_dataset.c_str(), source),
              w, "H5Pset_virtual");
  }
  h5::Handle dset = h5::dataset_handle(
      H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), w,
      "create virtual dataset");
  h5::write_attr(dset, "description", description, w);
  h5::write_attr(dset, "units", "see attribute metric_units", w);
  h5::write_attr(dset, "dims", std::vector<std::string>{"run", step_name, "metric"}, w);
  h5::write_attr(dset, "metrics", metrics, w);
  std::vector<std::string> units;
  for (const auto& m : metrics)
    units.emplace_back(table_columns(group)[column_index(group, m)].units);
  h5::write_attr(dset, "metric_units", units, w);
}

/// A virtual dataset [run, d1, ..., dk] mapping the whole dataset `/<source>` of rank k of every
/// complete run whose `extent` (its shape, given per run) is not empty, NaN elsewhere. The last
/// dimension (metrics or fields, fixed by the format) is the same for every run.
void write_whole_stack(hid_t file, const std::string& where, const std::string& name,
                       const std::string& source, const std::vector<RunSpec>& runs,
                       const std::vector<RunEntry>& entries,
                       const std::vector<std::vector<hsize_t>>& extents,
                       const std::vector<ColumnInfo>& columns,
                       const std::vector<std::string>& dim_names, const std::string& description) {
  const std::string w = where + ": /" + name;
  const std::size_t rank = dim_names.size() - 1;  // of the source
  std::vector<hsize_t> dims(rank + 1, 0);
  dims[0] = runs.size();
  for (const auto& e : extents) {
    for (std::size_t k = 0; k < e.size(); ++k) dims[k + 1] = std::max(dims[k + 1], e[k]);
  }
  dims[rank] = columns.size();
  h5::Handle space = h5::simple_space(dims, w);
  h5::Handle dcpl = h5::plist_handle(H5Pcreate(H5P_DATASET_CREATE), w, "H5Pcreate");
  h5::check(H5Pset_obj_track_times(dcpl, false), w, "H5Pset_obj_track_times");
  const double fill = kNaN;
  h5::check(H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &fill), w, "H5Pset_fill_value");
  h5::Handle selection = h5::simple_space(dims, w);
  const std::string source_dataset = "/" + source;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const std::vector<hsize_t>& extent = extents[r];
    if (!entries[r].status.complete() || extent.empty() || extent[0] == 0) continue;
    ILGM_DEMAND(extent.size() == rank && extent[rank - 1] == columns.size(),
                "index: /" + name + ": a run's extent does not fit");
    std::vector<hsize_t> start(rank + 1, 0), count(rank + 1, 1);
    start[0] = r;
    for (std::size_t k = 0; k < rank; ++k) count[k + 1] = extent[k];
    h5::check(H5Sselect_hyperslab(selection, H5S_SELECT_SET, start.data(), nullptr, count.data(),
                                  nullptr),
              w, "select mapping");
    h5::Handle source_space = h5::simple_space(extent, w);
    h5::check(H5Sselect_all(source_space), w, "select source");
    const std::string& source_file = entries[r].file;
    h5::check(H5Pset_virtual(dcpl, selection, source_file.c_str(), source_dataset.c_str(),
                             source_space),
              w, "H5Pset_virtual");
  }
  h5::Handle dset = h5::dataset_handle(
      H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), w,
      "create virtual dataset");
  h5::write_attr(dset, "description", description, w);
  h5::write_attr(dset, "units", "see attribute metric_units", w);
  h5::write_attr(dset, "dims", dim_names, w);
  std::vector<std::string> names, units;
  for (const auto& c : columns) {
    names.emplace_back(c.name);
    units.emplace_back(c.units);
  }
  h5::write_attr(dset, "metrics", names, w);
  h5::write_attr(dset, "metric_units", units, w);
}

// ---- summary.csv -----------------------------------------------------------------------------

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string number(double value) {
  if (std::isnan(value)) return "NaN";
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

/// Reads the columns `metrics` of the table `/<group>` [step, column]: [metric][step].
std::vector<std::vector<double>> read_curve(const std::string& path, const std::string& group,
                                            const std::vector<std::string>& metrics) {
  h5::Handle fapl = h5::file_access(H5F_LIBVER_EARLIEST, path);
  h5::Handle file = h5::file_handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), path, "open");
  const std::string object = "/" + group;
  h5::Handle d = h5::open_dataset(file, object, path);
  const std::vector<double> table = h5::read_doubles(d, path + ": " + object);
  const std::size_t columns = table_columns(group).size();
  const std::size_t steps = table.size() / columns;
  std::vector<std::vector<double>> values;
  for (const auto& m : metrics) {
    const std::size_t c = column_index(group, m);
    std::vector<double> column(steps);
    for (std::size_t i = 0; i < steps; ++i) column[i] = table[i * columns + c];
    values.push_back(std::move(column));
  }
  return values;
}

void write_summary(const std::string& path, const std::string& temp, const std::string& results_dir,
                   const std::vector<RunSpec>& runs, const std::vector<RunEntry>& entries,
                   const std::vector<std::string>& varied) {
  // `temp` is in a PrivateDir: no other user can have planted a link there.
  std::ofstream out(temp, std::ios::binary | std::ios::trunc);
  if (!out) throw RunError(temp + ": cannot create");
  out << "config";
  for (const auto& k : varied) out << ',' << csv_field(k);
  out << ",curve,step,metric,n,mean,sd,ci95_low,ci95_high\n";

  // Configurations in order of first appearance.
  std::vector<std::uint64_t> order;
  std::map<std::uint64_t, std::vector<std::size_t>> members;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    auto& list = members[runs[r].config_hash];
    if (list.empty()) order.push_back(runs[r].config_hash);
    list.push_back(r);
  }
  struct Curve {
    const char* label;
    const char* group;
    std::vector<std::string> metrics;
  };
  const std::vector<Curve> curves{{"learning", "curve", curve_metric_names()},
                                  {"test", "test", test_metric_names()}};
  for (const std::uint64_t hash : order) {
    const auto& list = members[hash];
    std::string prefix = hex16(hash);
    for (const auto& k : varied) {
      prefix += ',' + csv_field(format_value(get_value(runs[list.front()].config, k)));
    }
    for (const auto& curve : curves) {
      // values[run][metric][step] of the configuration's complete runs
      std::vector<std::vector<std::vector<double>>> values;
      std::size_t steps = 0;
      for (std::size_t r : list) {
        if (!entries[r].status.complete()) continue;
        values.push_back(
            read_curve((fs::path(results_dir) / entries[r].file).string(), curve.group,
                       curve.metrics));
        for (const auto& v : values.back()) steps = std::max(steps, v.size());
      }
      std::vector<double> sample;
      for (std::size_t step = 0; step < steps; ++step) {
        for (std::size_t m = 0; m < curve.metrics.size(); ++m) {
          sample.clear();
          for (const auto& run : values) {
            if (step < run[m].size()) sample.push_back(run[m][step]);
          }
          const SampleSummary s = summarize(sample);
          out << prefix << ',' << curve.label << ',' << step << ',' << curve.metrics[m] << ','
              << s.n << ',' << number(s.mean) << ',' << number(s.sd) << ',' << number(s.ci95_low)
              << ',' << number(s.ci95_high) << '\n';
        }
      }
    }
  }
  out.flush();
  if (!out) throw RunError(temp + ": cannot write: " + std::strerror(errno));
  out.close();
  if (!out) throw RunError(temp + ": cannot write: " + std::strerror(errno));
  rename_path(temp, path);
}

}  // namespace

IndexReport build_index(const std::string& results_dir, const std::vector<RunSpec>& runs,
                        const IndexOptions& options) {
  auto lock = h5::enter();
  IndexReport report;
  report.runs = runs.size();
  report.index_path = (fs::path(results_dir) / "index.h5").string();
  report.summary_path = (fs::path(results_dir) / "summary.csv").string();
  {
    std::set<std::string> keys;
    for (const auto& r : runs) {
      ILGM_DEMAND(keys.insert(r.key).second, "build_index: run key " + r.key + " appears twice");
    }
  }

  std::vector<RunEntry> entries(runs.size());
  for (std::size_t r = 0; r < runs.size(); ++r) {
    RunEntry& e = entries[r];
    e.status = run_status(results_dir, runs[r].key);
    if (e.status.complete()) {
      e.file = relative_run_file(results_dir, runs[r].key);
      try {
        read_run_shape((fs::path(results_dir) / e.file).string(), e);
      } catch (const RunError& error) {
        e.status = {RunState::kCorrupt, error.what()};
      }
    }
    switch (e.status.state) {
      case RunState::kComplete:
        ++report.complete;
        break;
      case RunState::kIncomplete:
        ++report.incomplete;
        break;
      case RunState::kFailed:
        ++report.failed;
        break;
      case RunState::kCorrupt:
        ++report.corrupt;
        break;
      case RunState::kMissing:
        ++report.missing;
        break;
    }
  }

  // Varied keys: the given axis order first, then any other varied key by name.
  std::vector<std::string> varied;
  {
    std::set<std::string> all;
    for (const auto& r : runs) {
      for (const auto& [k, v] : r.varied) all.insert(k);
    }
    for (const auto& a : options.axes) {
      if (all.erase(a) > 0) varied.push_back(a);
    }
    varied.insert(varied.end(), all.begin(), all.end());
  }

  // Written in a directory of this process's own and renamed into place: a link planted at
  // index.h5 or summary.csv is replaced, never written through.
  ensure_real_directory(results_dir);
  remove_stale_private_dirs(results_dir, kClaimLease);  // of a process killed while indexing
  const PrivateDir workspace(results_dir);
  const std::string temp = workspace.file("index.h5");
  {
    const std::string& w = temp;
    h5::Handle fapl = h5::file_access(H5F_LIBVER_V18, w);
    h5::Handle fcpl = h5::plist_handle(H5Pcreate(H5P_FILE_CREATE), w, "H5Pcreate");
    h5::check(H5Pset_obj_track_times(fcpl, false), w, "H5Pset_obj_track_times");
    h5::Handle file =
        h5::file_handle(H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, fcpl, fapl), w, "create file");
    h5::write_attr(file, "format", kIndexFormat, w);
    h5::write_attr(file, "format_version", kIndexFormatVersion, w);
    h5::write_attr(file, "sweep", options.sweep_name, w);
    h5::write_attr(file, "runs", static_cast<std::int64_t>(runs.size()), w);
    h5::write_attr(file, "description",
                   "ILGM sweep index: run table, curves of every run stacked as virtual datasets "
                   "over runs/<key>.h5 (NaN where missing), external links /runs/<key>; layout in "
                   "docs/HDF5.md",
                   w);

    // ---- the run table
    {
      h5::Handle table = h5::create_group(file, "run_table", w);
      const std::string tw = w + ": /run_table";
      std::vector<std::string> keys, configs, statuses_reason, files;
      std::vector<std::int64_t> replicates;
      std::vector<std::uint64_t> seeds;
      std::vector<std::int8_t> states;
      std::vector<double> walls;
      for (std::size_t r = 0; r < runs.size(); ++r) {
        keys.push_back(runs[r].key);
        configs.push_back(hex16(runs[r].config_hash));
        replicates.push_back(runs[r].replicate);
        seeds.push_back(runs[r].seed);
        states.push_back(static_cast<std::int8_t>(entries[r].status.state));
        statuses_reason.push_back(entries[r].status.reason);
        walls.push_back(entries[r].status.complete() ? entries[r].wall_time_s : kNaN);
        files.push_back(entries[r].status.complete() ? entries[r].file : "");
      }
      const std::size_t n = runs.size();
      write_string_column(table, tw, "key", keys, "run key (file stem of runs/<key>.h5)");
      write_string_column(table, tw, "config", configs,
                          "configuration hash (16 hex digits); runs of one configuration differ "
                          "only by replicate");
      write_column(table, tw, "replicate", H5T_STD_I64LE, H5T_NATIVE_INT64, {n}, replicates.data(),
                   "index", "replicate index (seeds axis)");
      write_column(table, tw, "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, {n}, seeds.data(), "",
                   "the run's random seed");
      std::vector<std::pair<std::string, int>> members;
      for (int s = 0; s <= static_cast<int>(RunState::kMissing); ++s) {
        members.emplace_back(run_state_name(static_cast<RunState>(s)), s);
      }
      h5::Handle status_type = h5::enum_type(members, tw + "/status");
      write_column(table, tw, "status", status_type, status_type, {n}, states.data(), "code",
                   "state of the run's output when the index was built");
      write_string_column(table, tw, "reason", statuses_reason,
                          "why the run is not complete (empty when complete)");
      write_column(table, tw, "wall_time_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, walls.data(),
                   "s", "wall time of the run (NaN unless complete)");
      write_string_column(table, tw, "file", files,
                          "run file relative to the results directory (empty unless complete)");
      std::vector<std::string> columns{"key",    "config", "replicate",   "seed",
                                       "status", "reason", "wall_time_s", "file"};
      for (const auto& k : varied) {
        ILGM_DEMAND(std::find(columns.begin(), columns.end(), k) == columns.end(),
                    "index: varied key '" + k + "' collides with a run table column");
        write_varied_column(table, tw, k, runs);
        columns.push_back(k);
      }
      h5::write_attr(table, "description", "one row per run of the sweep, in manifest order", tw);
      h5::write_attr(table, "columns", columns, tw);
      h5::write_attr(table, "varied_keys", varied, tw);
    }

    // ---- the stacked curves (virtual datasets)
    write_stack(file, w, "curves", "curve", curve_metric_names(), runs, entries, &RunEntry::blocks,
                "block",
                "learning curves of every run [run, block, metric] (virtual: maps "
                "runs/<key>.h5:/curve [block, metric] without its block column; NaN where the run "
                "is not complete or shorter)");
    write_stack(
        file, w, "test_curves", "test", test_metric_names(), runs, entries, &RunEntry::snapshots,
        "snapshot",
        "test curves of every run [run, snapshot, metric] (virtual: maps "
        "runs/<key>.h5:/test [snapshot, metric]; NaN where the run is not complete or shorter)");

    // ---- test mode per condition (virtual datasets)
    {
      std::vector<std::vector<hsize_t>> condition_extents, test_extents;
      for (const auto& e : entries) {
        const bool some = e.status.complete() && e.snapshots > 0;
        condition_extents.push_back(
            some ? std::vector<hsize_t>{e.conditions, condition_columns().size()}
                 : std::vector<hsize_t>{});
        test_extents.push_back(some ? std::vector<hsize_t>{e.snapshots, e.conditions,
                                                           condition_test_columns().size()}
                                    : std::vector<hsize_t>{});
      }
      write_whole_stack(file, w, "conditions", "conditions", runs, entries, condition_extents,
                        condition_columns(), {"run", "condition", "field"},
                        "the conditions each run's test mode evaluated [run, condition, field] "
                        "(virtual: maps runs/<key>.h5:/conditions; NaN where the run is not "
                        "complete or has fewer conditions)");
      write_whole_stack(file, w, "test_conditions", "test_conditions", runs, entries,
                        test_extents, condition_test_columns(),
                        {"run", "snapshot", "condition", "metric"},
                        "test mode per condition of every run [run, snapshot, condition, metric] "
                        "(virtual: maps runs/<key>.h5:/test_conditions; NaN where the run is not "
                        "complete, shorter or has fewer conditions)");
    }

    // ---- dimension scales: named dimensions and coordinates for netCDF-4 readers (xarray)
    {
      std::vector<std::string> keys;
      for (const auto& r : runs) keys.push_back(r.key);
      std::map<std::string, h5::Handle> scales;
      scales.emplace("run", h5::create_string_coordinate(
                                file, "run", keys, "run keys, in manifest order (/run_table)", w));
      for (const char* d : {"block", "snapshot", "condition"}) {
        scales.emplace(d, h5::create_dimension(file, d, w));
      }
      const std::vector<std::pair<const char*, std::vector<std::string>>> metrics{
          {"curve_metric", curve_metric_names()},
          {"test_metric", test_metric_names()},
          {"condition_field", column_names(condition_columns())},
          {"condition_metric", column_names(condition_test_columns())}};
      for (const auto& [name, values] : metrics) {
        scales.emplace(name, h5::create_string_coordinate(file, name, values,
                                                          "names of the columns", w));
      }
      const std::vector<std::pair<std::string, std::vector<std::string>>> labelled{
          {"curves", {"run", "block", "curve_metric"}},
          {"test_curves", {"run", "snapshot", "test_metric"}},
          {"conditions", {"run", "condition", "condition_field"}},
          {"test_conditions", {"run", "snapshot", "condition", "condition_metric"}}};
      for (const auto& [dataset, dims] : labelled) {
        if (!h5::link_exists(file, dataset)) continue;
        h5::Handle d = h5::open_dataset(file, dataset, w);
        std::vector<hid_t> ids;
        for (const auto& dim : dims) ids.push_back(scales.at(dim));
        h5::attach_dimensions(d, ids, w + ": /" + dataset);
      }
      h5::Handle table = h5::open_group(file, "run_table", w);
      for (const auto& column : h5::read_attr_strings(table, "columns", w)) {
        h5::Handle d = h5::open_dataset(table, column, w);
        h5::attach_dimensions(d, {scales.at("run")}, w + ": /run_table/" + column);
      }
    }

    // ---- external links to the complete run files
    {
      h5::Handle group = h5::create_group(file, "runs", w);
      h5::write_attr(group, "description",
                     "external links to the complete run files (runs/<key>.h5), by key",
                     w + ": /runs");
      for (std::size_t r = 0; r < runs.size(); ++r) {
        if (!entries[r].status.complete()) continue;
        const std::string& target = entries[r].file;
        h5::check(H5Lcreate_external(target.c_str(), "/", group, runs[r].key.c_str(), H5P_DEFAULT,
                                     H5P_DEFAULT),
                  w + ": /runs/" + runs[r].key, "create external link");
      }
    }
    file.close(w);
  }
  rename_path(temp, report.index_path);
  write_summary(report.summary_path, workspace.file("summary.csv"), results_dir, runs, entries,
                varied);
  return report;
}

}  // namespace ilgm::engine
