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

#include "h5.hpp"
#include "ilgm/build_info.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/sim/kinematics.hpp"
#include "run_file_layout.hpp"

namespace ilgm::engine {

namespace fs = std::filesystem;

std::string run_dir(const std::string& results_dir, const std::string& key) {
  return (fs::path(results_dir) / "runs" / key.substr(0, 2)).string();
}
std::string run_file_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(run_dir(results_dir, key)) / (key + ".h5")).string();
}
std::string run_record_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(run_dir(results_dir, key)) / (key + ".done.json")).string();
}
std::string run_failure_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(run_dir(results_dir, key)) / (key + ".failed.json")).string();
}

std::string flat_run_path(const std::string& path) {
  const fs::path name(path);
  return (name.parent_path().parent_path() / name.filename()).string();
}

std::string found_run_path(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) return path;
  const std::string flat = flat_run_path(path);
  return ::lstat(flat.c_str(), &st) == 0 ? flat : path;
}

std::string relative_run_file(const std::string& results_dir, const std::string& key) {
  return fs::path(found_run_path(run_file_path(results_dir, key)))
      .lexically_relative(results_dir)
      .generic_string();
}

void ensure_run_dir(const std::string& dir) {
  struct stat st {};
  const bool missing = ::lstat(dir.c_str(), &st) != 0;
  ensure_real_directory(dir);
  if (missing) fsync_path(fs::path(dir).parent_path().string(), true);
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

// Chunk sizes in rows (each dataset buffers at most one chunk). Curves have tens to hundreds of
// rows; postures a few per run; the attempt table one row per attempt; weight snapshots several
// matrices per chunk (below).
constexpr hsize_t kCurveChunkRows = 64;
constexpr hsize_t kPostureChunkRows = 16;
constexpr hsize_t kMaxAttemptChunkRows = 4096;

/// Rows per chunk of the per-attempt table (MAXBABBLE rows): as few chunks of at most 4096 rows
/// as hold them, split evenly. A chunk is deflated whole, fill included, so a fixed 4096 rows
/// would make an SE1a table (1000 rows) compress four times the bytes it holds.
hsize_t attempt_chunk_rows(const Config& config) {
  const auto rows = static_cast<hsize_t>(std::max<std::int64_t>(1, config.MAXBABBLE));
  const hsize_t chunks = (rows + kMaxAttemptChunkRows - 1) / kMaxAttemptChunkRows;
  return (rows + chunks - 1) / chunks;
}

/// Weight snapshots per chunk: the run's snapshots in as few chunks of at most
/// kWeightChunkBytes as possible, split evenly (so the last chunk is nearly full too); at least
/// one. The writer buffers one chunk per matrix, so that is also its memory per matrix.
constexpr std::size_t kWeightChunkBytes = 64 * 1024;
hsize_t snapshots_per_chunk(const Config& config, const std::vector<hsize_t>& matrix_shape) {
  std::size_t bytes = sizeof(double);
  for (const hsize_t d : matrix_shape) bytes *= static_cast<std::size_t>(d);
  const auto fit = static_cast<std::int64_t>(std::max<std::size_t>(1, kWeightChunkBytes / bytes));
  const std::int64_t snapshots = std::max<std::int64_t>(1, snapshot_count(config));
  const std::int64_t chunks = (snapshots + fit - 1) / fit;
  return static_cast<hsize_t>((snapshots + chunks - 1) / chunks);
}

/// How a column's chunks are filtered. Shuffle groups the bytes of a table's numbers by
/// significance, which deflate then finds; a column of weight snapshots instead repeats most of
/// the previous snapshot's bytes (few weights change between two snapshots of a short run),
/// which deflate finds only unshuffled.
enum class Filter { kShuffleDeflate, kDeflate };

/// An extendible dataset of rows of a fixed shape, appended through a buffer of one chunk and
/// written a whole chunk at a time through libhdf5's filter pipeline, so that its memory is one
/// chunk whatever the run's length.
class Column {
 public:
  Column(hid_t loc, const layout::ColumnDef& def, hsize_t chunk_rows, int level, Filter filter,
         const std::string& where)
      : where_(where + "/" + def.name), shape_(def.row_shape), chunk_rows_(chunk_rows) {
    using h5::check;
    mem_type_ = h5::type_handle(H5Tcopy(def.mem_type), where_, "H5Tcopy");
    row_bytes_ = H5Tget_size(def.mem_type);
    for (const hsize_t d : shape_) row_bytes_ *= static_cast<std::size_t>(d);
    std::vector<hsize_t> dims{0}, chunk{chunk_rows};
    dims.insert(dims.end(), shape_.begin(), shape_.end());
    chunk.insert(chunk.end(), shape_.begin(), shape_.end());
    h5::Handle space = h5::simple_space(dims, where_, /*extendible=*/true);
    h5::Handle dcpl = h5::plist_handle(H5Pcreate(H5P_DATASET_CREATE), where_, "H5Pcreate");
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), where_, "H5Pset_chunk");
    if (level > 0) {
      if (filter == Filter::kShuffleDeflate) check(H5Pset_shuffle(dcpl), where_, "H5Pset_shuffle");
      check(H5Pset_deflate(dcpl, static_cast<unsigned>(level)), where_, "H5Pset_deflate");
    }
    check(H5Pset_obj_track_times(dcpl, false), where_, "H5Pset_obj_track_times");
    // No chunk cache: chunks are written whole and never read back, and libhdf5's default
    // cache (1 MB per dataset) would keep them in memory until the file closes.
    h5::Handle dapl = h5::plist_handle(H5Pcreate(H5P_DATASET_ACCESS), where_, "H5Pcreate");
    check(H5Pset_chunk_cache(dapl, 0, 0, H5D_CHUNK_CACHE_W0_DEFAULT), where_, "H5Pset_chunk_cache");
    dataset_ = h5::dataset_handle(
        H5Dcreate2(loc, def.name.c_str(), def.file_type, space, H5P_DEFAULT, dcpl, dapl), where_,
        "create dataset");
    h5::write_attr(dataset_, "description", def.description, where_);
    h5::write_attr(dataset_, "units", def.units, where_);
    if (!def.codes.empty()) h5::write_attr(dataset_, "codes", def.codes, where_);
  }

  /// The column `def` as the constructor above made it, still empty, in a file written from a
  /// skeleton.
  Column(hid_t loc, const layout::ColumnDef& def, hsize_t chunk_rows, const std::string& where)
      : where_(where + "/" + def.name), shape_(def.row_shape), chunk_rows_(chunk_rows) {
    mem_type_ = h5::type_handle(H5Tcopy(def.mem_type), where_, "H5Tcopy");
    row_bytes_ = H5Tget_size(def.mem_type);
    for (const hsize_t d : shape_) row_bytes_ *= static_cast<std::size_t>(d);
    h5::Handle dapl = h5::plist_handle(H5Pcreate(H5P_DATASET_ACCESS), where_, "H5Pcreate");
    h5::check(H5Pset_chunk_cache(dapl, 0, 0, H5D_CHUNK_CACHE_W0_DEFAULT), where_,
              "H5Pset_chunk_cache");
    dataset_ = h5::dataset_handle(H5Dopen2(loc, def.name.c_str(), dapl), where_, "open");
  }

  hid_t id() const { return dataset_; }

  /// Appends one row of the column's memory type and shape.
  void append(const void* row) {
    if (buffer_.empty()) buffer_.resize(static_cast<std::size_t>(chunk_rows_) * row_bytes_);
    std::memcpy(buffer_.data() + static_cast<std::size_t>(buffered_) * row_bytes_, row, row_bytes_);
    if (++buffered_ == chunk_rows_) flush();
  }

  void close() {
    flush();
    dataset_.close(where_);
  }

 private:
  void flush() {
    using h5::check;
    if (buffered_ == 0) return;
    std::vector<hsize_t> dims{written_ + buffered_}, start(shape_.size() + 1, 0),
        count{buffered_};
    dims.insert(dims.end(), shape_.begin(), shape_.end());
    count.insert(count.end(), shape_.begin(), shape_.end());
    start[0] = written_;
    check(H5Dset_extent(dataset_, dims.data()), where_, "extend");
    h5::Handle file_space = h5::space_handle(H5Dget_space(dataset_), where_, "H5Dget_space");
    check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, count.data(),
                              nullptr),
          where_, "select rows");
    h5::Handle mem_space = h5::simple_space(count, where_);
    check(H5Dwrite(dataset_, mem_type_, mem_space, file_space, H5P_DEFAULT, buffer_.data()),
          where_, "write rows");
    written_ += buffered_;
    buffered_ = 0;
  }

  std::string where_;
  std::vector<hsize_t> shape_;
  hsize_t chunk_rows_;
  h5::Handle mem_type_;
  h5::Handle dataset_;
  std::size_t row_bytes_ = 0;
  std::vector<unsigned char> buffer_;
  hsize_t buffered_ = 0, written_ = 0;
};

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

