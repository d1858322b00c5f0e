// Writing one run file (layout: docs/HDF5.md) and its atomic publication; failure records.
#include "ilgm/store/run_file.hpp"

#include <fcl/config.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <tuple>
#include <type_traits>

#include "chunk_filter.hpp"
#include "h5.hpp"
#include "ilgm/build_info.hpp"
#include "ilgm/core/error.hpp"
#include "run_file_layout.hpp"

namespace ilgm::engine {

namespace fs = std::filesystem;

std::string run_file_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(results_dir) / "runs" / (key + ".h5")).string();
}
std::string run_record_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(results_dir) / "runs" / (key + ".done.json")).string();
}
std::string run_failure_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(results_dir) / "runs" / (key + ".failed.json")).string();
}

std::string run_workspace(const std::string& results_dir) {
  static std::mutex mutex;
  // Destroyed at the process's exit, which removes the directories; those of a killed process
  // are removed by the next process that writes into the folder.
  static std::map<std::string, std::unique_ptr<PrivateDir>> dirs;
  const std::string runs = (fs::path(results_dir) / "runs").string();
  ensure_real_directory(runs);
  std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<PrivateDir>& dir = dirs[runs];
  struct stat st {};
  if (dir && (::lstat(dir->path().c_str(), &st) != 0 || !S_ISDIR(st.st_mode))) dir.reset();
  if (!dir) {
    remove_stale_private_dirs(runs, kClaimLease);
    dir = std::make_unique<PrivateDir>(runs);
  }
  return dir->path();
}

std::string run_temp_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(run_workspace(results_dir)) / (key + ".h5")).string();
}

std::string completion_record_text(const CompletionRecord& r) {
  nlohmann::json j;
  j["format"] = "ilgm-record";
  j["record_version"] = kRecordVersion;
  j["key"] = r.key;
  j["file"] = r.file;
  j["format_version"] = r.format_version;
  j["bytes"] = r.digest.bytes;
  j["sha256"] = r.digest.sha256;
  j["published"] = r.published;
  return j.dump(1) + "\n";
}

namespace {

/// Field `name` of a record as a T, converted as nlohmann's get<T>() does (a boolean is 0 or 1, a
/// fraction is cut off; analysis/ilgm_analysis/integrity.py reads records alike), except that a
/// number outside T is refused: get<T>() would wrap an integer (record_version 4294967297 read
/// as 1) and a fraction outside T is undefined behaviour (UBSan: float-cast-overflow).
template <class T>
T record_number(const nlohmann::json& j, const char* name, const std::string& where) {
  const nlohmann::json& v = j.at(name);
  bool in_range = true;
  if (v.is_number_float()) {
    const double x = std::trunc(v.get<double>());  // NaN and infinities fail both tests
    const double limit = std::ldexp(1.0, std::numeric_limits<T>::digits);  // exact
    in_range = x >= (std::is_signed_v<T> ? -limit : 0.0) && x < limit;
  } else if (v.is_number_unsigned()) {
    in_range = v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
  } else if (v.is_number_integer()) {
    const std::int64_t x = v.get<std::int64_t>();
    in_range = std::is_signed_v<T>
                   ? x >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                         x <= static_cast<std::int64_t>(std::numeric_limits<T>::max())
                   : x >= 0;
  }
  if (!in_range) {
    throw RunError(where + ": incomplete completion record ('" + name +
                   "' out of range: " + v.dump() + ")");
  }
  return v.get<T>();
}

}  // namespace

CompletionRecord parse_completion_record(const std::string& text, const std::string& where) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  try {
    if (!j.is_object() || j.value("format", std::string()) != "ilgm-record") {
      throw RunError(where + ": not an ilgm completion record");
    }
    if (record_number<int>(j, "record_version", where) != kRecordVersion) {
      throw RunError(where + ": completion record version " + j.at("record_version").dump() +
                     " (this ilgm reads " + std::to_string(kRecordVersion) + ")");
    }
    CompletionRecord r;
    r.key = j.at("key").get<std::string>();
    r.file = j.at("file").get<std::string>();
    r.format_version = record_number<std::int64_t>(j, "format_version", where);
    r.digest.bytes = record_number<std::uint64_t>(j, "bytes", where);
    r.digest.sha256 = j.at("sha256").get<std::string>();
    r.published = j.value("published", std::string());
    if (r.digest.sha256.size() != 64) throw RunError(where + ": malformed sha256");
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw RunError(where + ": incomplete completion record (" + e.what() + ")");
  }
}

const std::vector<ColumnInfo>& curve_columns() {
  static const std::vector<ColumnInfo> columns{
      {"block", "index", "0-based index of the block of curve_block attempts", true},
      {"first_attempt", "index", "0-based index of the block's first attempt", true},
      {"attempts", "count", "attempts in the block (the last block may be shorter)", true},
      {"successes", "count", "successful grasps (stable, E < costThreshold) in the block", true},
      {"success_rate", "1", "babbling success rate: successes / attempts", false},
      {"mean_reward", "1", "mean reward rs over the block's attempts (MODEL.md 4.10)", false},
      {"mean_E", "1",
       "mean stability cost E over the attempts where E was computed (NaN if none; MODEL.md 4.9)",
       false},
      {"reach1_failures", "count", "attempts whose reach 1 to the via point failed", true},
      {"no_contact", "count", "approaches that touched nothing", true},
      {"hand_in_object", "count",
       "attempts that failed because the hand was inside the object at the via point", true},
      {"grasp_power", "count", "successful power grasps (palm plus >= 3 fingers; MODEL.md 6)",
       true},
      {"grasp_precision", "count",
       "successful precision grasps (thumb and index/middle distal pads, no palm)", true},
      {"grasp_side", "count", "successful side grasps (thumb against the radial index side)", true},
      {"grasp_other", "count", "successful grasps of no other type", true},
  };
  return columns;
}

const std::vector<ColumnInfo>& test_columns() {
  static const std::vector<ColumnInfo> columns{
      {"attempt", "index", "attempts of learning done when the tested weights were taken", true},
      {"trials", "count", "test-mode attempts (alpha = 0, learning off)", true},
      {"successes", "count", "successful test attempts", true},
      {"success_rate", "1", "test success rate: successes / trials", false},
      {"mean_E", "1", "mean stability cost E over test attempts where E was computed (NaN if none)",
       false},
      {"grasp_power", "count", "successful power grasps in the test", true},
      {"grasp_precision", "count", "successful precision grasps in the test", true},
      {"grasp_side", "count", "successful side grasps in the test", true},
      {"grasp_other", "count", "successful grasps of no other type in the test", true},
      {"offgrid_trials", "count",
       "test-mode attempts on the off-grid conditions (test_conditions offgrid or both; else 0)",
       true},
      {"offgrid_successes", "count", "successful test attempts on the off-grid conditions", true},
      {"offgrid_success_rate", "1",
       "test success rate on the off-grid conditions (NaN when they are not evaluated)", false},
  };
  return columns;
}

const std::vector<ColumnInfo>& condition_columns() {
  static const std::vector<ColumnInfo> columns{
      {"on_grid", "1", "1: a training condition (a grid node); 0: off-grid, never trained", true},
      {"object_tilt", "rad", "object tilt about the forward axis x", false},
      {"object_azimuth", "rad", "object centre azimuth from the shoulder", false},
      {"object_elevation", "rad", "object centre elevation from the shoulder", false},
      {"object_distance", "mu", "object centre distance from the shoulder", false},
      {"grid_0", "1",
       "fractional position on the condition grid along its first dimension (tilt, or "
       "azimuth): 0 at the first unit, 1 at the next",
       false},
      {"grid_1", "1", "fractional grid position along the second dimension (elevation)", false},
      {"grid_2", "1", "fractional grid position along the third dimension (distance)", false},
  };
  return columns;
}

