// Helpers of the storage tests: temporary directories, synthetic runs, and an independent
// reader written directly on the HDF5 C API (not on the code under test).
#pragma once

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/core/hash.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/store/run_file.hpp"
#include "ilgm/sweep/run_spec.hpp"
#include "ilgm/learn/results.hpp"

namespace ilgm::engine::testing {

namespace fs = std::filesystem;

/// A fresh directory removed at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("ilgm_store_" + tag + "_" + std::to_string(::getpid()) + "_" +
             (info != nullptr ? std::string(info->name()) : std::string("x")));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    if (std::getenv("ILGM_KEEP_TEST_DIRS") != nullptr) return;  // for looking at a failure
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

/// A run of `config` with a key derived from the configuration and the replicate.
inline RunSpec make_spec(const Config& config, std::int64_t replicate,
                         std::map<std::string, Value> varied = {}) {
  RunSpec spec;
  spec.config = config;
  spec.config_json = canonical_json(config);
  spec.config_hash = sha256_u64(spec.config_json);
  spec.replicate = replicate;
  spec.key = sha256_hex(spec.config_json + "#" + std::to_string(replicate)).substr(0, 20);
  spec.seed = derive_seed({0x1234, spec.config_hash, static_cast<std::uint64_t>(replicate)});
  spec.varied = std::move(varied);
  return spec;
}

/// Everything a learner would report for one run, made up from a generator.
struct SyntheticRun {
  std::vector<learn::BlockStats> blocks;
  std::vector<learn::TestPoint> tests;
  std::vector<learn::WeightSnapshot> snapshots;
  std::vector<learn::AttemptRecord> attempts;
  std::vector<learn::PostureSample> postures;
};

/// Matrix sizes [post x pre] of the five connections; 0 x 0 means "absent".
struct Shapes {
  Eigen::Index A = 1, H = 6, V = 4, R = 5;
  bool has_R = true;
  int conditions = 3;  ///< per test point (learn::TestPoint::conditions)
};

inline Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = rng.normal();
  }
  return m;
}

