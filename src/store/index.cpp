// index.h5 (run table, the runs' curves copied into stacks, external links) and summary.csv,
// built in one pass over the runs and one over their configurations, so that memory is bounded
// whatever the number of runs (index.hpp gives the bound).
#include "ilgm/store/index.hpp"

#include <hdf5_hl.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <type_traits>

#include "h5.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/hash.hpp"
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
/// Rows of a run table column held before they are written (a write per row would cost about
/// a third more time): the table's memory is one batch.
constexpr hsize_t kBatch = 1024;
/// Bytes of a chunk (more only when one run's table is larger): small enough that reading one
/// run (h5py, the summary) reads little else.
constexpr std::size_t kChunkBytes = 64 * 1024;
/// Chunks of a dataset that libhdf5 caches: those that the rows being written fill (a run's
/// row spans more than one when a longer run made the dataset grow), each written when it
/// leaves the cache. So memory is these chunks, not libhdf5's default of 1 MiB per dataset.
constexpr std::size_t kCachedChunks = 4;

/// The dataspace of `dataset` with the block at `start` of size `count` selected.
h5::Handle select_in(hid_t dataset, const std::vector<hsize_t>& start,
                     const std::vector<hsize_t>& count, const std::string& where) {
  h5::Handle space = h5::space_handle(H5Dget_space(dataset), where, "H5Dget_space");
  h5::check(
      H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
      where, "H5Sselect_hyperslab");
  return space;
}

/// A dataset [run, d1, ..., dk] of index.h5, chunked, that the runs fill row by row. An axis
/// given as 0 grows to the longest run's as rows come (the curves: no pass over the run files
/// is needed to find their length), so the dataset is made at the first row, whose shape gives
/// the chunks theirs. Stacks write each run at its place and libhdf5's chunk cache gathers the
/// runs of a chunk; run table columns put() rows in order, written a batch at a time. What no
/// run wrote reads as the fill value, NaN for float64.
class RunDataset {
 public:
  RunDataset(hid_t loc, std::string name, hid_t file_type, hid_t mem_type, hsize_t runs,
             std::vector<hsize_t> axes, std::string units, std::string description,
             const std::string& where)
      : loc_(loc),
        name_(std::move(name)),
        attrs_{std::move(units), std::move(description)},
        where_(where) {
    file_type_ = h5::type_handle(H5Tcopy(file_type), where_, "H5Tcopy");
    mem_type_ = h5::type_handle(H5Tcopy(mem_type), where_, "H5Tcopy");
    dims_ = {runs};
    dims_.insert(dims_.end(), axes.begin(), axes.end());
  }

  const std::vector<hsize_t>& dims() const { return dims_; }

  /// Writes `rows` rows from `first` on from `data` (of the memory type, row-major), each of
  /// the shape `extent` (the axes after run).
  void write(hsize_t first, hsize_t rows, const std::vector<hsize_t>& extent, const void* data) {
    if (!dataset_.valid()) create(extent);
    std::vector<hsize_t> start(dims_.size(), 0), count{rows};
    start[0] = first;
    count.insert(count.end(), extent.begin(), extent.end());
    if (!std::equal(count.begin() + 1, count.end(), dims_.begin() + 1, std::less_equal<>())) {
      for (std::size_t k = 1; k < dims_.size(); ++k) dims_[k] = std::max(dims_[k], count.at(k));
      h5::check(H5Dset_extent(dataset_, dims_.data()), where_, "H5Dset_extent");
    }
    h5::check(H5Dwrite(dataset_, mem_type_, h5::simple_space(count, where_),
                       select_in(dataset_, start, count, where_), H5P_DEFAULT, data),
              where_, "write runs");
  }