const std::vector<ColumnInfo>& condition_test_columns() {
  static const std::vector<ColumnInfo> columns = [] {
    std::vector<ColumnInfo> c{
        {"trials", "count", "test-mode attempts on this condition", true},
        {"successes", "count", "successful test attempts on this condition", true},
        {"success_rate", "1", "successes / trials (NaN without trials)", false},
        {"mean_E", "1", "mean E over this condition's trials where E was computed (NaN if none)",
         false},
    };
    // One count per failure outcome, in sim::Outcome order ("outcome_" + outcome_name()).
    static_assert(sim::kNumOutcomes == 7, "one column per failure outcome");
    const std::vector<ColumnInfo> outcomes{
        {"outcome_reach1_failed", "count", "trials whose reach 1 to the via point failed", true},
        {"outcome_no_contact", "count", "trials whose approach touched nothing", true},
        {"outcome_too_few_contacts", "count", "trials with fewer than 2 contacts", true},
        {"outcome_object_behind_palm", "count", "trials with the object behind the palm", true},
        {"outcome_unstable", "count", "trials whose grasp had E >= costThreshold", true},
        {"outcome_hand_in_object", "count", "trials with the hand inside the object", true},
    };
    c.insert(c.end(), outcomes.begin(), outcomes.end());
    const std::vector<ColumnInfo> rest{
        {"grasp_power", "count", "successful power grasps on this condition", true},
        {"grasp_precision", "count", "successful precision grasps on this condition", true},
        {"grasp_side", "count", "successful side grasps on this condition", true},
        {"grasp_other", "count", "successful grasps of no other type on this condition", true},
        {"H_mode_azimuth", "rad", "azimuth of the most probable H unit (alpha = 0)", false},
        {"H_mode_elevation", "rad", "elevation of the most probable H unit", false},
        {"H_mode_radius", "mu", "via-point radius of the most probable H unit", false},
        {"H_mode_p", "1", "probability of the most probable H unit", false},
        {"H_mean_azimuth", "rad", "mean azimuth under p_H", false},
        {"H_mean_elevation", "rad", "mean elevation under p_H", false},
        {"H_mean_radius", "mu", "mean via-point radius under p_H", false},
        {"V_mode", "1", "v of the most probable V unit", false},
        {"V_mode_p", "1", "probability of the most probable V unit", false},
        {"V_mean", "1", "mean v under p_V", false},
        {"R_mode_bank", "rad",
         "wrist bank of the most probable R unit, given the H and V modes (NaN without R)", false},
        {"R_mode_pitch", "rad", "wrist pitch of the most probable R unit", false},
        {"R_mode_heading", "rad", "wrist heading of the most probable R unit", false},
        {"R_mode_p", "1", "probability of the most probable R unit", false},
        {"R_mean_bank", "rad", "mean wrist bank under p_R given the H and V modes", false},
        {"R_mean_pitch", "rad", "mean wrist pitch under p_R given the H and V modes", false},
        {"R_mean_heading", "rad", "mean wrist heading under p_R given the H and V modes", false},
    };
    c.insert(c.end(), rest.begin(), rest.end());
    return c;
  }();
  return columns;
}

std::vector<double> condition_row(const learn::ConditionResult& r) {
  return {r.on_grid ? 1.0 : 0.0,       r.placement.tilt_rad,    r.placement.azimuth_rad,
          r.placement.elevation_rad,  r.placement.distance_mu, r.grid_position[0],
          r.grid_position[1],         r.grid_position[2]};
}

std::vector<double> condition_test_row(const learn::ConditionResult& r) {
  using F = double;
  std::vector<double> row{F(r.trials), F(r.successes), r.success_rate, r.mean_E};
  for (int o = 1; o < sim::kNumOutcomes; ++o) row.push_back(F(r.outcomes[o]));
  for (const auto g : r.grasp_counts) row.push_back(F(g));
  const learn::LearnedModes& m = r.modes;
  const std::vector<double> modes{m.h_mode.azimuth_rad, m.h_mode.elevation_rad, m.h_mode.radius_mu,
                                  m.h_mode_p,           m.h_mean.azimuth_rad,   m.h_mean.elevation_rad,
                                  m.h_mean.radius_mu,   m.v_mode,               m.v_mode_p,
                                  m.v_mean,             m.r_mode.bank_rad,      m.r_mode.pitch_rad,
                                  m.r_mode.heading_rad, m.r_mode_p,             m.r_mean.bank_rad,
                                  m.r_mean.pitch_rad,   m.r_mean.heading_rad};
  row.insert(row.end(), modes.begin(), modes.end());
  return row;
}

const std::vector<ColumnInfo>& posture_columns() {
  static const std::vector<ColumnInfo> columns = [] {
    std::vector<ColumnInfo> c{
        {"attempt", "index", "attempt that ended in this posture", true},
        {"condition", "index", "A unit of the input condition (MODEL.md 5.1)", true},
        {"object_tilt", "rad", "object tilt about the forward axis x", false},
        {"object_azimuth", "rad", "object centre azimuth from the shoulder", false},
        {"object_elevation", "rad", "object centre elevation from the shoulder", false},
        {"object_distance", "mu", "object centre distance from the shoulder", false},
        {"E", "1", "stability cost E of the grasp (MODEL.md 4.9)", false},
        {"grasp_type", "code", "grasp type (MODEL.md 6); codes in the attribute grasp_type_codes",
         true},
    };
    for (const auto& joint : joint_names()) {
      c.push_back({joint.c_str(), "rad", "final joint angle (MODEL.md 2)", false});
    }
    return c;
  }();
  return columns;
}

const std::vector<std::string>& joint_names() {
  // One name per sim::Joint, in enum order.
  static const char* const names[] = {
      "shoulder_flex", "shoulder_abd", "shoulder_rot",   "elbow",         "wrist_pitch",
      "wrist_heading", "wrist_bank",   "thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp",
      "index_mcp",     "index_distal", "middle_mcp",     "middle_distal", "ring_mcp",
      "ring_distal",   "little_mcp",   "little_distal"};
  static_assert(std::size(names) == sim::kNumJoints, "one name per joint");
  static const std::vector<std::string> list(std::begin(names), std::end(names));
  return list;
}

std::string iso8601_utc(std::chrono::system_clock::time_point time) {
  using namespace std::chrono;
  const auto ms = duration_cast<milliseconds>(time.time_since_epoch()).count();
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000 - (ms % 1000 < 0 ? 1 : 0));
  const long millis = static_cast<long>(((ms % 1000) + 1000) % 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[40];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  char out[48];
  std::snprintf(out, sizeof out, "%.*s.%03ldZ", static_cast<int>(n), text, millis);
  return out;
}

namespace {

/// The property lists every run file uses, made once per process: made and closed per file
/// and per dataset they would cost the writer about 5 % more instructions per short run's file
/// (counted with bench/engine/writer_instructions.sh). Used under h5::enter() only.
struct WriterPlists {
  h5::Handle file_access;     ///< HDF5 1.8 format and later; strong close
  h5::Handle file_create;     ///< no object times; small chunk B-tree nodes
  h5::Handle no_chunk_cache;  ///< dataset access without a chunk cache (AppendColumn)
};

const WriterPlists& writer_plists(const std::string& where) {
  static const WriterPlists plists = [&] {
    WriterPlists p;
    p.file_access = h5::file_access(H5F_LIBVER_V18, where);
    p.file_create = h5::plist_handle(H5Pcreate(H5P_FILE_CREATE), where, "H5Pcreate(file create)");
    h5::check(H5Pset_obj_track_times(p.file_create, false), where, "H5Pset_obj_track_times");
    // Small chunk B-tree nodes: most datasets have a handful of chunks (86 KB instead of 175
    // KB for a small run with every table).
    h5::check(H5Pset_istore_k(p.file_create, 4), where, "H5Pset_istore_k");
    p.no_chunk_cache =
        h5::plist_handle(H5Pcreate(H5P_DATASET_ACCESS), where, "H5Pcreate(dataset access)");
    h5::check(H5Pset_chunk_cache(p.no_chunk_cache, 0, 0, H5D_CHUNK_CACHE_W0_DEFAULT), where,
              "H5Pset_chunk_cache");
    return p;
  }();
  return plists;
}

/// An extendible dataset with rows of a fixed shape, appended one row at a time through a
/// buffer of one chunk (the memory a table uses is bounded by its chunk size).
class AppendColumn {
 public:
  /// Opens the column instead of creating it (a run file written from its skeleton).
  struct OpenExisting {};
  /// The filters of a compressed column (`compression` > 0). Shuffle groups the bytes of a
  /// table's numbers by significance, which deflate then finds; a column of weight snapshots
  /// instead repeats most of the previous snapshot's bytes (few weights change between two
  /// snapshots of a short run), which deflate finds only unshuffled.
  enum class Filter { kShuffleDeflate, kDeflate };