/// Segments of `/posture_segments`: the upper arm and forearm, then sim::Segment's phalanges.
constexpr int kPostureSegments = 2 + sim::kNumSegments;
const std::vector<std::string>& segment_names() {
  static const std::vector<std::string> names{
      "upper_arm",       "forearm",          "thumb_metacarpal", "thumb_proximal",
      "thumb_distal",    "index_proximal",   "index_distal",     "middle_proximal",
      "middle_distal",   "ring_proximal",    "ring_distal",      "little_proximal",
      "little_distal"};
  static_assert(kPostureSegments == 13);
  return names;
}

layout::ColumnDef segments_column() {
  layout::ColumnDef def;
  def.name = "posture_segments";
  def.file_type = H5T_IEEE_F64LE;
  def.mem_type = H5T_NATIVE_DOUBLE;
  def.floating = true;
  def.units = "mu";
  def.description =
      "segments of each posture of /postures [sample, segment, end, xyz]: proximal and distal "
      "end points in the world frame (origin at the shoulder, x forward, y left, z up), by the "
      "engine's kinematics; segments in the attribute segment_names";
  def.row_shape = {static_cast<hsize_t>(kPostureSegments), 2, 3};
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

h5::Handle described_group(hid_t loc, const char* name, const char* description,
                           const std::string& where) {
  h5::Handle g = h5::create_group(loc, name, where);
  h5::write_attr(g, "description", description, where + ": /" + name);
  return g;
}

/// The provenance that is the same for every run of this process (build, libraries, host).
void write_static_provenance(hid_t group, const std::string& w) {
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

/// `/config`: one typed attribute per configuration key.
void write_config_group(hid_t file, const Config& config, const std::string& where) {
  h5::Handle group = described_group(
      file, "config",
      "the resolved configuration, one typed attribute per key (units: `ilgm presets`)", where);
  const std::string w = where + ": /config";
  for (const auto& key : config_keys()) {
    std::visit(
        [&](const auto& v) {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>) {
            h5::write_attr_bool(group, key.name, v, w);
          } else {
            h5::write_attr(group, key.name, v, w);
          }
        },
        key.get(config));
  }
}

}  // namespace