inline SyntheticRun synthesize(const Config& config, std::uint64_t seed, const Shapes& shapes = {},
                               std::int64_t n_postures = 5) {
  Rng rng(seed);
  SyntheticRun run;
  const std::int64_t total = config.MAXBABBLE;
  for (std::int64_t first = 0, b = 0; first < total; first += config.curve_block, ++b) {
    learn::BlockStats s;
    s.block = b;
    s.first_attempt = first;
    s.attempts = std::min<std::int64_t>(config.curve_block, total - first);
    s.successes = rng.uniform_int(static_cast<std::uint32_t>(s.attempts + 1));
    s.success_rate = static_cast<double>(s.successes) / static_cast<double>(s.attempts);
    s.mean_reward = rng.uniform(-0.1, 1.5);
    s.mean_E = (b == 1) ? std::nan("") : rng.uniform(0.0, 2.0);  // a block without any E
    s.reach1_failures = rng.uniform_int(5);
    s.no_contact = rng.uniform_int(7);
    s.hand_in_object = rng.uniform_int(4);
    for (auto& g : s.grasp_counts) g = rng.uniform_int(3);
    run.blocks.push_back(s);
  }
  for (std::int64_t a = 0; a <= total; a += config.snapshot_every) {
    learn::TestPoint t;
    t.attempt = a;
    t.trials = config.test_attempts;
    t.successes = rng.uniform_int(static_cast<std::uint32_t>(t.trials + 1));
    t.success_rate = static_cast<double>(t.successes) / static_cast<double>(t.trials);
    t.mean_E = rng.uniform(0.0, 2.0);
    for (auto& g : t.grasp_counts) g = rng.uniform_int(4);
    t.offgrid_trials = config.test_attempts;
    t.offgrid_successes = rng.uniform_int(static_cast<std::uint32_t>(t.offgrid_trials + 1));
    t.offgrid_success_rate =
        static_cast<double>(t.offgrid_successes) / static_cast<double>(t.offgrid_trials);
    for (int c = 0; c < shapes.conditions; ++c) {  // a few conditions, the last off the grid
      learn::ConditionResult r;
      r.on_grid = c + 1 < shapes.conditions;
      r.placement.tilt_rad = 0.1 * c;
      r.grid_position = {c - (r.on_grid ? 0.0 : 0.5), 0.0, 0.0};
      r.trials = rng.uniform_int(20) + 1;
      r.successes = rng.uniform_int(static_cast<std::uint32_t>(r.trials + 1));
      r.success_rate = static_cast<double>(r.successes) / static_cast<double>(r.trials);
      r.mean_E = rng.uniform(0.0, 2.0);
      for (auto& o : r.outcomes) o = rng.uniform_int(3);
      for (auto& g : r.grasp_counts) g = rng.uniform_int(3);
      r.modes.h_mode.azimuth_rad = rng.uniform(-0.5, 1.5);
      r.modes.r_mean.bank_rad = shapes.has_R ? rng.uniform(-3.0, 0.2) : std::nan("");
      t.conditions.push_back(r);
    }
    run.tests.push_back(t);

    learn::WeightSnapshot w;
    w.attempt = a;
    w.W_AH = random_matrix(shapes.H, shapes.A, rng);
    w.W_AV = random_matrix(shapes.V, shapes.A, rng);
    if (shapes.has_R) {
      w.W_AR = random_matrix(shapes.R, shapes.A, rng);
      w.W_HR = random_matrix(shapes.R, shapes.H, rng);
      w.W_VR = random_matrix(shapes.R, shapes.V, rng);
    }
    run.snapshots.push_back(std::move(w));
  }
  if (config.record_attempts) {
    for (std::int64_t a = 0; a < total; ++a) {
      learn::AttemptRecord r;
      r.attempt = a;
      r.condition = static_cast<std::int32_t>(rng.uniform_int(3));
      r.h_unit = static_cast<std::int32_t>(rng.uniform_int(static_cast<std::uint32_t>(shapes.H)));
      r.v_unit = static_cast<std::int32_t>(rng.uniform_int(static_cast<std::uint32_t>(shapes.V)));
      r.r_unit =
          shapes.has_R
              ? static_cast<std::int32_t>(rng.uniform_int(static_cast<std::uint32_t>(shapes.R)))
              : -1;
      r.outcome = static_cast<sim::Outcome>(rng.uniform_int(sim::kNumOutcomes));
      r.E = r.outcome == sim::Outcome::kReach1Failed ? std::nan("") : rng.uniform(0.0, 3.0);
      r.reward = rng.uniform(-1.0, 1.5);
      r.n_contacts = static_cast<std::int32_t>(rng.uniform_int(8));
      r.grasp_type = r.outcome == sim::Outcome::kSuccess
                         ? static_cast<sim::GraspType>(rng.uniform_int(sim::kNumGraspTypes))
                         : sim::GraspType::kNone;
      run.attempts.push_back(r);
    }
  }
  for (std::int64_t p = 0; p < n_postures; ++p) {
    learn::PostureSample s;
    s.attempt = 10 * p + 3;
    s.condition = static_cast<std::int32_t>(p % 2);
    s.placement.tilt_rad = rng.uniform(0.0, 1.5);
    s.placement.azimuth_rad = rng.uniform(-0.7, 0.7);
    s.placement.elevation_rad = rng.uniform(-0.7, 0.7);
    s.placement.distance_mu = rng.uniform(700.0, 1300.0);
    for (int j = 0; j < sim::kNumJoints; ++j) s.joints[j] = rng.uniform(-1.0, 1.0);
    s.E = rng.uniform(0.0, 0.75);
    s.grasp_type = static_cast<sim::GraspType>(rng.uniform_int(sim::kNumGraspTypes));
    run.postures.push_back(s);
  }
  return run;
}

/// Feeds `run` to `writer` in the order a learner would: snapshots and tests when their attempt
/// is reached, each attempt's record, each block when its last attempt is done, postures last.
inline void feed(learn::ResultSink& writer, const SyntheticRun& run) {
  const std::int64_t total =
      run.blocks.empty() ? 0 : run.blocks.back().first_attempt + run.blocks.back().attempts;
  std::size_t test = 0, block = 0, attempt = 0;
  for (std::int64_t a = 0; a <= total; ++a) {
    for (; test < run.tests.size() && run.tests[test].attempt == a; ++test) {
      writer.on_test(run.tests[test]);
      writer.on_snapshot(run.snapshots[test]);
    }
    if (a == total) break;
    if (attempt < run.attempts.size() && run.attempts[attempt].attempt == a) {
      writer.on_attempt(run.attempts[attempt++]);
    }
    for (; block < run.blocks.size() &&
           run.blocks[block].first_attempt + run.blocks[block].attempts == a + 1;
         ++block) {
      writer.on_block(run.blocks[block]);
    }
  }
  for (const auto& p : run.postures) writer.on_posture(p);
}