  AppendColumn(hid_t group, const std::string& where, const layout::ColumnDef& def, int compression,
               hsize_t chunk_rows, Filter filter = Filter::kShuffleDeflate)
      : where_(where + "/" + def.name), floating_(def.floating) {
    using h5::check;
    std::vector<hsize_t> dims{0};
    dims.insert(dims.end(), def.row_shape.begin(), def.row_shape.end());
    std::vector<hsize_t> chunk = dims;
    chunk[0] = chunk_rows;
    h5::Handle space = h5::simple_space(dims, where_, /*extendible=*/true);
    h5::Handle dcpl = h5::plist_handle(H5Pcreate(H5P_DATASET_CREATE), where_, "H5Pcreate");
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), where_, "H5Pset_chunk");
    if (compression > 0) {
      if (filter == Filter::kShuffleDeflate) check(H5Pset_shuffle(dcpl), where_, "H5Pset_shuffle");
      check(H5Pset_deflate(dcpl, static_cast<unsigned>(compression)), where_, "H5Pset_deflate");
    }
    check(H5Pset_obj_track_times(dcpl, false), where_, "H5Pset_obj_track_times");
    // No chunk cache: rows are buffered here and written a whole chunk at a time, never read
    // back. libhdf5's default cache (1 MB per dataset) keeps written chunks in memory until the
    // file closes, so a long run's per-attempt table would grow the writer by up to 1 MB per
    // column; without it the sweep's memory stays flat in the runs' length (bench/README.md,
    // "engine: sweeps", peak RSS).
    dataset_ =
        h5::dataset_handle(H5Dcreate2(group, def.name.c_str(), def.file_type, space, H5P_DEFAULT,
                                      dcpl, writer_plists(where_).no_chunk_cache),
                           where_, "create dataset");
    h5::write_attr(dataset_, "description", def.description, where_);
    h5::write_attr(dataset_, "units", def.units, where_);
    if (!def.codes.empty()) h5::write_attr(dataset_, "codes", def.codes, where_);
    init(def, compression, chunk_rows, filter);
  }

  /// The column `def` as the constructor above created it, with the same `compression` and
  /// `chunk_rows` and the default filter, and still empty. Only a skeleton's columns are opened
  /// (tables); weight columns, the only kDeflate ones, are created at the first snapshot.
  AppendColumn(hid_t group, const std::string& where, const layout::ColumnDef& def, int compression,
               hsize_t chunk_rows, OpenExisting)
      : where_(where + "/" + def.name), floating_(def.floating) {
    dataset_ = h5::dataset_handle(
        H5Dopen2(group, def.name.c_str(), writer_plists(where_).no_chunk_cache), where_, "open");
    init(def, compression, chunk_rows, Filter::kShuffleDeflate);
  }

  hid_t dataset() const { return dataset_; }
  hsize_t rows() const { return written_ + buffered_; }

  /// Appends one row of `bytes` bytes (must equal the row size) of elements of kind `floating`.
  void append(const void* row, std::size_t bytes, bool floating) {
    ILGM_DEMAND(bytes == row_bytes_ && floating == floating_,
                where_ + ": row of the wrong type or size");
    if (capacity_ == 1) {  // whole-matrix rows: write straight from the caller's memory
      write_rows(row, 1);
      return;
    }
    // The chunk buffer is made at the first row: the attempt table's columns take whole
    // chunks encoded elsewhere (write_chunk) and never need one.
    if (buffer_.empty()) buffer_.resize(static_cast<std::size_t>(capacity_) * row_bytes_);
    std::memcpy(buffer_.data() + static_cast<std::size_t>(buffered_) * row_bytes_, row, bytes);
    if (++buffered_ == capacity_) flush();
  }

  /// Stores `rows` rows encoded elsewhere as this column's next chunk (AttemptChunkEncoder):
  /// only after whole chunks, of this column's element size and deflate level.
  void write_chunk(const AttemptChunk::Column& chunk, hsize_t rows, int compression) {
    using h5::check;
    ILGM_DEMAND(direct_ && buffered_ == 0 && written_ % capacity_ == 0 && rows > 0 &&
                    rows <= capacity_ && chunk.element_bytes == element_bytes_ &&
                    compression == deflate_level_ && !chunk.bytes.empty(),
                where_ + ": an encoded chunk that does not fit the dataset");
    std::vector<hsize_t> dims{written_ + rows};
    dims.insert(dims.end(), row_shape_.begin(), row_shape_.end());
    check(H5Dset_extent(dataset_, dims.data()), where_, "extend");
    std::vector<hsize_t> offset(dims.size(), 0);
    offset[0] = written_;
    check(H5Dwrite_chunk(dataset_, H5P_DEFAULT, chunk.filter_mask, offset.data(),
                         chunk.bytes.size(), chunk.bytes.data()),
          where_, "write chunk");
    written_ += rows;
  }

  void flush() {
    if (buffered_ == 0) return;
    write_rows(buffer_.data(), buffered_);
    buffered_ = 0;
  }

  void close() {
    flush();
    dataset_.close(where_);
  }

 private:
  void write_rows(const void* data, hsize_t count) {
    using h5::check;
    std::vector<hsize_t> dims{written_ + count};
    dims.insert(dims.end(), row_shape_.begin(), row_shape_.end());
    check(H5Dset_extent(dataset_, dims.data()), where_, "extend");
    if (direct_) {
      // A whole chunk (rows are written a chunk at a time, so `written_` is a chunk's first
      // row); the rows past `count` of a run's last chunk are zeros, as libhdf5 fills them.
      const std::size_t chunk_bytes = static_cast<std::size_t>(capacity_) * row_bytes_;
      const auto* bytes = static_cast<const unsigned char*>(data);
      if (count < capacity_) {
        std::memset(buffer_.data() + static_cast<std::size_t>(count) * row_bytes_, 0,
                    chunk_bytes - static_cast<std::size_t>(count) * row_bytes_);
      }
      // Filtered here, with the thread's deflate compressor for every chunk (libhdf5's deflate
      // filter makes and clears a zlib stream, ~256 KB, per chunk), in libhdf5's pipeline's
      // format (chunk_filter.hpp).
      const StoredChunk stored = encode_chunk(bytes, chunk_bytes, element_bytes_, shuffle_,
                                              deflate_level_, shuffled_, where_);
      std::vector<hsize_t> offset(dims.size(), 0);
      offset[0] = written_;
      check(H5Dwrite_chunk(dataset_, H5P_DEFAULT, stored.filter_mask, offset.data(), stored.size,
                           stored.data),
            where_, "write chunk");
      written_ += count;
      return;
    }
    h5::Handle file_space = h5::space_handle(H5Dget_space(dataset_), where_, "H5Dget_space");
    std::vector<hsize_t> start(dims.size(), 0), counts = dims;
    start[0] = written_;
    counts[0] = count;
    check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, counts.data(),
                              nullptr),
          where_, "select rows");
    h5::Handle mem_space = h5::simple_space(counts, where_);
    check(H5Dwrite(dataset_, mem_type_, mem_space, file_space, H5P_DEFAULT, data), where_,
          "write rows");
    written_ += count;
  }

  void init(const layout::ColumnDef& def, int compression, hsize_t chunk_rows, Filter filter) {
    mem_type_ = h5::type_handle(H5Tcopy(def.mem_type), where_, "H5Tcopy");
    row_shape_ = def.row_shape;
    std::size_t elements = 1;
    for (hsize_t d : row_shape_) elements *= static_cast<std::size_t>(d);
    row_bytes_ = elements * H5Tget_size(mem_type_);
    ILGM_DEMAND(row_bytes_ > 0, where_ + ": empty row shape");
    capacity_ = chunk_rows;
    // Chunks whose memory layout is the file's (native = little-endian IEEE here) go to disk
    // whole with H5Dwrite_chunk, filtered here: no chunk buffer, fill, conversion or deflate
    // state per chunk in libhdf5 (each H5Dwrite of a weight matrix clears three chunk-sized
    // buffers).
    element_bytes_ = H5Tget_size(mem_type_);
    direct_ = H5Tequal(mem_type_, def.file_type) > 0;
    deflate_level_ = direct_ ? compression : 0;
    // the dataset's pipeline has shuffle (encode_chunk does not shuffle one-byte elements, as
    // libhdf5 does not, but marks the filter skipped with deflate in a chunk stored as it is)
    shuffle_ = deflate_level_ > 0 && filter == Filter::kShuffleDeflate;
  }

  std::string where_;
  bool floating_;
  h5::Handle dataset_;
  h5::Handle mem_type_;
  std::vector<hsize_t> row_shape_;
  std::size_t row_bytes_ = 0;
  hsize_t capacity_ = 1;
  std::vector<unsigned char> buffer_;
  hsize_t buffered_ = 0;
  hsize_t written_ = 0;
  bool direct_ = false;
  std::size_t element_bytes_ = 0;
  int deflate_level_ = 0;                  ///< > 0: chunks deflated here (direct_ only)
  bool shuffle_ = false;                   ///< the pipeline is [shuffle, deflate]
  std::vector<unsigned char> shuffled_;    ///< the shuffled chunk
};