std::vector<std::string> column_names(const std::vector<ColumnInfo>& columns) {
  std::vector<std::string> names;
  for (const auto& c : columns) names.emplace_back(c.name);
  return names;
}

// ---- the writer ------------------------------------------------------------------------------

struct RunFileWriter::Impl {
  enum class State { kOpen, kFinished, kClosed };

  std::string results_dir, final_path, temp_path, record_path, failure_path, sweep_name;
  RunSpec spec;
  OutputSettings output;
  State state = State::kOpen;

  h5::Handle file;
  h5::Handle weights_group;
  std::optional<Column> curve, test, postures;  // float64 [row, metric] each
  /// `/posture_segments` [sample, segment, end, xyz]: each posture's segments, by the engine's
  /// kinematics, so that no reader recomputes them.
  std::optional<Column> posture_segments;
  std::optional<sim::ArmHandModel> arm;  ///< of the run's configuration, for the segments
  /// `/test_conditions` [snapshot, condition, metric]; made with `/conditions` at the first test
  /// point, which gives the number of conditions.
  std::optional<Column> test_conditions;
  std::vector<double> condition_rows;  ///< one snapshot's /test_conditions, row-major
  hsize_t conditions_evaluated = 0;    ///< rows of /conditions (0: not written yet)
  std::vector<Column> attempts;        ///< `/attempts/*` in layout::attempt_columns() order

  struct Weight {
    const char* name = nullptr;
    Eigen::MatrixXd learn::WeightSnapshot::*matrix = nullptr;
    const char* post_layer = nullptr;
    const char* pre_layer = nullptr;
    std::optional<Column> column;
    Eigen::Index rows = 0, cols = 0;
  };
  std::vector<Weight> weights;
  std::optional<Column> weight_attempt;
  bool weights_shaped = false;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major;

  std::int64_t next_block = 0;

  /// Dimension scales (docs/HDF5.md, "Dimensions") by path: "block" for the root's,
  /// "weights/snapshot" for a group's.
  std::map<std::string, h5::Handle> scales;