  /// Adds the next row of a column of fixed shape: a number, a bool (h5::bool_type()), a
  /// string or a list.
  template <class T>
  void put(const T& value) {
    if constexpr (std::is_same_v<T, std::string>) {
      texts_.push_back(value);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      for (const double v : value) put_bytes(v);
    } else {
      static_assert(std::is_arithmetic_v<T>, "a number, a bool, a string or a list");
      put_bytes(std::conditional_t<std::is_same_v<T, bool>, std::int8_t, T>(value));
    }
    if (++pending_ < kBatch && written_ + pending_ < dims_[0]) return;
    std::vector<const char*> texts;
    for (const auto& t : texts_) texts.push_back(t.c_str());
    write(written_, pending_, {dims_.begin() + 1, dims_.end()},
          texts_.empty() ? static_cast<const void*>(bytes_.data()) : texts.data());
    written_ += pending_;
    pending_ = 0;
    bytes_.clear();
    texts_.clear();
  }

  /// Row `run` [d1, ..., dk] as float64.
  std::vector<double> read(hsize_t run) const {
    std::vector<hsize_t> start(dims_.size(), 0), count = dims_;
    start[0] = run;
    count[0] = 1;
    std::size_t n = 1;
    for (const hsize_t c : count) n *= static_cast<std::size_t>(c);
    std::vector<double> row(n, kNaN);
    if (!dataset_.valid() || n == 0) return row;
    h5::check(H5Dread(dataset_, H5T_NATIVE_DOUBLE, h5::simple_space(count, where_),
                      select_in(dataset_, start, count, where_), H5P_DEFAULT, row.data()),
              where_, "read a run");
    return row;
  }

  /// The dataset, made now if no run wrote a row.
  hid_t finish() {
    if (!dataset_.valid()) create(std::vector<hsize_t>(dims_.size() - 1, 1));
    return dataset_;
  }

 private:
  void create(const std::vector<hsize_t>& extent) {
    std::vector<hsize_t> max_dims{std::max<hsize_t>(dims_[0], 1)}, chunk{1};  // max >= a chunk
    std::size_t bytes = H5Tget_size(file_type_);
    for (std::size_t k = 1; k < dims_.size(); ++k) {
      max_dims.push_back(dims_[k] == 0 ? H5S_UNLIMITED : dims_[k]);
      chunk.push_back(std::max({extent.at(k - 1), dims_[k], hsize_t{1}}));
      bytes *= static_cast<std::size_t>(chunk[k]);
    }
    chunk[0] = std::clamp<hsize_t>(kChunkBytes / bytes, 1, max_dims[0]);
    h5::Handle space = h5::space_handle(
        H5Screate_simple(static_cast<int>(dims_.size()), dims_.data(), max_dims.data()), where_,
        "H5Screate_simple");
    h5::Handle dcpl = h5::plist_handle(H5Pcreate(H5P_DATASET_CREATE), where_, "H5Pcreate");
    // No time stamps: the same runs give the same index.
    h5::check(H5Pset_obj_track_times(dcpl, false), where_, "H5Pset_obj_track_times");
    h5::check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), where_,
              "H5Pset_chunk");
    if (H5Tequal(mem_type_, H5T_NATIVE_DOUBLE) > 0) {
      h5::check(H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &kNaN), where_, "H5Pset_fill_value");
    }
    h5::Handle dapl = h5::plist_handle(H5Pcreate(H5P_DATASET_ACCESS), where_, "H5Pcreate");
    h5::check(
        H5Pset_chunk_cache(dapl, 521, kCachedChunks * bytes * chunk[0], H5D_CHUNK_CACHE_W0_DEFAULT),
        where_, "H5Pset_chunk_cache");
    dataset_ = h5::dataset_handle(
        H5Dcreate2(loc_, name_.c_str(), file_type_, space, H5P_DEFAULT, dcpl, dapl), where_,
        "create dataset");
    h5::write_attr(dataset_, "units", attrs_[0], where_);
    h5::write_attr(dataset_, "description", attrs_[1], where_);
  }

  template <class T>
  void put_bytes(T value) {
    const auto* p = reinterpret_cast<const unsigned char*>(&value);
    bytes_.insert(bytes_.end(), p, p + sizeof value);
  }

  hid_t loc_;
  std::string name_, attrs_[2], where_;
  h5::Handle file_type_, mem_type_, dataset_;
  std::vector<hsize_t> dims_;
  std::vector<unsigned char> bytes_;  // rows put and not yet written
  std::vector<std::string> texts_;
  hsize_t pending_ = 0, written_ = 0;
};