/// Columns of one group that grow together, one value per column per row.
class Table {
 public:
  Table() = default;
  template <class... Open>
  Table(hid_t group, const std::string& where, const std::vector<layout::ColumnDef>& defs,
        int compression, hsize_t chunk_rows, Open... open) {
    columns_.reserve(defs.size());
    for (const auto& def : defs) {
      columns_.emplace_back(group, where, def, compression, chunk_rows, open...);
    }
  }

  /// Stores one chunk of every column, encoded elsewhere (AttemptChunkEncoder).
  void write_chunk(const AttemptChunk& chunk) {
    ILGM_DEMAND(chunk.columns.size() == columns_.size(), "table chunk with the wrong column count");
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      columns_[i].write_chunk(chunk.columns[i], static_cast<hsize_t>(chunk.rows),
                              chunk.compression);
    }
  }
  AppendColumn& column(std::size_t i) { return columns_.at(i); }

  void close() {
    for (auto& c : columns_) c.close();
  }

 private:
  std::vector<AppendColumn> columns_;
};

std::int8_t code(sim::GraspType type) { return static_cast<std::int8_t>(type); }

/// The dataset of a small table: float64 rows of one value per column.
layout::ColumnDef metric_table(const char* name, const std::vector<ColumnInfo>& columns,
                               const std::string& description) {
  layout::ColumnDef def;
  def.name = name;
  def.file_type = H5T_IEEE_F64LE;
  def.mem_type = H5T_NATIVE_DOUBLE;
  def.floating = true;
  def.units = "per column: metric_units";
  def.description = description + "; columns in the attribute metrics";
  def.row_shape = {static_cast<hsize_t>(columns.size())};
  return def;
}

/// The attributes that name a small table's columns: metrics, metric_units,
/// metric_descriptions (one entry per column, in column order).
void name_metrics(hid_t dataset, const std::vector<ColumnInfo>& columns, const std::string& where) {
  std::vector<std::string> names, units, descriptions;
  for (const auto& c : columns) {
    names.emplace_back(c.name);
    units.emplace_back(c.units);
    descriptions.emplace_back(c.description);
  }
  h5::write_attr(dataset, "metrics", names, where);
  h5::write_attr(dataset, "metric_units", units, where);
  h5::write_attr(dataset, "metric_descriptions", descriptions, where);
}

template <std::size_t N>
void append_row(AppendColumn& table, const std::array<double, N>& row,
                const std::vector<ColumnInfo>& columns) {
  ILGM_DEMAND(N == columns.size(), "table row with the wrong column count");
  table.append(row.data(), sizeof row, true);
}

// Chunk sizes in rows (each dataset buffers at most one chunk). Curves have tens to
// hundreds of rows; the attempt table one row per attempt (at most 4096 rows of ~46 bytes:
// 184 KiB of buffer, in its AttemptChunkEncoder); postures a few per run; weight snapshots
// several matrices per chunk (below).
constexpr hsize_t kCurveChunkRows = 64;
constexpr hsize_t kPostureChunkRows = 16;

/// attempt_chunk_rows (ilgm/store/attempt_chunks.hpp) as HDF5 counts rows.
hsize_t table_chunk_rows(const Config& config) {
  return static_cast<hsize_t>(attempt_chunk_rows(config));
}

/// Weight snapshots per chunk: the run's snapshots in as few chunks of at most
/// kWeightChunkBytes as possible, split evenly (so the last chunk is nearly full too); at least
/// one. The writer buffers one chunk per matrix, so that is also its memory per matrix. A chunk
/// per snapshot would cost a write system call per matrix and snapshot, about a fifth of what a
/// short run's file costs the writer.
constexpr std::size_t kWeightChunkBytes = 64 * 1024;
hsize_t snapshots_per_chunk(const Config& config, const std::vector<hsize_t>& matrix_shape) {
  std::size_t bytes = sizeof(double);
  for (const hsize_t d : matrix_shape) bytes *= static_cast<std::size_t>(d);
  const auto fit = static_cast<std::int64_t>(std::max<std::size_t>(1, kWeightChunkBytes / bytes));
  const std::int64_t snapshots = std::max<std::int64_t>(1, snapshot_count(config));
  const std::int64_t chunks = (snapshots + fit - 1) / fit;
  return static_cast<hsize_t>((snapshots + chunks - 1) / chunks);
}

}  // namespace

// ---- the configuration's attributes -------------------------------------------------------

namespace {

/// Writes `value` as the typed attribute `key.name` of `group` (replacing one of that name).
void write_config_attr(hid_t group, const KeySpec& key, const Value& value, const std::string& w) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          h5::write_attr_bool(group, key.name, v, w);
        } else {
          h5::write_attr(group, key.name, v, w);
        }
      },
      value);
}

/// A group whose attributes are all kept in its object header (compact storage), not in the
/// dense storage (a fractal heap and a B-tree) libhdf5 chooses beyond 8 attributes: the
/// configuration's attributes that a run rewrites in its copy of the skeleton are rewritten in
/// place there (and libhdf5 copies such a group about twice as fast).
h5::Handle compact_group(hid_t file, const char* name, unsigned attributes, const std::string& w) {
  h5::Handle gcpl = h5::plist_handle(H5Pcreate(H5P_GROUP_CREATE), w, "H5Pcreate");
  h5::check(H5Pset_obj_track_times(gcpl, false), w, "H5Pset_obj_track_times");
  h5::check(H5Pset_attr_phase_change(gcpl, attributes, 0), w, "H5Pset_attr_phase_change");
  return h5::group_handle(H5Gcreate2(file, name, H5P_DEFAULT, gcpl, H5P_DEFAULT), w, "create");
}

/// The provenance that is the same for every run of this process (build, libraries, host).
void write_static_provenance(hid_t group, const std::string& w) {
  h5::write_attr(group, "description",
                 "how and where this file was made; the only content allowed to differ between "
                 "identical runs",
                 w);
  h5::write_attr(group, "engine_version", build_info::kVersion, w);
  h5::write_attr(group, "git_commit", build_info::kGitCommit, w);
  h5::write_attr_int8(group, "git_dirty", static_cast<std::int8_t>(build_info::kGitDirty), w);
  h5::write_attr(group, "compiler", build_info::kCompiler, w);
  h5::write_attr(group, "build_type", build_info::kBuildType, w);
  h5::write_attr(group, "cxx_flags", build_info::kCxxFlags, w);
  h5::write_attr(group, "sanitize", build_info::kSanitize, w);
  h5::write_attr(group, "eigen_version",
                 std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                     "." + std::to_string(EIGEN_MINOR_VERSION),
                 w);
  h5::write_attr(group, "fcl_version", FCL_VERSION, w);
  unsigned major = 0, minor = 0, release = 0;
  h5::check(H5get_libversion(&major, &minor, &release), w, "H5get_libversion");
  h5::write_attr(
      group, "hdf5_version",
      std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release), w);
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  h5::write_attr(group, "host", std::string(host), w);
}

/// `/provenance` with the attributes that are the same for every run of this process; the
/// run's times are added when it finishes. Used under h5::enter() only.
void write_provenance_group(hid_t file, const std::string& where) {
  const std::string w = where + ": /provenance";
  h5::Handle group = compact_group(file, "provenance", 32, w);
  write_static_provenance(group, w);
}

/// `/config`: one typed attribute per configuration key, in compact storage.
void write_config_group(hid_t file, const Config& config, const std::string& where) {
  const std::string w = where + ": /config";
  const auto& keys = config_keys();
  h5::Handle group = compact_group(file, "config", static_cast<unsigned>(keys.size()) + 8, w);
  h5::write_attr(group, "description",
                 "the resolved configuration, one typed attribute per key (units: `ilgm "
                 "presets`)",
                 w);
  for (const auto& key : keys) write_config_attr(group, key, key.get(config), w);
}

}  // namespace

// ---- the writer ------------------------------------------------------------------------------

struct RunFileWriter::Impl {
  enum class State { kOpen, kFinished, kClosed };

  std::string final_path, temp_path, record_path, failure_path, runs_dir, sweep_name;
  RunSpec spec;
  OutputSettings output;
  State state = State::kOpen;