  void check_open() const {
    ILGM_DEMAND(state == State::kOpen, "RunFileWriter: record after finish/abort");
  }
  /// Attaches the scales `dims` (paths as in `scales`) to the axes of `dataset`.
  void label(hid_t dataset, const std::vector<std::string>& dims, const std::string& where) {
    std::vector<hid_t> ids;
    for (const auto& d : dims) {
      auto it = scales.find(d);
      if (it == scales.end()) it = scales.emplace(d, h5::open_dataset(file, d, temp_path)).first;
      ids.push_back(it->second);
    }
    h5::attach_dimensions(dataset, ids, where);
  }
  void create();
  /// Writes the identity (with `placeholders`: an empty key, seed and replicate 0, so that no
  /// file holds another run's key or seed, even in its free space) and every object whose
  /// shape the settings fix.
  void define_objects(bool placeholders);
  /// Opens the objects define_objects() made, in a file written from a skeleton.
  void open_objects();
  void define_dimensions();
  void close_all();
};

namespace {

/// The bytes of a complete, empty run file (every group, table, attribute and dimension scale
/// but the weight matrices, whose shapes the first snapshot gives) of one configuration, sweep
/// and output, made object by object as a run's file and read back. Each following run of the
/// same `identity`, its replicates, starts as one write of them, with its key, seed and
/// replicate rewritten in place. Making the objects one by one costs libhdf5 more CPU than the
/// rest of a short run's file (bench/README.md, "engine: sweeps"). Used under h5::enter() only.
struct Skeleton {
  std::string identity;  ///< config_json, sweep and output settings of the image
  std::string image;     ///< empty: none built (or the last build failed)
};
Skeleton& run_skeleton() {
  static Skeleton instance;
  return instance;
}

}  // namespace

void RunFileWriter::Impl::create() {
  const std::string& w = temp_path;
  using h5::check;
  const h5::Handle fapl = h5::file_access(H5F_LIBVER_V18, w);
  const std::string identity =
      spec.config_json + '\n' + sweep_name + '\n' + std::to_string(output.write_weights) + ' ' +
      std::to_string(output.compression) + ' ' + std::to_string(output.weights_compression);
  Skeleton& skeleton = run_skeleton();
  const bool build = skeleton.image.empty() || skeleton.identity != identity;
  if (build) {
    skeleton.image.clear();  // a throw below leaves no skeleton (the next run builds one)
    h5::Handle fcpl = h5::plist_handle(H5Pcreate(H5P_FILE_CREATE), w, "H5Pcreate(file create)");
    check(H5Pset_obj_track_times(fcpl, false), w, "H5Pset_obj_track_times");
    // Small chunk B-tree nodes: most datasets have a handful of chunks (86 KB instead of 175
    // KB for a small run with every table).
    check(H5Pset_istore_k(fcpl, 4), w, "H5Pset_istore_k");
    file = h5::file_handle(H5Fcreate(temp_path.c_str(), H5F_ACC_TRUNC, fcpl, fapl), w,
                           "create file");
    define_objects(true);
    close_all();
    file.close(w);
    std::string image = read_small_file(temp_path, std::size_t{64} << 20);
    skeleton.identity = identity;
    skeleton.image = std::move(image);
  } else {
    ilgm::write_new_file(temp_path, skeleton.image, false);
  }
  file = h5::file_handle(H5Fopen(temp_path.c_str(), H5F_ACC_RDWR, fapl), w,
                         build ? "reopen file" : "open the file written from the skeleton");
  h5::rewrite_attr(file, "key", spec.key, w);
  h5::rewrite_attr(file, "seed", spec.seed, w);
  h5::rewrite_attr(file, "replicate", spec.replicate, w);
  open_objects();
}