/// A stack of index.h5: the dataset `source` of every complete run file (its columns from
/// `first` on, named `columns`) along a first axis `run`; `scales` names the other axes.
struct StackDef {
  const char* name;
  const char* source;
  std::size_t first;
  std::vector<ColumnInfo> columns;
  std::vector<std::string> scales;
  const char* description;
};

std::vector<StackDef> stack_defs() {
  // /curves leaves out /curve's first column, `block`: the block axis itself.
  ILGM_DEMAND(std::string(curve_columns()[0].name) == "block", "index: /curve starts with block");
  const auto def = [](const char* name, const char* source, std::size_t first,
                      const std::vector<ColumnInfo>& columns, std::vector<std::string> scales,
                      const char* description) {
    return StackDef{name, source, first, columns, std::move(scales), description};
  };
  return {def("curves", "curve", 1, {curve_columns().begin() + 1, curve_columns().end()},
              {"block", "curve_metric"},
              "learning curves of every run [run, block, metric], from the run files' /curve "
              "without its block column; NaN where the run is not complete or shorter"),
          def("test_curves", "test", 0, test_columns(), {"snapshot", "test_metric"},
              "test curves of every run [run, snapshot, metric], from the run files' /test; NaN "
              "where the run is not complete or shorter"),
          def("conditions", "conditions", 0, condition_columns(), {"condition", "condition_field"},
              "the conditions each run's test mode evaluated [run, condition, field], from "
              "the run files' /conditions; NaN where the run is not complete or has fewer"),
          def("test_conditions", "test_conditions", 0, condition_test_columns(),
              {"snapshot", "condition", "condition_metric"},
              "test mode per condition of every run [run, snapshot, condition, metric], from "
              "the run files' /test_conditions; NaN where the run is not complete, shorter or "
              "has fewer conditions")};
}

/// A table of a run file: its shape and its values (row-major).
struct Table {
  std::vector<hsize_t> extent;
  std::vector<double> values;
};

/// Reads the tables of `defs` (the columns from `first` on) and the wall time of a complete
/// run file, all before anything is copied: a file that fails to read leaves only its row
/// (corrupt) in the index. A run without tests has neither /conditions nor /test_conditions.
std::vector<Table> read_run(const std::string& path, const std::vector<StackDef>& defs,
                            double& wall_time_s) {
  h5::Handle fapl = h5::file_access(H5F_LIBVER_EARLIEST, path);
  h5::Handle file = h5::file_handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), path, "open");
  std::vector<Table> tables(defs.size());
  for (std::size_t s = 0; s < defs.size() && (s < 2 || tables[1].extent[0] > 0); ++s) {
    const StackDef& def = defs[s];
    const std::string w = path + ": /" + def.source;
    h5::Handle d = h5::open_dataset(file, def.source, path);
    std::vector<hsize_t> extent = h5::dataset_dims(d, w);
    const std::size_t width = def.first + def.columns.size();
    if (extent.size() != def.scales.size() || extent.back() != width) {
      throw RunError(w + ": not of the shape of the format");
    }
    const std::vector<double> all = h5::read_doubles(d, w);
    for (std::size_t v = 0; v < all.size(); ++v) {
      if (v % width >= def.first) tables[s].values.push_back(all[v]);
    }
    extent.back() = def.columns.size();
    tables[s].extent = std::move(extent);
  }
  h5::Handle prov = h5::open_group(file, "provenance", path);
  wall_time_s = h5::attribute_exists(prov, "wall_time_s")
                    ? h5::read_attr_double(prov, "wall_time_s", path + ": /provenance")
                    : kNaN;
  return tables;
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