  h5::Handle file;
  h5::Handle weights_group, attempts_group;
  std::optional<AppendColumn> curve, test, postures;  // float64 [row, metric] each
  /// `/test_conditions` [snapshot, condition, metric]; made with `/conditions` at the first test
  /// point, which gives the number of conditions.
  std::optional<AppendColumn> test_conditions;
  std::vector<double> condition_rows;  ///< one snapshot's /test_conditions, row-major
  hsize_t conditions_evaluated = 0;    ///< rows of /conditions (0: not written yet)
  Table attempts;
  std::optional<AttemptChunkEncoder> attempt_rows;  ///< rows given one by one (on_attempt)
  bool record_attempts = false;

  struct Weight {
    const char* name = nullptr;
    Eigen::MatrixXd learn::WeightSnapshot::*matrix = nullptr;
    const char* post_layer = nullptr;
    const char* pre_layer = nullptr;
    std::optional<AppendColumn> column;
    bool present = false;
    Eigen::Index rows = 0, cols = 0;
  };
  std::vector<Weight> weights;
  std::optional<AppendColumn> weight_attempt;
  bool weights_shaped = false;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major;

  std::int64_t next_block = 0;

  void create();
  /// The run's identity; with `placeholders`, an empty key and zero seed and replicate (a
  /// skeleton's, rewritten by patch_skeleton(), so that no file holds another run's key or seed,
  /// even in its free space).
  void write_identity(hid_t root, bool placeholders);
  void write_config();
  /// Creates (`existing` false: into a skeleton) or opens (true: in a file written from one)
  /// every object whose shape the run's settings fix, keeping their handles.
  void define_objects(bool existing);
  /// Gives the file opened from a skeleton this run's identity and configuration: the skeleton
  /// was made for `skeleton_sweep` and `skeleton_json`, and the config keys `differ` (indices
  /// into config_keys() and `values`, this run's value of each key) have other values here.
  void patch_skeleton(const std::string& skeleton_sweep, const std::string& skeleton_json,
                      const std::vector<std::size_t>& differ, const std::vector<Value>& values);
  void close_all();

  /// Dimension scales (docs/HDF5.md, "Dimensions"), opened at their first use in this file:
  /// `path` is "block" for the root's, "weights/snapshot" for a group's.
  std::map<std::string, h5::Handle> scales;
  hid_t scale(const std::string& path) {
    auto it = scales.find(path);
    if (it == scales.end()) it = scales.emplace(path, h5::open_dataset(file, path, temp_path)).first;
    return it->second;
  }
  /// Attaches the scales `dims` (paths as for scale()) to the axes of `dataset`.
  void label(hid_t dataset, const std::vector<std::string>& dims, const std::string& where) {
    std::vector<hid_t> ids;
    for (const auto& d : dims) ids.push_back(scale(d));
    h5::attach_dimensions(dataset, ids, where);
  }
  /// Creates the skeleton's dimensions and labels the tables it holds.
  void define_dimensions();
};

namespace {

/// What the skeleton of a run file depends on besides values that are rewritten per run.
struct SkeletonKey {
  bool write_weights = false;
  bool record_attempts = false;
  int compression = 0;
  hsize_t attempt_chunk_rows = 0;
  bool operator==(const SkeletonKey& o) const {
    return write_weights == o.write_weights && record_attempts == o.record_attempts &&
           compression == o.compression && attempt_chunk_rows == o.attempt_chunk_rows;
  }
};

/// The bytes of a complete, empty run file (every group, table and attribute but the weight
/// matrices, whose shapes the first snapshot gives), made object by object as one run's file
/// and read back; each following run's file starts as one write of them, and its identity,
/// configuration and per-configuration attributes are then rewritten in place. Creating a
/// file's groups, tables and attributes one by one would take the writer about 70 % more
/// instructions per short run's file (counted with bench/engine/writer_instructions.sh); a
/// reader sees the same datasets and attributes either way. Used under h5::enter() only.
struct RunSkeleton {
  SkeletonKey key;
  std::vector<Value> values;  ///< the image's configuration, one value per config_keys() entry
  std::string config_json;    ///< the image's config_json and sweep name (a vlen string
  std::string sweep;          ///< rewritten takes new space in the file: only when they differ)
  std::string image;          ///< empty: none built (or the last build failed)
};

RunSkeleton& run_skeleton() {
  static RunSkeleton instance;
  return instance;
}

/// A sweep varies a few keys; a configuration further than this from the skeleton's gets a
/// skeleton of its own.
constexpr std::size_t kMaxRewrittenKeys = 8;

}  // namespace

void RunFileWriter::Impl::write_identity(hid_t root, bool placeholders) {
  const std::string& w = temp_path;
  const std::string none;
  h5::write_attr(root, "format", kRunFormat, w);
  h5::write_attr(root, "format_version", kRunFormatVersion, w);
  h5::write_attr(root, "key", placeholders ? none : spec.key, w);
  h5::write_attr(root, "sweep", sweep_name, w);
  h5::write_attr(root, "seed", placeholders ? std::uint64_t{0} : spec.seed, w);
  h5::write_attr(root, "replicate", placeholders ? std::int64_t{0} : spec.replicate, w);
  h5::write_attr(root, "config_hash", spec.config_hash, w);
  h5::write_attr(root, "description",
                 "ILGM run: one learner (one resolved configuration, one replicate); layout in "
                 "docs/HDF5.md",
                 w);
  h5::write_attr_int8(root, "complete", 0, w);  // set to 1 by finish(), the last write
}

void RunFileWriter::Impl::write_config() {
  const std::string w = temp_path + ": /config";
  h5::write_string_dataset(file, "config_json", spec.config_json, temp_path);
  {
    h5::Handle dset = h5::open_dataset(file, "config_json", temp_path);
    h5::write_attr(dset, "description",
                   "canonical JSON of the resolved configuration (every key, sorted); "
                   "config_hash is the hash of its science keys, run options left out",
                   w);
    h5::write_attr(dset, "units", "", w);
  }
  write_config_group(file, spec.config, temp_path);
}