void RunFileWriter::Impl::open_objects() {
  const std::string& w = temp_path;
  curve.emplace(file, metric_table("curve", curve_columns(), ""), kCurveChunkRows, w + ": ");
  test.emplace(file, metric_table("test", test_columns(), ""), kCurveChunkRows, w + ": ");
  postures.emplace(file, metric_table("postures", posture_columns(), ""), kPostureChunkRows,
                   w + ": ");
  posture_segments.emplace(file, segments_column(), kPostureChunkRows, w + ": ");
  if (output.write_weights) {
    weights_group = h5::open_group(file, "weights", w);
    using S = learn::WeightSnapshot;
    const std::array<std::tuple<const char*, Eigen::MatrixXd S::*, const char*, const char*>, 5>
        matrices{{{"W_AH", &S::W_AH, "H", "A"},
                  {"W_AV", &S::W_AV, "V", "A"},
                  {"W_AR", &S::W_AR, "R", "A"},
                  {"W_HR", &S::W_HR, "R", "H"},
                  {"W_VR", &S::W_VR, "R", "V"}}};
    weights.resize(matrices.size());
    for (std::size_t i = 0; i < matrices.size(); ++i) {
      Weight& wt = weights[i];
      std::tie(wt.name, wt.matrix, wt.post_layer, wt.pre_layer) = matrices[i];
      ILGM_DEMAND(layout::weight_names().at(i) == wt.name, "weight matrix order");
    }
    weight_attempt.emplace(weights_group, layout::weight_attempt_column(), kCurveChunkRows,
                           w + ": /weights");
  }
  if (spec.config.record_attempts) {
    h5::Handle group = h5::open_group(file, "attempts", w);
    const hsize_t rows = attempt_chunk_rows(spec.config);
    for (const auto& def : layout::attempt_columns()) {
      attempts.emplace_back(group, def, rows, w + ": /attempts");
    }
  }
}

void RunFileWriter::Impl::define_objects(bool placeholders) {
  const std::string& w = temp_path;
  h5::write_attr(file, "format", kRunFormat, w);
  h5::write_attr(file, "format_version", kRunFormatVersion, w);
  h5::write_attr(file, "key", placeholders ? std::string() : spec.key, w);
  h5::write_attr(file, "sweep", sweep_name, w);
  h5::write_attr(file, "seed", placeholders ? std::uint64_t{0} : spec.seed, w);
  h5::write_attr(file, "replicate", placeholders ? std::int64_t{0} : spec.replicate, w);
  h5::write_attr(file, "config_hash", spec.config_hash, w);
  h5::write_attr(file, "description",
                 "ILGM run: one learner (one resolved configuration, one replicate); layout in "
                 "docs/HDF5.md",
                 w);
  h5::write_attr_int8(file, "complete", 0, w);  // set to 1 by close(), the last write

  h5::write_string_dataset(file, "config_json", spec.config_json, w);
  {
    h5::Handle dset = h5::open_dataset(file, "config_json", w);
    h5::write_attr(dset, "description",
                   "canonical JSON of the resolved configuration (every key, sorted); "
                   "config_hash is the hash of its science keys, run options left out",
                   w + ": /config_json");
    h5::write_attr(dset, "units", "", w + ": /config_json");
  }
  write_config_group(file, spec.config, w);
  {
    h5::Handle prov = described_group(file, "provenance",
                                      "how and where this file was made; the only content allowed "
                                      "to differ between identical runs",
                                      w);
    write_static_provenance(prov, w + ": /provenance");
  }

  // The small tables (curve, test, postures) are one float64 [row, metric] dataset each, not
  // one dataset per column: every dataset costs libhdf5 30-60 us to create and close. They are
  // a few hundred bytes, where deflate saves nothing, so only the per-attempt table and the
  // weights (at their own level) are compressed.
  auto small_table = [&](std::optional<Column>& table, const char* name,
                         const std::vector<ColumnInfo>& columns, const std::string& description,
                         hsize_t chunk_rows) {
    table.emplace(file, metric_table(name, columns, description), chunk_rows, 0,
                  Filter::kShuffleDeflate, w + ": ");
    name_metrics(table->id(), columns, w + ": /" + name);
  };
  small_table(curve, "curve", curve_columns(),
              "learning (babbling) curve [block, metric]: one row per block of curve_block "
              "attempts",
              kCurveChunkRows);
  h5::write_attr(curve->id(), "curve_block", spec.config.curve_block, w + ": /curve");
  small_table(test, "test", test_columns(),
              "test curve [snapshot, metric]: one row per test-mode evaluation of saved weights "
              "(alpha = 0, learning off)",
              kCurveChunkRows);
  h5::write_attr(test->id(), "test_attempts", spec.config.test_attempts, w + ": /test");

  if (output.write_weights) {
    weights_group = described_group(
        file, "weights",
        "connection matrices W_XY [snapshot, Y unit, X unit] at the attempts in `attempt`; "
        "absent matrices do not exist in this configuration",
        w);
    // Made now (the matrices wait for the first snapshot to know their shapes), so that a run
    // without snapshots still has a valid, empty /weights/attempt.
    weight_attempt.emplace(weights_group, layout::weight_attempt_column(), kCurveChunkRows, 0,
                           Filter::kShuffleDeflate, w + ": /weights");
  }

  if (spec.config.record_attempts) {
    h5::Handle group = described_group(
        file, "attempts", "per-attempt table (record_attempts = true): one row per attempt", w);
    const hsize_t rows = attempt_chunk_rows(spec.config);
    for (const auto& def : layout::attempt_columns()) {
      attempts.emplace_back(group, def, rows, output.compression, Filter::kShuffleDeflate,
                            w + ": /attempts");
    }
  }

  small_table(postures, "postures", posture_columns(),
              "final hand postures of successful grasps (at most posture_samples) [sample, "
              "metric], for pictures",
              kPostureChunkRows);
  h5::write_attr(postures->id(), "joint_names", joint_names(), w + ": /postures");
  h5::write_attr(postures->id(), "grasp_type_codes", layout::grasp_type_codes(), w + ": /postures");
  posture_segments.emplace(file, segments_column(), kPostureChunkRows, 0, Filter::kShuffleDeflate,
                           w + ": ");
  h5::write_attr(posture_segments->id(), "segment_names", segment_names(),
                 w + ": /posture_segments");
  define_dimensions();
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
  label(curve->id(), {"block", "curve_metric"}, w + ": /curve");
  label(test->id(), {"snapshot", "test_metric"}, w + ": /test");
  label(postures->id(), {"sample", "posture_metric"}, w + ": /postures");
  scales.emplace("segment", h5::create_string_coordinate(file, "segment", segment_names(),
                                                         "names of the segments", w));
  scales.emplace("segment_end", h5::create_string_coordinate(
                                    file, "segment_end", {"proximal", "distal"}, "ends", w));
  scales.emplace("xyz", h5::create_string_coordinate(file, "xyz", {"x", "y", "z"},
                                                     "world axes: forward, left, up", w));
  label(posture_segments->id(), {"sample", "segment", "segment_end", "xyz"},
        w + ": /posture_segments");
  if (output.write_weights) {
    // The weight snapshots have a snapshot dimension of their own: a run may test at other
    // attempts than it saves weights.
    for (const char* d : {"snapshot", "A_unit", "H_unit", "V_unit", "R_unit"}) {
      scales.emplace(std::string("weights/") + d, h5::create_dimension(weights_group, d, w));
    }
    label(weight_attempt->id(), {"weights/snapshot"}, w + ": /weights/attempt");
  }
}