/// The value of varied key `k` of `run`: every run of a table has the same varied keys.
const Value& varied_value(const RunId& run, const std::string& k) {
  const auto it = run.varied.find(k);
  ILGM_DEMAND(it != run.varied.end(),
              "index: run " + run.key + " has no value of varied key '" + k + "'");
  return it->second;
}

/// (hash, position) of every run.
using Members = std::vector<std::pair<std::uint64_t, std::size_t>>;

/// Writes summary.csv to `temp` (in a PrivateDir, where no one can have planted a link) from
/// the curves as copied into the index (stacks 0 and 1). `members` holds (configuration hash,
/// position) of every run: sorted, it puts each configuration's runs together, so only one
/// configuration's accumulators exist at a time whatever the order of the runs; configurations
/// are then taken in the order of their first run.
void write_summary(const std::string& temp, const RunTable& runs, Members& members,
                   const std::vector<std::string>& varied, const std::vector<StackDef>& defs,
                   const std::vector<RunDataset>& stacks) {
  std::ofstream out(temp, std::ios::binary | std::ios::trunc);
  if (!out) throw RunError(temp + ": cannot create");
  out << "config";
  for (const auto& k : varied) out << ',' << csv_field(k);
  out << ",curve,step,metric,n,mean,sd,ci95_low,ci95_high\n";
  std::sort(members.begin(), members.end());
  std::vector<std::pair<std::size_t, std::size_t>> configs;  // (first run, first member)
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (i == 0 || members[i].first != members[i - 1].first) {
      configs.emplace_back(members[i].second, i);
    }
  }
  std::sort(configs.begin(), configs.end());
  for (const auto& [first_run, begin] : configs) {
    const std::uint64_t hash = members[begin].first;
    std::string prefix = hex16(hash);
    const RunId first = runs.id(first_run);
    for (const auto& k : varied) prefix += ',' + csv_field(format_value(varied_value(first, k)));
    for (std::size_t c = 0; c < 2; ++c) {
      const std::vector<ColumnInfo>& metrics = defs[c].columns;
      std::vector<SampleAccumulator> sample(stacks[c].dims()[1] * metrics.size());
      // A run's rows past its end, and every row of a run that is not complete, are NaN and
      // add nothing. Every row a run has holds numbers (its first columns are counts), so the
      // configuration has the steps up to its last row with a number.
      std::size_t steps = 0;
      for (std::size_t i = begin; i < members.size() && members[i].first == hash; ++i) {
        const std::vector<double> row = stacks[c].read(members[i].second);
        for (std::size_t v = 0; v < row.size(); ++v) {
          sample[v].add(row[v]);
          if (!std::isnan(row[v])) steps = std::max(steps, v / metrics.size() + 1);
        }
      }
      for (std::size_t v = 0; v < steps * metrics.size(); ++v) {
        const SampleSummary s = sample[v].summary();
        out << prefix << ',' << (c == 0 ? "learning" : "test") << ',' << v / metrics.size() << ','
            << metrics[v % metrics.size()].name << ',' << s.n << ',' << number(s.mean) << ','
            << number(s.sd) << ',' << number(s.ci95_low) << ',' << number(s.ci95_high) << '\n';
      }
    }
  }
  out.close();
  if (!out) throw RunError(temp + ": cannot write: " + std::strerror(errno));
}

/// What the run table's columns take from a run.
struct Row {
  const RunId& run;
  const RunStatus& status;
  double wall_time_s;
  const std::string& file;  ///< relative_run_file() of a complete run, else empty
};
using Fill = std::function<void(RunDataset&, const Row&)>;

}  // namespace