void RunFileWriter::Impl::create() {
  const std::string& w = temp_path;
  const WriterPlists& plists = writer_plists(w);
  const bool table = spec.config.record_attempts;
  const SkeletonKey key{output.write_weights, table, table ? output.compression : 0,
                        table ? table_chunk_rows(spec.config) : 0};
  RunSkeleton& skeleton = run_skeleton();
  const bool same_kind = !skeleton.image.empty() && skeleton.key == key;
  // The replicates of a configuration share its canonical JSON: the same JSON, the same values.
  const bool same_config = same_kind && spec.config_json == skeleton.config_json;
  const auto& keys = config_keys();
  std::vector<Value> values;  // each key's value, read once (not needed for a replicate)
  std::vector<std::size_t> differ;
  if (!same_config) {
    values.reserve(keys.size());
    for (const auto& k : keys) values.push_back(k.get(spec.config));
    if (same_kind) {
      for (std::size_t i = 0; i < keys.size(); ++i) {
        if (values[i] != skeleton.values[i]) differ.push_back(i);
      }
    }
  }
  const bool build = !same_kind || differ.size() > kMaxRewrittenKeys;
  if (build) {
    // The skeleton, made object by object as this run's file (with placeholders for its
    // identity), closed, read back (from the page cache) and opened again.
    skeleton.image.clear();  // a throw below leaves no skeleton (the next run builds one)
    file = h5::file_handle(
        H5Fcreate(temp_path.c_str(), H5F_ACC_TRUNC, plists.file_create, plists.file_access), w,
        "create file");
    {
      h5::Handle root = h5::open_group(file, "/", w);
      write_identity(root, true);
    }
    write_config();
    write_provenance_group(file, w);
    define_objects(false);
    close_all();
    file.close(w);
    std::ifstream in(temp_path, std::ios::binary);
    std::string image((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::error_code ec;
    const auto size = fs::file_size(temp_path, ec);
    if (!in.is_open() || ec || image.empty() || image.size() != size) {
      throw RunError(temp_path + ": cannot read the new file back" +
                     (ec ? ": " + ec.message() : std::string()));
    }
    skeleton.key = key;
    skeleton.values = values;
    skeleton.config_json = spec.config_json;
    skeleton.sweep = sweep_name;
    skeleton.image = std::move(image);
    differ.clear();  // the skeleton holds this run's configuration
  } else {
    ilgm::write_new_file(temp_path, skeleton.image, false);
  }
  file = h5::file_handle(H5Fopen(temp_path.c_str(), H5F_ACC_RDWR, plists.file_access), w,
                         build ? "reopen file" : "open the file written from the skeleton");
  patch_skeleton(skeleton.sweep, skeleton.config_json, differ, values);
  define_objects(true);
}

void RunFileWriter::Impl::patch_skeleton(const std::string& skeleton_sweep,
                                         const std::string& skeleton_json,
                                         const std::vector<std::size_t>& differ,
                                         const std::vector<Value>& values) {
  const std::string& w = temp_path;
  {
    h5::Handle root = h5::open_group(file, "/", w);
    h5::rewrite_attr(root, "key", spec.key, w);
    if (sweep_name != skeleton_sweep) h5::rewrite_attr(root, "sweep", sweep_name, w);
    h5::rewrite_attr(root, "seed", spec.seed, w);
    h5::rewrite_attr(root, "replicate", spec.replicate, w);
    h5::rewrite_attr(root, "config_hash", spec.config_hash, w);
  }
  if (spec.config_json != skeleton_json) {
    h5::rewrite_string_dataset(file, "config_json", spec.config_json, w);
  }
  if (!differ.empty()) {
    const auto& keys = config_keys();
    const std::string wc = w + ": /config";
    h5::Handle group = h5::open_group(file, "config", w);
    for (const std::size_t i : differ) write_config_attr(group, keys[i], values[i], wc);
  }
}

void RunFileWriter::Impl::define_objects(bool existing) {
  const std::string& w = temp_path;
  // The small tables (curve, test, postures) are one float64 [row, metric] dataset each: every
  // dataset costs libhdf5 30-60 us to create and close, which would make one dataset per column
  // the main per-file cost of short runs (bench/README.md, "engine: libhdf5's objects"). They and
  // the snapshot attempts are a few hundred bytes: deflate would save nothing there and cost a
  // compressor's time per chunk written, so only the per-attempt table uses
  // `compression`.
  constexpr int kSmallTableLevel = 0;
  auto column = [&](std::optional<AppendColumn>& c, hid_t loc, const std::string& where,
                    const layout::ColumnDef& def, int level, hsize_t rows) {
    if (existing) {
      c.emplace(loc, where, def, level, rows, AppendColumn::OpenExisting{});
    } else {
      c.emplace(loc, where, def, level, rows);
    }
  };
  auto group = [&](const char* name, const char* description) {
    if (existing) return h5::open_group(file, name, w);
    h5::Handle g = h5::create_group(file, name, w);
    h5::write_attr(g, "description", description, w);
    return g;
  };
  // (An AppendColumn names itself `where/name`: "<temp path>: /curve" in messages.)
  column(curve, file, w + ": ",
         metric_table("curve", curve_columns(),
                      "learning (babbling) curve [block, metric]: one row per "
                      "block of curve_block attempts"),
         kSmallTableLevel, kCurveChunkRows);
  column(test, file, w + ": ",
         metric_table("test", test_columns(),
                      "test curve [snapshot, metric]: one row per test-mode "
                      "evaluation of saved weights (alpha = 0, learning off)"),
         kSmallTableLevel, kCurveChunkRows);
  if (existing) {
    h5::rewrite_attr(curve->dataset(), "curve_block", spec.config.curve_block, w + ": /curve");
    h5::rewrite_attr(test->dataset(), "test_attempts", spec.config.test_attempts, w + ": /test");
  } else {
    name_metrics(curve->dataset(), curve_columns(), w + ": /curve");
    h5::write_attr(curve->dataset(), "curve_block", spec.config.curve_block, w + ": /curve");
    name_metrics(test->dataset(), test_columns(), w + ": /test");
    h5::write_attr(test->dataset(), "test_attempts", spec.config.test_attempts, w + ": /test");
  }

  if (output.write_weights) {
    weights_group = group("weights",
                          "connection matrices W_XY [snapshot, Y unit, X unit] at the attempts in "
                          "`attempt`; absent matrices do not exist in this configuration");
    using S = learn::WeightSnapshot;
    const std::array<std::tuple<const char*, Eigen::MatrixXd S::*, const char*, const char*>, 5>
        matrices{{{"W_AH", &S::W_AH, "H", "A"},
                  {"W_AV", &S::W_AV, "V", "A"},
                  {"W_AR", &S::W_AR, "R", "A"},
                  {"W_HR", &S::W_HR, "R", "H"},
                  {"W_VR", &S::W_VR, "R", "V"}}};
    weights.resize(matrices.size());
    for (std::size_t i = 0; i < matrices.size(); ++i) {
      std::tie(weights[i].name, weights[i].matrix, weights[i].post_layer, weights[i].pre_layer) =
          matrices[i];
      ILGM_DEMAND(layout::weight_names().at(i) == weights[i].name, "weight matrix order");
    }
    // Created now (the matrices wait for the first snapshot to know their shapes), so that a
    // run without snapshots still has a valid, empty /weights/attempt.
    column(weight_attempt, weights_group, w + ": /weights", layout::weight_attempt_column(),
           kSmallTableLevel, kCurveChunkRows);
  }

  record_attempts = spec.config.record_attempts;
  if (record_attempts) {
    attempts_group =
        group("attempts", "per-attempt table (record_attempts = true): one row per attempt");
    if (existing) {
      attempts =
          Table(attempts_group, w + ": /attempts", layout::attempt_columns(), output.compression,
                table_chunk_rows(spec.config), AppendColumn::OpenExisting{});
    } else {
      attempts = Table(attempts_group, w + ": /attempts", layout::attempt_columns(),
                       output.compression, table_chunk_rows(spec.config));
    }
  }

  column(postures, file, w + ": ",
         metric_table("postures", posture_columns(),
                      "final hand postures of successful grasps (at most "
                      "posture_samples) [sample, metric], for pictures"),
         kSmallTableLevel, kPostureChunkRows);
  if (!existing) {
    name_metrics(postures->dataset(), posture_columns(), w + ": /postures");
    h5::write_attr(postures->dataset(), "joint_names", joint_names(), w + ": /postures");
    h5::write_attr(postures->dataset(), "grasp_type_codes", layout::grasp_type_codes(),
                   w + ": /postures");
    define_dimensions();
  }
}

std::vector<std::string> column_names(const std::vector<ColumnInfo>& columns) {
  std::vector<std::string> names;
  for (const auto& c : columns) names.emplace_back(c.name);
  return names;
}

void RunFileWriter::Impl::define_dimensions() {
  const std::string& w = temp_path;
  // The lengths of block, snapshot, condition and sample are those of the tables attached; the
  // metric dimensions carry the column names as coordinates.
  for (const char* d : {"block", "snapshot", "condition", "sample"}) {
    scales.emplace(d, h5::create_dimension(file, d, w));
  }
  const std::array<std::pair<const char*, const std::vector<ColumnInfo>*>, 5> metrics{{
      {"curve_metric", &curve_columns()},
      {"test_metric", &test_columns()},
      {"condition_field", &condition_columns()},
      {"condition_metric", &condition_test_columns()},
      {"posture_metric", &posture_columns()},
  }};
  for (const auto& [name, columns] : metrics) {
    scales.emplace(name, h5::create_string_coordinate(file, name, column_names(*columns),
                                                      "names of the columns", w));
  }
  label(curve->dataset(), {"block", "curve_metric"}, w + ": /curve");
  label(test->dataset(), {"snapshot", "test_metric"}, w + ": /test");
  label(postures->dataset(), {"sample", "posture_metric"}, w + ": /postures");
  if (output.write_weights) {
    // The weight snapshots have a snapshot dimension of their own: a run may test at other
    // attempts than it saves weights.
    for (const char* d : {"snapshot", "A_unit", "H_unit", "V_unit", "R_unit"}) {
      scales.emplace(std::string("weights/") + d, h5::create_dimension(weights_group, d, w));
    }
    label(weight_attempt->dataset(), {"weights/snapshot"}, w + ": /weights/attempt");
  }
}

void RunFileWriter::Impl::close_all() {
  for (auto* table : {&curve, &test, &postures, &test_conditions}) {
    if (*table) (*table)->close();
  }
  if (record_attempts) {
    if (attempt_rows && attempt_rows->rows() > 0) attempts.write_chunk(attempt_rows->take());
    attempts.close();
  }
  for (auto& wt : weights) {
    if (wt.column) wt.column->close();
  }
  if (weight_attempt) weight_attempt->close();
  for (auto& [path, handle] : scales) handle.close(temp_path);
  scales.clear();
  for (h5::Handle* g : {&weights_group, &attempts_group}) {
    g->close(temp_path);
  }
}

RunFileWriter::RunFileWriter(const std::string& results_dir, const RunSpec& spec,
                             const std::string& sweep_name, const OutputSettings& output)
    : impl_(std::make_unique<Impl>()) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  ILGM_DEMAND(!spec.key.empty(), "RunFileWriter: run without a key");
  ILGM_DEMAND(output.compression >= 0 && output.compression <= 9,
              "RunFileWriter: compression level outside 0..9");
  ILGM_DEMAND(output.weights_compression >= 0 && output.weights_compression <= 9,
              "RunFileWriter: weights_compression level outside 0..9");
  m.spec = spec;
  m.sweep_name = sweep_name;
  m.output = output;
  m.final_path = run_file_path(results_dir, spec.key);
  m.record_path = run_record_path(results_dir, spec.key);
  m.failure_path = run_failure_path(results_dir, spec.key);
  m.runs_dir = (fs::path(results_dir) / "runs").string();
  m.temp_path = run_temp_path(results_dir, spec.key);  // creates runs/ and the private directory
  std::error_code ec;
  fs::remove(m.temp_path, ec);  // of an earlier writer of this run in this process
  if (output.compression > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) {
    throw RunError(m.temp_path + ": the HDF5 library has no deflate filter");
  }
  try {
    m.create();
  } catch (...) {
    abort();
    throw;
  }
}

RunFileWriter::~RunFileWriter() { abort(); }

const std::string& RunFileWriter::path() const { return impl_->final_path; }
const std::string& RunFileWriter::temp_path() const { return impl_->temp_path; }

void RunFileWriter::on_block(const learn::BlockStats& b) {
  auto lock = h5::enter();
  ILGM_DEMAND(impl_->state == Impl::State::kOpen, "RunFileWriter: record after finish/abort");
  ILGM_DEMAND(b.block == impl_->next_block, impl_->temp_path + ": block " +
                                                std::to_string(b.block) + " arrived, expected " +
                                                std::to_string(impl_->next_block));
  ++impl_->next_block;
  const auto& g = b.grasp_counts;
  using F = double;  // integers are exact in float64 (counts below 2^53)
  const std::array<double, 14> row{F(b.block),      F(b.first_attempt),
                                   F(b.attempts),   F(b.successes),
                                   b.success_rate,  b.mean_reward,
                                   b.mean_E,        F(b.reach1_failures),
                                   F(b.no_contact), F(b.hand_in_object),
                                   F(g[0]),         F(g[1]),
                                   F(g[2]),         F(g[3])};
  append_row(*impl_->curve, row, curve_columns());
}

void RunFileWriter::on_test(const learn::TestPoint& t) {
  auto lock = h5::enter();
  ILGM_DEMAND(impl_->state == Impl::State::kOpen, "RunFileWriter: record after finish/abort");
  Impl& m = *impl_;
  const auto& g = t.grasp_counts;
  using F = double;
  const std::array<double, 12> row{F(t.attempt),          F(t.trials), F(t.successes),
                                   t.success_rate,        t.mean_E,    F(g[0]),
                                   F(g[1]),               F(g[2]),     F(g[3]),
                                   F(t.offgrid_trials),   F(t.offgrid_successes),
                                   t.offgrid_success_rate};
  append_row(*m.test, row, test_columns());

  const std::string w = m.temp_path + ": /test_conditions";
  const auto n = static_cast<hsize_t>(t.conditions.size());
  const auto metrics = static_cast<hsize_t>(condition_test_columns().size());
  ILGM_DEMAND(n > 0, w + ": a test point without conditions");
  if (!m.test_conditions) {
    // `/conditions` [condition, field], fixed by the configuration: written once.
    std::vector<double> fields;
    for (const auto& c : t.conditions) {
      const std::vector<double> r = condition_row(c);
      fields.insert(fields.end(), r.begin(), r.end());
    }
    const auto width = static_cast<hsize_t>(condition_columns().size());
    const std::string wc = m.temp_path + ": /conditions";
    h5::Handle d = h5::write_dataset(
        m.file, "conditions", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, width}, fields.data(),
        "per field: metric_units",
        "the conditions test mode evaluates [condition, field]: the training conditions "
        "(on_grid 1), then the off-grid ones (test_conditions); fields in the attribute metrics",
        wc);
    h5::write_attr(d, "dims", std::vector<std::string>{"condition", "field"}, wc);
    name_metrics(d, condition_columns(), wc);
    m.label(d, {"condition", "condition_field"}, wc);
    m.conditions_evaluated = n;
    layout::ColumnDef def;
    def.name = "test_conditions";
    def.file_type = H5T_IEEE_F64LE;
    def.mem_type = H5T_NATIVE_DOUBLE;
    def.floating = true;
    def.units = "per metric: metric_units";
    def.description =
        "test mode per condition [snapshot, condition, metric]: one row per test-mode "
        "evaluation (as /test), one column per row of /conditions; metrics in the attribute "
        "metrics";
    def.row_shape = {n, metrics};
    m.test_conditions.emplace(m.file, m.temp_path + ": ", def, 0,
                              snapshots_per_chunk(m.spec.config, def.row_shape));
    name_metrics(m.test_conditions->dataset(), condition_test_columns(), w);
    h5::write_attr(m.test_conditions->dataset(), "dims",
                   std::vector<std::string>{"snapshot", "condition", "metric"}, w);
    m.label(m.test_conditions->dataset(), {"snapshot", "condition", "condition_metric"}, w);
  }
  ILGM_DEMAND(m.conditions_evaluated == n, w + ": the number of conditions changed during the run");
  m.condition_rows.clear();
  for (const auto& c : t.conditions) {
    const std::vector<double> r = condition_test_row(c);
    m.condition_rows.insert(m.condition_rows.end(), r.begin(), r.end());
  }
  m.test_conditions->append(m.condition_rows.data(), m.condition_rows.size() * sizeof(double),
                            true);
}