void RunFileWriter::Impl::close_all() {
  for (auto* table : {&curve, &test, &postures, &posture_segments, &test_conditions, &weight_attempt}) {
    if (*table) (*table)->close();
  }
  for (auto& c : attempts) c.close();
  attempts.clear();
  for (auto& wt : weights) {
    if (wt.column) wt.column->close();
  }
  for (auto& [path, handle] : scales) handle.close(temp_path);
  scales.clear();
  weights_group.close(temp_path);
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
  m.results_dir = results_dir;
  m.final_path = run_file_path(results_dir, spec.key);
  m.record_path = run_record_path(results_dir, spec.key);
  m.failure_path = run_failure_path(results_dir, spec.key);
  m.temp_path = run_temp_path(results_dir, spec.key);  // creates runs/ and the private directory
  std::error_code ec;
  fs::remove(m.temp_path, ec);  // of an earlier writer of this run in this process
  if ((output.compression > 0 || output.weights_compression > 0) &&
      H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) {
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
  Impl& m = *impl_;
  m.check_open();
  ILGM_DEMAND(b.block == m.next_block, m.temp_path + ": block " + std::to_string(b.block) +
                                           " arrived, expected " + std::to_string(m.next_block));
  ++m.next_block;
  const auto& g = b.grasp_counts;
  using F = double;  // integers are exact in float64 (counts below 2^53)
  const std::array<double, 14> row{F(b.block),      F(b.first_attempt),
                                   F(b.attempts),   F(b.successes),
                                   b.success_rate,  b.mean_reward,
                                   b.mean_E,        F(b.reach1_failures),
                                   F(b.no_contact), F(b.hand_in_object),
                                   F(g[0]),         F(g[1]),
                                   F(g[2]),         F(g[3])};
  ILGM_DEMAND(row.size() == curve_columns().size(), "curve row with the wrong column count");
  m.curve->append(row.data());
}

void RunFileWriter::on_test(const learn::TestPoint& t) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  m.check_open();
  const auto& g = t.grasp_counts;
  using F = double;
  const std::array<double, 12> row{F(t.attempt),          F(t.trials), F(t.successes),
                                   t.success_rate,        t.mean_E,    F(g[0]),
                                   F(g[1]),               F(g[2]),     F(g[3]),
                                   F(t.offgrid_trials),   F(t.offgrid_successes),
                                   t.offgrid_success_rate};
  ILGM_DEMAND(row.size() == test_columns().size(), "test row with the wrong column count");
  m.test->append(row.data());

  const std::string w = m.temp_path + ": /test_conditions";
  const auto n = static_cast<hsize_t>(t.conditions.size());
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
    layout::ColumnDef def = metric_table("test_conditions", condition_test_columns(), "");
    def.units = "per metric: metric_units";
    def.description =
        "test mode per condition [snapshot, condition, metric]: one row per test-mode "
        "evaluation (as /test), one column per row of /conditions; metrics in the attribute "
        "metrics";
    def.row_shape.insert(def.row_shape.begin(), n);
    m.test_conditions.emplace(m.file, def, snapshots_per_chunk(m.spec.config, def.row_shape), 0,
                              Filter::kShuffleDeflate, m.temp_path + ": ");
    name_metrics(m.test_conditions->id(), condition_test_columns(), w);
    h5::write_attr(m.test_conditions->id(), "dims",
                   std::vector<std::string>{"snapshot", "condition", "metric"}, w);
    m.label(m.test_conditions->id(), {"snapshot", "condition", "condition_metric"}, w);
  }
  ILGM_DEMAND(m.conditions_evaluated == n, w + ": the number of conditions changed during the run");
  m.condition_rows.clear();
  for (const auto& c : t.conditions) {
    const std::vector<double> r = condition_test_row(c);
    m.condition_rows.insert(m.condition_rows.end(), r.begin(), r.end());
  }
  m.test_conditions->append(m.condition_rows.data());
}