inline RunTimes times_at(std::int64_t unix_seconds, double wall) {
  RunTimes t;
  t.start = std::chrono::system_clock::time_point(std::chrono::seconds(unix_seconds));
  t.end = t.start + std::chrono::milliseconds(static_cast<std::int64_t>(wall * 1000));
  t.wall_time_s = wall;
  return t;
}

/// Writes and publishes one run file; returns its path.
inline std::string write_run(const std::string& dir, const RunSpec& spec, const SyntheticRun& run,
                             const OutputSettings& output = {}, const std::string& sweep = "test",
                             std::int64_t start = 1700000000) {
  RunFileWriter writer(dir, spec, sweep, output);
  feed(writer, run);
  writer.finish(times_at(start, 1.25));
  return writer.path();
}

// ---- an independent reader ---------------------------------------------------------------------

/// Closes an HDF5 id with the given function at scope exit.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Id() {
    if (id >= 0) close(id);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id; }
};

inline hid_t open_ro(const std::string& path) {
  return H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
}

inline std::vector<hsize_t> dims_of(hid_t file, const std::string& dataset) {
  Id d(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (d.id < 0) return {};
  Id s(H5Dget_space(d), H5Sclose);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  return dims;
}

/// Reads a whole dataset converted to T (native type `mem`).
template <class T>
std::vector<T> read_all(hid_t file, const std::string& dataset, hid_t mem) {
  Id d(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  EXPECT_GE(d.id, 0) << dataset;
  if (d.id < 0) return {};
  Id s(H5Dget_space(d), H5Sclose);
  std::vector<T> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  if (!v.empty()) {
    EXPECT_GE(H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0) << dataset;
  }
  return v;
}
inline std::vector<double> read_f64(hid_t f, const std::string& d) {
  return read_all<double>(f, d, H5T_NATIVE_DOUBLE);
}
inline std::vector<std::int64_t> read_i64(hid_t f, const std::string& d) {
  return read_all<std::int64_t>(f, d, H5T_NATIVE_INT64);
}
inline std::vector<std::int32_t> read_i32(hid_t f, const std::string& d) {
  return read_all<std::int32_t>(f, d, H5T_NATIVE_INT32);
}
/// Enum (int8-based) datasets read as their integer codes (HDF5 converts no enum to integer, so
/// the dataset's own type is the memory type).
inline std::vector<std::int8_t> read_codes(hid_t f, const std::string& dataset) {
  Id d(H5Dopen2(f, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  Id t(H5Dget_type(d), H5Tclose);
  EXPECT_EQ(H5Tget_class(t), H5T_ENUM) << dataset;
  EXPECT_EQ(H5Tget_size(t), 1u) << dataset;
  return read_all<std::int8_t>(f, dataset, t);
}
/// Names of the members of an enum dataset's type, by code.
inline std::map<int, std::string> enum_members(hid_t f, const std::string& dataset) {
  Id d(H5Dopen2(f, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  Id t(H5Dget_type(d), H5Tclose);
  std::map<int, std::string> members;
  for (int i = 0; i < H5Tget_nmembers(t); ++i) {
    std::int8_t v = 0;
    H5Tget_member_value(t, static_cast<unsigned>(i), &v);
    char* name = H5Tget_member_name(t, static_cast<unsigned>(i));
    members[v] = name;
    H5free_memory(name);
  }
  return members;
}
inline std::vector<std::string> read_strings(hid_t f, const std::string& dataset) {
  Id d(H5Dopen2(f, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  Id s(H5Dget_space(d), H5Sclose);
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  std::vector<char*> raw(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  std::vector<std::string> out;
  if (raw.empty()) return out;
  EXPECT_GE(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()), 0) << dataset;
  for (char* r : raw) out.emplace_back(r != nullptr ? r : "");
  H5Dvlen_reclaim(t, s, H5P_DEFAULT, raw.data());
  return out;
}

/// Reads attribute `name` of object `object` converted to T (numeric) — count elements.
template <class T>
std::vector<T> attr_values(hid_t file, const std::string& object, const std::string& name,
                           hid_t mem) {
  // Open the object first: through an external link, H5Aopen_by_name alone does not keep the
  // target file open (HDF5 1.10 then reads another attribute).
  Id o(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose);
  Id a(H5Aopen(o, name.c_str(), H5P_DEFAULT), H5Aclose);
  EXPECT_GE(a.id, 0) << object << "@" << name;
  if (a.id < 0) return {};
  Id s(H5Aget_space(a), H5Sclose);
  std::vector<T> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  EXPECT_GE(H5Aread(a, mem, v.data()), 0);
  return v;
}
inline std::vector<std::string> attr_strings(hid_t file, const std::string& object,
                                             const std::string& name) {
  // Open the object first: through an external link, H5Aopen_by_name alone does not keep the
  // target file open (HDF5 1.10 then reads another attribute).
  Id o(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose);
  Id a(H5Aopen(o, name.c_str(), H5P_DEFAULT), H5Aclose);
  EXPECT_GE(a.id, 0) << object << "@" << name;
  if (a.id < 0) return {};
  Id s(H5Aget_space(a), H5Sclose);
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  std::vector<char*> raw(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  EXPECT_GE(H5Aread(a, t, raw.data()), 0);
  std::vector<std::string> out;
  for (char* r : raw) out.emplace_back(r != nullptr ? r : "");
  H5Dvlen_reclaim(t, s, H5P_DEFAULT, raw.data());
  return out;
}
inline std::string attr_string(hid_t f, const std::string& object, const std::string& name) {
  const auto v = attr_strings(f, object, name);
  return v.size() == 1 ? v[0] : std::string("<not a scalar>");
}
/// An int8-enum attribute (bool) read with its own type.
inline std::int8_t attr_code(hid_t file, const std::string& object, const std::string& name) {
  // Open the object first: through an external link, H5Aopen_by_name alone does not keep the
  // target file open (HDF5 1.10 then reads another attribute).
  Id o(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose);
  Id a(H5Aopen(o, name.c_str(), H5P_DEFAULT), H5Aclose);
  Id t(H5Aget_type(a), H5Tclose);
  EXPECT_EQ(H5Tget_class(t), H5T_ENUM) << object << "@" << name;
  std::int8_t v = -1;
  EXPECT_GE(H5Aread(a, t, &v), 0);
  return v;
}
inline std::int64_t attr_i64(hid_t f, const std::string& object, const std::string& name) {
  const auto v = attr_values<std::int64_t>(f, object, name, H5T_NATIVE_INT64);
  return v.size() == 1 ? v[0] : -999;
}

/// Column `metric` of a small table (`/curve`, `/test`, `/postures`: float64 [row, metric], the
/// column found by name in the attribute `metrics`).
inline std::vector<double> table_f64(hid_t f, const std::string& table, const std::string& metric) {
  const auto metrics = attr_strings(f, table, "metrics");
  const auto it = std::find(metrics.begin(), metrics.end(), metric);
  EXPECT_NE(it, metrics.end()) << table << " has no column " << metric;
  if (it == metrics.end()) return {};
  const auto dims = dims_of(f, table);
  EXPECT_EQ(dims.size(), 2u) << table;
  if (dims.size() != 2 || dims[1] != metrics.size()) {
    ADD_FAILURE() << table << ": width differs from its metrics attribute";
    return {};
  }
  const auto all = read_f64(f, table);
  const auto c = static_cast<std::size_t>(it - metrics.begin());
  std::vector<double> column;
  for (std::size_t r = 0; r < dims[0]; ++r) column.push_back(all[r * dims[1] + c]);
  return column;
}
/// An integer column of a small table: every value must be an exact integer.
inline std::vector<std::int64_t> table_i64(hid_t f, const std::string& table,
                                           const std::string& metric) {
  std::vector<std::int64_t> out;
  for (double v : table_f64(f, table, metric)) {
    EXPECT_EQ(v, std::floor(v)) << table << ":" << metric << " holds a non-integer " << v;
    out.push_back(static_cast<std::int64_t>(v));
  }
  return out;
}

/// Runs a shell command; returns (exit status, stdout).
inline std::pair<int, std::string> run_command(const std::string& command) {
  std::string output;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {-1, ""};
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

inline bool have_command(const std::string& name) {
  return run_command("command -v " + name + " >/dev/null").first == 0;
}

/// Leaves the claim of a process that is gone for run `key` (what a SIGKILL leaves behind).
inline void write_stale_claim(const std::string& dir, const std::string& key) {
  ProcessId gone = this_process();
  gone.pid = 0x3fffffff;  // above the kernel's pid_max: no such process
  std::filesystem::create_directories(run_dir(dir, key));
  std::ofstream(run_claim_path(dir, key))
      << "{\"owner\":" << process_json(gone) << ",\"since\":\"2026-01-01T00:00:00.000Z\"}\n";
}

/// NaN-aware equality of doubles (bitwise-equal values or both NaN).
inline bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace ilgm::engine::testing