void RunFileWriter::on_snapshot(const learn::WeightSnapshot& s) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  ILGM_DEMAND(m.state == Impl::State::kOpen, "RunFileWriter: record after finish/abort");
  if (!m.output.write_weights) return;
  const std::string w = m.temp_path + ": /weights";
  if (!m.weights_shaped) {
    // The first snapshot fixes which matrices exist and their shapes.
    for (auto& wt : m.weights) {
      const Eigen::MatrixXd& matrix = s.*(wt.matrix);
      wt.present = matrix.size() > 0;
      wt.rows = matrix.rows();
      wt.cols = matrix.cols();
      if (!wt.present) continue;
      const layout::ColumnDef def =
          layout::weight_column(wt.name, wt.post_layer, wt.pre_layer, static_cast<hsize_t>(wt.rows),
                                static_cast<hsize_t>(wt.cols));
      wt.column.emplace(m.weights_group, w, def, m.output.weights_compression,
                        snapshots_per_chunk(m.spec.config, def.row_shape),
                        AppendColumn::Filter::kDeflate);
      h5::write_attr(wt.column->dataset(), "post_layer", wt.post_layer, w);
      h5::write_attr(wt.column->dataset(), "pre_layer", wt.pre_layer, w);
      m.label(wt.column->dataset(),
              {"weights/snapshot", std::string("weights/") + wt.post_layer + "_unit",
               std::string("weights/") + wt.pre_layer + "_unit"},
              w + "/" + wt.name);
    }
    m.weights_shaped = true;
  }
  for (auto& wt : m.weights) {
    const Eigen::MatrixXd& matrix = s.*(wt.matrix);
    ILGM_DEMAND(matrix.rows() == wt.rows && matrix.cols() == wt.cols,
                w + "/" + wt.name + ": snapshot shape changed during the run");
    if (!wt.present) continue;
    m.row_major = matrix;  // Eigen is column-major; the dataset is [post, pre] row-major
    wt.column->append(m.row_major.data(), static_cast<std::size_t>(m.row_major.size()) * 8, true);
  }
  m.weight_attempt->append(&s.attempt, sizeof s.attempt, false);
}

void RunFileWriter::on_attempt(const learn::AttemptRecord& r) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  ILGM_DEMAND(m.state == Impl::State::kOpen, "RunFileWriter: record after finish/abort");
  ILGM_DEMAND(m.record_attempts,
              m.temp_path + ": attempt record received but record_attempts is false");
  if (!m.attempt_rows) m.attempt_rows.emplace(m.spec.config, m.output.compression);
  if (m.attempt_rows->add(r)) m.attempts.write_chunk(m.attempt_rows->take());
}

void RunFileWriter::on_attempt_chunk(const AttemptChunk& chunk) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  ILGM_DEMAND(m.state == Impl::State::kOpen, "RunFileWriter: record after finish/abort");
  ILGM_DEMAND(m.record_attempts,
              m.temp_path + ": attempt chunk received but record_attempts is false");
  ILGM_DEMAND(!m.attempt_rows || m.attempt_rows->rows() == 0,
              m.temp_path + ": attempt chunk received between rows of a chunk");
  m.attempts.write_chunk(chunk);
}