IndexReport build_index(const std::string& results_dir, const RunTable& runs,
                        const IndexOptions& options) {
  auto lock = h5::enter();
  IndexReport report;
  report.runs = runs.size();
  report.index_path = (fs::path(results_dir) / "index.h5").string();
  report.summary_path = (fs::path(results_dir) / "summary.csv").string();

  // The one structure that grows with the runs, 16 bytes each: first (key, position), sorted
  // so that equal keys meet; then (configuration hash, position).
  Members members(runs.size());
  const std::hash<std::string> hash{};
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const std::string k = runs.key(r);
    members[r] = {parse_hex16(k).value_or(hash(k)), r};
  }
  std::sort(members.begin(), members.end());
  for (std::size_t i = 1; i < members.size(); ++i) {
    if (members[i].first != members[i - 1].first) continue;
    const std::string k = runs.key(members[i].second);
    ILGM_DEMAND(k != runs.key(members[i - 1].second),
                "build_index: run key " + k + " appears twice");
  }

  // Varied keys, the same for every run of a table (varied_value() checks it): the given
  // axis order first, then any other varied key by name.
  std::set<std::string> others;
  if (!runs.empty()) {
    for (const auto& [k, v] : runs.id(0).varied) others.insert(k);
  }
  std::vector<std::string> varied;
  for (const auto& a : options.axes) {
    if (others.erase(a) > 0) varied.push_back(a);
  }
  varied.insert(varied.end(), others.begin(), others.end());

  // Written in a directory of this process's own and renamed into place: a link planted at
  // index.h5 or summary.csv is replaced, never written through.
  ensure_real_directory(results_dir);
  remove_stale_private_dirs(results_dir, kClaimLease);  // of a process killed while indexing
  const PrivateDir workspace(results_dir);
  const std::string temp = workspace.file("index.h5");
  const std::string& w = temp;
  h5::Handle fcpl = h5::plist_handle(H5Pcreate(H5P_FILE_CREATE), w, "H5Pcreate");
  h5::check(H5Pset_obj_track_times(fcpl, false), w, "H5Pset_obj_track_times");
  h5::Handle file = h5::file_handle(
      H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, fcpl, h5::file_access(H5F_LIBVER_V18, w)), w,
      "create file");
  h5::write_attr(file, "format", kIndexFormat, w);
  h5::write_attr(file, "format_version", kIndexFormatVersion, w);
  h5::write_attr(file, "sweep", options.sweep_name, w);
  h5::write_attr(file, "runs", static_cast<std::int64_t>(runs.size()), w);
  h5::write_attr(file, "description",
                 "ILGM sweep index: run table, the curves of every run copied into stacks [run, "
                 "...] (NaN where missing), external links /runs/<key>; layout in docs/HDF5.md",
                 w);

  // ---- the run table: each column with what it takes from a run
  const hsize_t n = runs.size();
  h5::Handle table = h5::create_group(file, "run_table", w);
  const std::string tw = w + ": /run_table";
  h5::Handle text = h5::string_type(), boolean = h5::bool_type();
  std::vector<std::pair<std::string, int>> states;
  for (int s = 0; s <= static_cast<int>(RunState::kMissing); ++s) {
    states.emplace_back(run_state_name(static_cast<RunState>(s)), s);
  }
  h5::Handle status_type = h5::enum_type(states, tw + "/status");
  std::vector<std::pair<RunDataset, Fill>> columns;
  std::vector<std::string> names;
  const auto add = [&](const std::string& name, hid_t type, hid_t mem_type,
                       std::vector<hsize_t> axes, const std::string& units,
                       const std::string& description, Fill fill) {
    ILGM_DEMAND(std::find(names.begin(), names.end(), name) == names.end(),
                "index: varied key '" + name + "' collides with a run table column");
    columns.emplace_back(
        RunDataset(table, name, type, mem_type, n, axes, units, description, tw + "/" + name),
        std::move(fill));
    names.push_back(name);
  };
  using C = RunDataset;
  add("key", text, text, {}, "", "run key (file stem of runs/<ab>/<key>.h5)",
      [](C& c, const Row& r) { c.put(r.run.key); });
  add("config", text, text, {}, "",
      "configuration hash (16 hex digits); runs of one configuration differ only by replicate",
      [](C& c, const Row& r) { c.put(hex16(r.run.config_hash)); });
  add("replicate", H5T_STD_I64LE, H5T_NATIVE_INT64, {}, "index", "replicate index (seeds axis)",
      [](C& c, const Row& r) { c.put(r.run.replicate); });
  add("seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, {}, "", "the run's random seed",
      [](C& c, const Row& r) { c.put(r.run.seed); });
  add("status", status_type, status_type, {}, "code",
      "state of the run's output when the index was built",
      [](C& c, const Row& r) { c.put(static_cast<std::int8_t>(r.status.state)); });
  add("reason", text, text, {}, "", "why the run is not complete (empty when complete)",
      [](C& c, const Row& r) { c.put(r.status.reason); });
  add("wall_time_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, "s",
      "wall time of the run (NaN unless complete)",
      [](C& c, const Row& r) { c.put(r.status.complete() ? r.wall_time_s : kNaN); });
  add("file", text, text, {}, "",
      "run file relative to the results directory (empty unless complete)",
      [](C& c, const Row& r) { c.put(r.file); });
  for (const auto& k : varied) {
    const KeySpec* spec = find_key(k);
    ILGM_DEMAND(spec != nullptr, "index: varied key '" + k + "' is not a configuration key");
    // By ValueType, which is also the position of the key's type in Value.
    const hid_t types[] = {boolean, H5T_STD_I64LE, H5T_IEEE_F64LE, text, H5T_IEEE_F64LE};
    const hid_t mem_types[] = {boolean, H5T_NATIVE_INT64, H5T_NATIVE_DOUBLE, text,
                               H5T_NATIVE_DOUBLE};
    const auto type = static_cast<std::size_t>(spec->type);
    std::vector<hsize_t> axes;
    if (spec->type == ValueType::RealList) axes.push_back(spec->list_length);
    add(k, types[type], mem_types[type], axes, spec->unit,
        "configuration key " + k + ": " + spec->meaning, [k, type](C& c, const Row& r) {
          const Value value = varied_value(r.run, k);
          ILGM_DEMAND(value.index() == type, "index: key '" + k + "' has a value of another type");
          std::visit([&c](const auto& v) { c.put(v); }, value);
        });
  }
  RunDataset run_coordinate(file, "run", text, text, n, {}, "",
                            "run keys, in manifest order (/run_table)", w + ": /run");
  h5::Handle links = h5::create_group(file, "runs", w);
  h5::write_attr(links, "description", "external links to the complete run files, by key",
                 w + ": /runs");
  const std::vector<StackDef> defs = stack_defs();
  std::vector<RunDataset> stacks;
  for (const auto& def : defs) {
    std::vector<hsize_t> axes(def.scales.size(), 0);  // 0: grows with the runs
    axes.back() = def.columns.size();
    stacks.emplace_back(file, def.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, axes,
                        "see attribute metric_units", def.description, w + ": /" + def.name);
  }

  // ---- one pass over the runs: each is checked, read once, copied and let go
  std::size_t* const counts[] = {&report.complete, &report.incomplete, &report.failed,
                                 &report.corrupt, &report.missing};  // by RunState
  // run_status() reads each run file whole (its SHA-256) and needs no libhdf5, whose lock this
  // thread holds: a second thread checks the next kBatch runs while this one copies, so that
  // the disk and the hashing overlap the copying.
  const auto check = [&runs, &results_dir](std::size_t from) {
    return std::async(std::launch::async, [&runs, &results_dir, from] {
      std::vector<RunStatus> statuses;
      for (std::size_t r = from; r < std::min<std::size_t>(from + kBatch, runs.size()); ++r) {
        statuses.push_back(run_status(results_dir, runs.key(r)));
      }
      return statuses;
    });
  };
  std::future<std::vector<RunStatus>> next = check(0);
  std::vector<RunStatus> checked;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const RunId run = runs.id(r);
    if (r % kBatch == 0) {
      checked = next.get();
      if (r + kBatch < runs.size()) next = check(r + kBatch);
    }
    RunStatus status = std::move(checked[r % kBatch]);
    double wall_time_s = kNaN;
    std::vector<Table> tables;
    // Where the file is (its subfolder, or runs/ in a folder of the flat layout): looked up
    // once, for reading it, the `file` column and the link.
    std::string file;
    if (status.complete()) {
      file = relative_run_file(results_dir, run.key);
      try {
        tables = read_run((fs::path(results_dir) / file).string(), defs, wall_time_s);
      } catch (const RunError& error) {
        status = {RunState::kCorrupt, error.what()};
        file.clear();
      }
    }
    ++*counts[static_cast<std::size_t>(status.state)];
    for (auto& [column, fill] : columns) fill(column, Row{run, status, wall_time_s, file});
    run_coordinate.put(run.key);
    members[r] = {run.config_hash, r};
    if (!status.complete()) continue;
    for (std::size_t s = 0; s < stacks.size(); ++s) {
      if (tables[s].values.empty()) continue;  // no rows (without tests: no conditions)
      stacks[s].write(r, 1, tables[s].extent, tables[s].values.data());
    }
    h5::check(H5Lcreate_external(file.c_str(), "/", links, run.key.c_str(), H5P_DEFAULT,
                                 H5P_DEFAULT),
              w + ": /runs/" + run.key, "create external link");
  }
  h5::write_attr(table, "description", "one row per run of the sweep, in manifest order", tw);
  h5::write_attr(table, "columns", names, tw);
  h5::write_attr(table, "varied_keys", varied, tw);

  // ---- dimension scales: named dimensions and coordinates for netCDF-4 readers (xarray)
  const hid_t run_scale = run_coordinate.finish();
  h5::check(H5DSset_scale(run_scale, "run"), w + ": /run", "H5DSset_scale");
  std::map<std::string, h5::Handle> scales;
  for (const char* d : {"block", "snapshot", "condition"}) {
    scales.emplace(d, h5::create_dimension(file, d, w));
  }
  for (std::size_t s = 0; s < stacks.size(); ++s) {
    const StackDef& def = defs[s];
    const std::string sw = w + ": /" + def.name, last = def.scales.back();
    scales.emplace(last, h5::create_string_coordinate(file, last, column_names(def.columns),
                                                      "names of the columns", w));
    std::vector<std::string> dims{"run"}, units;
    std::vector<hid_t> ids{run_scale};
    for (const auto& scale : def.scales) {
      dims.push_back(scale == last ? scale.substr(scale.rfind('_') + 1) : scale);  // "metric"
      ids.push_back(scales.at(scale));
    }
    for (const auto& c : def.columns) units.emplace_back(c.units);
    const hid_t d = stacks[s].finish();
    h5::write_attr(d, "dims", dims, sw);
    h5::write_attr(d, "metrics", column_names(def.columns), sw);
    h5::write_attr(d, "metric_units", units, sw);
    h5::attach_dimensions(d, ids, sw);
  }
  for (auto& c : columns) h5::attach_dimensions(c.first.finish(), {run_scale}, tw);

  const std::string summary_temp = workspace.file("summary.csv");
  write_summary(summary_temp, runs, members, varied, defs, stacks);
  file.close(w);
  rename_path(temp, report.index_path);
  rename_path(summary_temp, report.summary_path);
  save_verified_digests(results_dir);  // the next status or resume need not hash them again
  return report;
}

}  // namespace ilgm::engine