void RunFileWriter::on_snapshot(const learn::WeightSnapshot& s) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  m.check_open();
  if (!m.output.write_weights) return;
  const std::string w = m.temp_path + ": /weights";
  if (!m.weights_shaped) {
    // The first snapshot fixes which matrices exist and their shapes.
    for (auto& wt : m.weights) {
      const Eigen::MatrixXd& matrix = s.*(wt.matrix);
      wt.rows = matrix.rows();
      wt.cols = matrix.cols();
      if (matrix.size() == 0) continue;
      const layout::ColumnDef def =
          layout::weight_column(wt.name, wt.post_layer, wt.pre_layer, static_cast<hsize_t>(wt.rows),
                                static_cast<hsize_t>(wt.cols));
      wt.column.emplace(m.weights_group, def, snapshots_per_chunk(m.spec.config, def.row_shape),
                        m.output.weights_compression, Filter::kDeflate, w);
      h5::write_attr(wt.column->id(), "post_layer", wt.post_layer, w);
      h5::write_attr(wt.column->id(), "pre_layer", wt.pre_layer, w);
      m.label(wt.column->id(),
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
    if (!wt.column) continue;
    m.row_major = matrix;  // Eigen is column-major; the dataset is [post, pre] row-major
    wt.column->append(m.row_major.data());
  }
  m.weight_attempt->append(&s.attempt);
}

void RunFileWriter::on_attempt(const learn::AttemptRecord& r) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  m.check_open();
  ILGM_DEMAND(!m.attempts.empty(),
              m.temp_path + ": attempt record received but record_attempts is false");
  // In layout::attempt_columns() order, each in its column's memory type.
  const auto outcome = static_cast<std::int8_t>(r.outcome);
  const auto grasp = static_cast<std::int8_t>(r.grasp_type);
  const std::array<const void*, 10> values{&r.attempt, &r.condition, &r.h_unit,   &r.v_unit,
                                           &r.r_unit,  &outcome,     &r.E,        &r.reward,
                                           &r.n_contacts, &grasp};
  for (std::size_t i = 0; i < values.size(); ++i) m.attempts[i].append(values[i]);
}