void RunFileWriter::on_posture(const learn::PostureSample& p) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  ILGM_DEMAND(m.state == Impl::State::kOpen, "RunFileWriter: record after finish/abort");
  std::array<double, kPostureFirstJoint + sim::kNumJoints> row{
      static_cast<double>(p.attempt),
      static_cast<double>(p.condition),
      p.placement.tilt_rad,
      p.placement.azimuth_rad,
      p.placement.elevation_rad,
      p.placement.distance_mu,
      p.E,
      static_cast<double>(code(p.grasp_type))};
  for (int j = 0; j < sim::kNumJoints; ++j) row[kPostureFirstJoint + j] = p.joints[j];
  append_row(*m.postures, row, posture_columns());
}

void RunFileWriter::finish(const RunTimes& times) {
  const std::vector<PublishFailure> failures = publish_run_files({close(times)});
  if (!failures.empty()) throw RunError(failures.front().reason);
}

bool RunFileWriter::start_writeback() noexcept {
  auto lock = h5::enter();
  Impl& m = *impl_;
  if (m.state != Impl::State::kOpen || !m.file.valid()) return false;
  void* handle = nullptr;  // the sec2 driver's: the file descriptor
  if (H5Fget_vfd_handle(m.file, H5P_DEFAULT, &handle) < 0 || handle == nullptr) return false;
  return ::sync_file_range(*static_cast<int*>(handle), 0, 0, SYNC_FILE_RANGE_WRITE) == 0;
}

ClosedRunFile RunFileWriter::close(const RunTimes& times) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  ILGM_DEMAND(m.state == Impl::State::kOpen, "RunFileWriter: finish after finish/abort");
  m.state = Impl::State::kClosed;  // any throw below leaves a temporary for abort() to remove
  const std::string& w = m.temp_path;
  m.close_all();
  {
    h5::Handle prov = h5::open_group(m.file, "provenance", w);
    h5::write_attr(prov, "start_time", iso8601_utc(times.start), w + ": /provenance");
    h5::write_attr(prov, "end_time", iso8601_utc(times.end), w + ": /provenance");
    h5::write_attr(prov, "wall_time_s", times.wall_time_s, w + ": /provenance");
  }
  {
    // The completion marker: the last write before the file is closed and published.
    h5::Handle attr = h5::attribute_handle(H5Aopen(m.file, "complete", H5P_DEFAULT),
                                           w + ": attribute 'complete'", "open");
    const std::int8_t one = 1;
    h5::check(H5Awrite(attr, H5T_NATIVE_INT8, &one), w + ": attribute 'complete'", "write");
  }
  h5::check(H5Fflush(m.file, H5F_SCOPE_LOCAL), w, "flush");
  m.file.close(w);
  m.state = Impl::State::kFinished;  // the temporary is the caller's now
  return ClosedRunFile{m.spec.key, m.temp_path, m.final_path, m.record_path, m.failure_path, {}};
}

namespace {

/// syncfs(2) of the file system holding `path`: one writeback and one cache flush for every
/// file written there, instead of one per file. False if it is not available or fails (the
/// caller then fsyncs file by file, which also says which file an I/O error hit).
bool sync_file_system(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const int rc = ::syncfs(fd);
  ::close(fd);
  return rc == 0;
}

std::string parent_dir(const std::string& path) { return fs::path(path).parent_path().string(); }

}  // namespace

std::vector<PublishFailure> publish_run_files(const std::vector<ClosedRunFile>& files) {
  std::vector<PublishFailure> failures;
  std::vector<bool> ok(files.size(), true);
  std::vector<std::string> record_temp(files.size());
  auto fail = [&](std::size_t i, const std::string& reason, bool lost_claim = false) {
    ok[i] = false;
    std::error_code ec;
    fs::remove(files[i].temp_path, ec);
    if (!record_temp[i].empty()) fs::remove(record_temp[i], ec);
    failures.push_back({files[i].key, reason, lost_claim});
  };
  // 0. Only the claimant publishes; the record says what the bytes are.
  const std::string now = iso8601_utc(std::chrono::system_clock::now());
  for (std::size_t i = 0; i < files.size(); ++i) {
    const ClosedRunFile& f = files[i];
    if (f.claim && !f.claim->held()) {
      fail(i, f.final_path + ": not published: another process took the run's claim over", true);
      continue;
    }
    try {
      CompletionRecord r{f.key, fs::path(f.final_path).filename().string(), kRunFormatVersion,
                         file_digest(f.temp_path), now};
      record_temp[i] = f.temp_path + ".done.json";
      fs::remove(record_temp[i]);
      ilgm::write_new_file(record_temp[i], completion_record_text(r), false);
    } catch (const std::exception& e) {
      fail(i, e.what());
    }
  }
  // 1. The content on disk before any name is visible: a crash of the machine may lose a
  // file published in this call, never leave its name on partial content.
  const bool one_dir = std::all_of(files.begin(), files.end(), [&](const ClosedRunFile& f) {
    return parent_dir(f.temp_path) == parent_dir(files.front().temp_path);
  });
  const bool synced = files.size() >= kSyncFileSystemFrom && one_dir &&
                      sync_file_system(parent_dir(files.front().temp_path));
  if (!synced) {
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (!ok[i]) continue;
      try {
        fsync_path(files[i].temp_path, false);
        fsync_path(record_temp[i], false);
      } catch (const std::exception& e) {
        fail(i, e.what());
      }
    }
  }
  // 2. The names, each atomically: the record first, then the file, so that a file is never
  // visible under its name without its record (a kill between the two renames leaves a record
  // without its file, which vouches for nothing); 3. the directories, once each.
  std::vector<std::string> dirs;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!ok[i]) continue;
    const ClosedRunFile& f = files[i];
    try {
      rename_path(record_temp[i], f.record_path);
      rename_path(f.temp_path, f.final_path);
    } catch (const std::exception& e) {
      fail(i, e.what());
      continue;
    }
    std::error_code ec;
    fs::remove(f.failure_path, ec);  // a stale failure record must not outlive a success
    const std::string dir = parent_dir(f.final_path);
    if (std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(dir);
  }
  for (const std::string& dir : dirs) {
    try {
      fsync_path(dir, true);
    } catch (const std::exception& e) {
      // In place and complete, but the names may not survive a crash of the machine: reported,
      // so that the sweep says so (a rerun checks the files again).
      for (std::size_t i = 0; i < files.size(); ++i) {
        if (ok[i] && parent_dir(files[i].final_path) == dir)
          failures.push_back({files[i].key, e.what()});
      }
    }
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (ok[i] && files[i].claim) files[i].claim->release();
  }
  return failures;
}

void RunFileWriter::abort() noexcept {
  if (!impl_) return;
  auto lock = h5::enter();
  Impl& m = *impl_;
  if (m.state == Impl::State::kFinished) return;
  try {
    m.curve.reset();
    m.test.reset();
    m.attempts = Table();
    m.postures.reset();
    m.weights.clear();
    m.weight_attempt.reset();
  } catch (...) {
  }
  m.scales.clear();
  for (h5::Handle* h : {&m.weights_group, &m.attempts_group, &m.file}) {
    h->reset();
  }
  if (m.state != Impl::State::kFinished) {
    std::error_code ec;
    fs::remove(m.temp_path, ec);
  }
  m.state = Impl::State::kClosed;
}

// ---- failure records -------------------------------------------------------------------------

void write_failure(const std::string& results_dir, const RunSpec& spec, const std::string& reason) {
  const std::string path = run_failure_path(results_dir, spec.key);
  const std::string workspace = run_workspace(results_dir);
  nlohmann::json j;
  j["key"] = spec.key;
  j["replicate"] = spec.replicate;
  j["seed"] = spec.seed;
  j["reason"] = reason;
  j["time"] = iso8601_utc(std::chrono::system_clock::now());
  publish_file(workspace, path, j.dump(2) + "\n");
}

std::optional<FailureRecord> read_failure(const std::string& results_dir, const std::string& key) {
  const std::string path = run_failure_path(results_dir, key);
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_small_file(path));
    return FailureRecord{j.at("reason").get<std::string>(), j.value("time", std::string())};
  } catch (const std::exception& e) {
    return FailureRecord{"unreadable failure record " + path + ": " + e.what(), ""};
  }
}

}  // namespace ilgm::engine