void RunFileWriter::on_posture(const learn::PostureSample& p) {
  auto lock = h5::enter();
  Impl& m = *impl_;
  m.check_open();
  std::array<double, kPostureFirstJoint + sim::kNumJoints> row{
      static_cast<double>(p.attempt),
      static_cast<double>(p.condition),
      p.placement.tilt_rad,
      p.placement.azimuth_rad,
      p.placement.elevation_rad,
      p.placement.distance_mu,
      p.E,
      static_cast<double>(static_cast<std::int8_t>(p.grasp_type))};
  for (int j = 0; j < sim::kNumJoints; ++j) row[kPostureFirstJoint + j] = p.joints[j];
  ILGM_DEMAND(row.size() == posture_columns().size(), "posture row with the wrong column count");
  m.postures->append(row.data());
  if (!m.arm) m.arm.emplace(m.spec.config);
  const sim::ArmFrames frames = sim::arm_frames(*m.arm, p.joints);
  sim::HandPose hand;
  sim::compute_hand_pose(*m.arm, frames, p.joints, hand);  // on these frames, not new ones
  std::array<double, kPostureSegments * 6> ends{};
  auto put = [&](int segment, const sim::Vec3& from, const sim::Vec3& to) {
    for (int k = 0; k < 3; ++k) {
      ends[static_cast<std::size_t>(segment * 6 + k)] = from[k];
      ends[static_cast<std::size_t>(segment * 6 + 3 + k)] = to[k];
    }
  };
  put(0, sim::Vec3::Zero(), frames.p_elbow_W);  // the shoulder is the world's origin
  put(1, frames.p_elbow_W, frames.p_wrist_W);
  for (int i = 0; i < sim::kNumSegments; ++i) {
    put(2 + i, hand.segments[static_cast<std::size_t>(i)].p_start_W,
        hand.segments[static_cast<std::size_t>(i)].p_end_W);
  }
  m.posture_segments->append(ends.data());
}

void RunFileWriter::finish(const RunTimes& times) {
  const std::vector<PublishFailure> failures = publish_run_files({close(times)});
  if (!failures.empty()) throw RunError(failures.front().reason);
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
  m.file.close(w);
  m.state = Impl::State::kFinished;  // the temporary is the caller's now
  return ClosedRunFile{m.spec.key,    m.temp_path, m.final_path, m.record_path, m.failure_path,
                       m.results_dir, {}};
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
  std::vector<std::string> sha256(files.size());  ///< of each file, as recorded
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
      sha256[i] = r.digest.sha256;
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
  // without its file, which vouches for nothing); 3. the subfolders, once each.
  std::vector<std::string> dirs;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!ok[i]) continue;
    const ClosedRunFile& f = files[i];
    try {
      ensure_run_dir(parent_dir(f.final_path));
      rename_path(record_temp[i], f.record_path);
      rename_path(f.temp_path, f.final_path);
    } catch (const std::exception& e) {
      fail(i, e.what());
      continue;
    }
    std::error_code ec;
    fs::remove(f.failure_path, ec);  // a stale failure record must not outlive a success
    // Its bytes are those just hashed for the record: the next status need not hash them.
    if (!f.results_dir.empty()) note_verified(f.results_dir, f.key, f.final_path, sha256[i]);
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
  // Handles close without checks here: the file is deleted whatever they report.
  m.curve.reset();
  m.test.reset();
  m.postures.reset();
  m.posture_segments.reset();
  m.test_conditions.reset();
  m.weight_attempt.reset();
  m.attempts.clear();
  m.weights.clear();
  m.scales.clear();
  m.weights_group.reset();
  m.file.reset();
  std::error_code ec;
  fs::remove(m.temp_path, ec);
  m.state = Impl::State::kClosed;
}

// ---- failure records -------------------------------------------------------------------------

void write_failure(const std::string& results_dir, const RunSpec& spec, const std::string& reason) {
  const std::string path = run_failure_path(results_dir, spec.key);
  const std::string workspace = run_workspace(results_dir);
  ensure_run_dir(run_dir(results_dir, spec.key));
  nlohmann::json j;
  j["key"] = spec.key;
  j["replicate"] = spec.replicate;
  j["seed"] = spec.seed;
  j["reason"] = reason;
  j["time"] = iso8601_utc(std::chrono::system_clock::now());
  publish_file(workspace, path, j.dump(2) + "\n");
}

std::optional<FailureRecord> read_failure(const std::string& results_dir, const std::string& key) {
  const std::string path = found_run_path(run_failure_path(results_dir, key));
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
