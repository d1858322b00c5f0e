// Run files: every record and attribute round-trips; standard tools read the file; no
// interrupted, foreign or damaged file is ever taken for complete; content hashes see data and
// nothing else; failure records.
#include <fcl/config.h>
#include <gtest/gtest.h>
#include <Eigen/Core>


#include <algorithm>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "ilgm/build_info.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/sim/kinematics.hpp"
#include "skip_or_fail.hpp"
#include "flat_layout.hpp"
#include "store_test_util.hpp"

namespace ilgm::engine {
namespace {

using namespace ilgm::engine::testing;

Config small_config() {
  Config c = preset("SE1b");
  c.MAXBABBLE = 950;  // 10 blocks, the last one shorter
  c.curve_block = 100;
  c.snapshot_every = 250;
  c.test_attempts = 40;
  c.record_attempts = true;
  return c;
}

/// `/config` holds exactly one typed attribute per key of `config`, with its value, and its
/// description (read with the HDF5 C API, not with the code under test).
void expect_config_attributes(hid_t f, const Config& config) {
  for (const auto& k : config_keys()) {
    SCOPED_TRACE(k.name);
    const Value v = k.get(config);
    switch (k.type) {
      case ValueType::Bool:
        EXPECT_EQ(attr_code(f, "/config", k.name), std::get<bool>(v) ? 1 : 0);
        break;
      case ValueType::Int:
        EXPECT_EQ(attr_i64(f, "/config", k.name), std::get<std::int64_t>(v));
        break;
      case ValueType::Real:
        EXPECT_EQ(attr_values<double>(f, "/config", k.name, H5T_NATIVE_DOUBLE),
                  std::vector<double>{std::get<double>(v)});
        break;
      case ValueType::String:
        EXPECT_EQ(attr_string(f, "/config", k.name), std::get<std::string>(v));
        break;
      case ValueType::RealList:
        EXPECT_EQ(attr_values<double>(f, "/config", k.name, H5T_NATIVE_DOUBLE),
                  std::get<std::vector<double>>(v));
        break;
    }
  }
  H5O_info_t info;
  ASSERT_GE(H5Oget_info_by_name2(f, "/config", &info, H5O_INFO_NUM_ATTRS, H5P_DEFAULT), 0);
  EXPECT_EQ(info.num_attrs, config_keys().size() + 1);  // + description
  EXPECT_FALSE(attr_string(f, "/config", "description").empty());
}

// ---- round trip --------------------------------------------------------------------------------

TEST(RunFile, EveryRecordAndAttributeRoundTrips) {
  TempDir dir("rt");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 3);
  const Shapes shapes;
  const SyntheticRun run = synthesize(config, 99, shapes);
  const std::string path = write_run(dir.str(), spec, run, {}, "my-sweep");

  EXPECT_EQ(path, (dir.path() / "runs" / spec.key.substr(0, 2) / (spec.key + ".h5")).string());
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  Id f(open_ro(path), H5Fclose);
  ASSERT_GE(f.id, 0);
  // identity
  EXPECT_EQ(attr_string(f, "/", "format"), "ilgm-run");
  EXPECT_EQ(attr_i64(f, "/", "format_version"), kRunFormatVersion);
  EXPECT_EQ(attr_string(f, "/", "key"), spec.key);
  EXPECT_EQ(attr_string(f, "/", "sweep"), "my-sweep");
  EXPECT_EQ(attr_values<std::uint64_t>(f, "/", "seed", H5T_NATIVE_UINT64).at(0), spec.seed);
  EXPECT_EQ(attr_values<std::uint64_t>(f, "/", "config_hash", H5T_NATIVE_UINT64).at(0),
            spec.config_hash);
  EXPECT_EQ(attr_i64(f, "/", "replicate"), 3);
  EXPECT_EQ(attr_i64(f, "/", "complete"), 1);

  // configuration: JSON and one typed attribute per key
  EXPECT_EQ(read_strings(f, "/config_json").at(0), spec.config_json);
  expect_config_attributes(f, config);
  EXPECT_EQ(config_from_json(read_strings(f, "/config_json").at(0), {}).Randomness,
            config.Randomness);

  // provenance
  EXPECT_EQ(attr_string(f, "/provenance", "engine_version"), build_info::kVersion);
  EXPECT_EQ(attr_string(f, "/provenance", "git_commit"), build_info::kGitCommit);
  EXPECT_EQ(attr_i64(f, "/provenance", "git_dirty"), build_info::kGitDirty);
  EXPECT_EQ(attr_string(f, "/provenance", "compiler"), build_info::kCompiler);
  EXPECT_EQ(attr_string(f, "/provenance", "fcl_version"), FCL_VERSION);
  EXPECT_EQ(attr_string(f, "/provenance", "eigen_version"),
            std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                std::to_string(EIGEN_MINOR_VERSION));
  unsigned major, minor, release;
  H5get_libversion(&major, &minor, &release);
  EXPECT_EQ(attr_string(f, "/provenance", "hdf5_version"),
            std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release));
  EXPECT_FALSE(attr_string(f, "/provenance", "host").empty());
  EXPECT_EQ(attr_string(f, "/provenance", "start_time"), "2023-11-14T22:13:20.000Z");  // 1.7e9 s
  EXPECT_EQ(attr_string(f, "/provenance", "end_time"), "2023-11-14T22:13:21.250Z");
  EXPECT_EQ(attr_values<double>(f, "/provenance", "wall_time_s", H5T_NATIVE_DOUBLE).at(0), 1.25);

  // learning curve
  const std::size_t nb = run.blocks.size();
  ASSERT_EQ(nb, 10u);
  EXPECT_EQ(attr_i64(f, "/curve", "curve_block"), 100);
  EXPECT_EQ(dims_of(f, "/curve"), (std::vector<hsize_t>{nb, curve_columns().size()}));
  auto i64_col = [&](const std::string& name) { return table_i64(f, "/curve", name); };
  auto f64_col = [&](const std::string& name) { return table_f64(f, "/curve", name); };
  const auto block = i64_col("block"), first = i64_col("first_attempt"),
             attempts = i64_col("attempts"), successes = i64_col("successes"),
             reach1 = i64_col("reach1_failures"), no_contact = i64_col("no_contact"),
             inside = i64_col("hand_in_object"),
             power = i64_col("grasp_power"), precision = i64_col("grasp_precision"),
             side = i64_col("grasp_side"), other = i64_col("grasp_other");
  const auto rate = f64_col("success_rate"), reward = f64_col("mean_reward"), E = f64_col("mean_E");
  ASSERT_EQ(block.size(), nb);
  for (std::size_t i = 0; i < nb; ++i) {
    const auto& b = run.blocks[i];
    EXPECT_EQ(block[i], b.block);
    EXPECT_EQ(first[i], b.first_attempt);
    EXPECT_EQ(attempts[i], b.attempts);
    EXPECT_EQ(successes[i], b.successes);
    EXPECT_EQ(rate[i], b.success_rate);
    EXPECT_EQ(reward[i], b.mean_reward);
    EXPECT_TRUE(same(E[i], b.mean_E)) << i;
    EXPECT_EQ(reach1[i], b.reach1_failures);
    EXPECT_EQ(no_contact[i], b.no_contact);
    EXPECT_EQ(inside[i], b.hand_in_object);
    EXPECT_EQ(power[i], b.grasp_counts[0]);
    EXPECT_EQ(precision[i], b.grasp_counts[1]);
    EXPECT_EQ(side[i], b.grasp_counts[2]);
    EXPECT_EQ(other[i], b.grasp_counts[3]);
  }
  EXPECT_EQ(attempts.back(), 50);
  EXPECT_TRUE(std::isnan(E[1]));

  // test curve
  const std::size_t nt = run.tests.size();
  ASSERT_EQ(nt, 4u);
  EXPECT_EQ(attr_i64(f, "/test", "test_attempts"), 40);
  const auto t_attempt = table_i64(f, "/test", "attempt"),
             t_trials = table_i64(f, "/test", "trials"),
             t_succ = table_i64(f, "/test", "successes"),
             t_side = table_i64(f, "/test", "grasp_side");
  const auto t_rate = table_f64(f, "/test", "success_rate"), t_E = table_f64(f, "/test", "mean_E");
  ASSERT_EQ(t_attempt.size(), nt);
  for (std::size_t i = 0; i < nt; ++i) {
    EXPECT_EQ(t_attempt[i], run.tests[i].attempt);
    EXPECT_EQ(t_trials[i], run.tests[i].trials);
    EXPECT_EQ(t_succ[i], run.tests[i].successes);
    EXPECT_EQ(t_rate[i], run.tests[i].success_rate);
    EXPECT_EQ(t_E[i], run.tests[i].mean_E);
    EXPECT_EQ(t_side[i], run.tests[i].grasp_counts[2]);
  }

  // off-grid totals and test mode per condition
  const auto t_off = table_i64(f, "/test", "offgrid_successes");
  const auto t_off_rate = table_f64(f, "/test", "offgrid_success_rate");
  for (std::size_t i = 0; i < nt; ++i) {
    EXPECT_EQ(t_off[i], run.tests[i].offgrid_successes);
    EXPECT_EQ(t_off_rate[i], run.tests[i].offgrid_success_rate);
  }
  const std::size_t nc = run.tests[0].conditions.size();
  ASSERT_EQ(nc, 3u);
  EXPECT_EQ(dims_of(f, "/conditions"), (std::vector<hsize_t>{nc, condition_columns().size()}));
  EXPECT_EQ(attr_strings(f, "/conditions", "dims"),
            (std::vector<std::string>{"condition", "field"}));
  const auto fields = read_f64(f, "/conditions");
  for (std::size_t c = 0; c < nc; ++c) {
    const std::vector<double> want = condition_row(run.tests[0].conditions[c]);
    for (std::size_t k = 0; k < want.size(); ++k) EXPECT_EQ(fields[c * want.size() + k], want[k]);
  }
  EXPECT_EQ(table_i64(f, "/conditions", "on_grid"), (std::vector<std::int64_t>{1, 1, 0}));
  const std::size_t nm = condition_test_columns().size();
  EXPECT_EQ(dims_of(f, "/test_conditions"), (std::vector<hsize_t>{nt, nc, nm}));
  EXPECT_EQ(attr_strings(f, "/test_conditions", "dims"),
            (std::vector<std::string>{"snapshot", "condition", "metric"}));
  const auto per_condition = read_f64(f, "/test_conditions");
  for (std::size_t i = 0; i < nt; ++i) {
    for (std::size_t c = 0; c < nc; ++c) {
      const std::vector<double> want = condition_test_row(run.tests[i].conditions[c]);
      ASSERT_EQ(want.size(), nm);
      for (std::size_t m = 0; m < nm; ++m) {
        ASSERT_TRUE(same(per_condition[(i * nc + c) * nm + m], want[m]))
            << "snapshot " << i << " condition " << c << " metric " << m;
      }
    }
  }

  // weights [snapshot, post, pre]
  EXPECT_EQ(read_i64(f, "/weights/attempt"), (std::vector<std::int64_t>{0, 250, 500, 750}));
  const std::vector<std::pair<std::string, Eigen::MatrixXd learn::WeightSnapshot::*>> matrices{
      {"W_AH", &learn::WeightSnapshot::W_AH},
      {"W_AV", &learn::WeightSnapshot::W_AV},
      {"W_AR", &learn::WeightSnapshot::W_AR},
      {"W_HR", &learn::WeightSnapshot::W_HR},
      {"W_VR", &learn::WeightSnapshot::W_VR}};
  for (const auto& [name, member] : matrices) {
    SCOPED_TRACE(name);
    const Eigen::MatrixXd& m0 = run.snapshots[0].*member;
    EXPECT_EQ(dims_of(f, "/weights/" + name),
              (std::vector<hsize_t>{nt, static_cast<hsize_t>(m0.rows()),
                                    static_cast<hsize_t>(m0.cols())}));
    const auto values = read_f64(f, "/weights/" + name);
    std::size_t k = 0;
    for (std::size_t s = 0; s < nt; ++s) {
      const Eigen::MatrixXd& m = run.snapshots[s].*member;
      for (Eigen::Index i = 0; i < m.rows(); ++i) {
        for (Eigen::Index j = 0; j < m.cols(); ++j) ASSERT_EQ(values[k++], m(i, j));
      }
    }
  }
  EXPECT_EQ(attr_string(f, "/weights/W_HR", "post_layer"), "R");
  EXPECT_EQ(attr_string(f, "/weights/W_HR", "pre_layer"), "H");

  // the per-attempt table
  const auto a_attempt = read_i64(f, "/attempts/attempt");
  const auto a_cond = read_i32(f, "/attempts/condition"), a_h = read_i32(f, "/attempts/h_unit"),
             a_v = read_i32(f, "/attempts/v_unit"), a_r = read_i32(f, "/attempts/r_unit"),
             a_nc = read_i32(f, "/attempts/n_contacts");
  const auto a_out = read_codes(f, "/attempts/outcome"),
             a_gt = read_codes(f, "/attempts/grasp_type");
  const auto a_E = read_f64(f, "/attempts/E"), a_rw = read_f64(f, "/attempts/reward");
  ASSERT_EQ(a_attempt.size(), run.attempts.size());
  ASSERT_EQ(a_attempt.size(), 950u);
  for (std::size_t i = 0; i < run.attempts.size(); ++i) {
    const auto& r = run.attempts[i];
    ASSERT_EQ(a_attempt[i], r.attempt);
    ASSERT_EQ(a_cond[i], r.condition);
    ASSERT_EQ(a_h[i], r.h_unit);
    ASSERT_EQ(a_v[i], r.v_unit);
    ASSERT_EQ(a_r[i], r.r_unit);
    ASSERT_EQ(a_out[i], static_cast<std::int8_t>(r.outcome));
    ASSERT_TRUE(same(a_E[i], r.E));
    ASSERT_EQ(a_rw[i], r.reward);
    ASSERT_EQ(a_nc[i], r.n_contacts);
    ASSERT_EQ(a_gt[i], static_cast<std::int8_t>(r.grasp_type));
  }
  const auto outcome_names = enum_members(f, "/attempts/outcome");
  for (int o = 0; o < sim::kNumOutcomes; ++o) {
    EXPECT_EQ(outcome_names.at(o), sim::outcome_name(static_cast<sim::Outcome>(o)));
  }
  EXPECT_EQ(enum_members(f, "/attempts/grasp_type").at(-1), "none");

  // postures
  const auto p_attempt = table_i64(f, "/postures", "attempt"),
             p_cond = table_i64(f, "/postures", "condition"),
             p_gt = table_i64(f, "/postures", "grasp_type");
  const auto p_tilt = table_f64(f, "/postures", "object_tilt"),
             p_az = table_f64(f, "/postures", "object_azimuth"),
             p_el = table_f64(f, "/postures", "object_elevation"),
             p_dist = table_f64(f, "/postures", "object_distance"),
             p_E = table_f64(f, "/postures", "E");
  ASSERT_EQ(p_attempt.size(), run.postures.size());
  EXPECT_EQ(dims_of(f, "/postures"),
            (std::vector<hsize_t>{run.postures.size(), kPostureFirstJoint + sim::kNumJoints}));
  EXPECT_EQ(attr_strings(f, "/postures", "joint_names"), joint_names());
  for (std::size_t i = 0; i < run.postures.size(); ++i) {
    const auto& p = run.postures[i];
    EXPECT_EQ(p_attempt[i], p.attempt);
    EXPECT_EQ(p_cond[i], p.condition);
    EXPECT_EQ(p_tilt[i], p.placement.tilt_rad);
    EXPECT_EQ(p_az[i], p.placement.azimuth_rad);
    EXPECT_EQ(p_el[i], p.placement.elevation_rad);
    EXPECT_EQ(p_dist[i], p.placement.distance_mu);
    EXPECT_EQ(p_E[i], p.E);
    EXPECT_EQ(p_gt[i], static_cast<std::int8_t>(p.grasp_type));
    for (int j = 0; j < sim::kNumJoints; ++j) {
      EXPECT_EQ(table_f64(f, "/postures", joint_names()[j])[i], p.joints[j]);
    }
  }
  EXPECT_EQ(attr_string(f, "/postures", "grasp_type_codes"),
            "-1=none, 0=power, 1=precision, 2=side, 3=other");

  // every small table names, types and describes its columns
  for (const auto& [table, columns] : std::vector<std::pair<std::string, std::vector<ColumnInfo>>>{
           {"/curve", curve_columns()},
           {"/test", test_columns()},
           {"/conditions", condition_columns()},
           {"/test_conditions", condition_test_columns()},
           {"/postures", posture_columns()}}) {
    SCOPED_TRACE(table);
    std::vector<std::string> names, units, descriptions;
    for (const auto& c : columns) {
      names.emplace_back(c.name);
      units.emplace_back(c.units);
      descriptions.emplace_back(c.description);
    }
    EXPECT_EQ(attr_strings(f, table, "metrics"), names);
    EXPECT_EQ(attr_strings(f, table, "metric_units"), units);
    EXPECT_EQ(attr_strings(f, table, "metric_descriptions"), descriptions);
  }
  EXPECT_EQ(attr_strings(f, "/postures", "metric_units").at(kPostureFirstJoint), "rad");
}

TEST(RunFile, ConfigAttributesAreRightWhateverConfigurationWasWrittenBefore) {
  // A run's file starts as the skeleton of an earlier configuration and has the keys that
  // differ rewritten (up to 8; beyond that the new configuration gets a skeleton of its own):
  // every path, in one process.
  TempDir dir("configs");
  const Config a = small_config();
  Config one_key = a;
  one_key.Randomness = 0.5;
  Config mixed = a;  // a bool, a string, an int and a list-free real
  mixed.record_attempts = !a.record_attempts;
  mixed.sampler = a.sampler == "firing" ? "categorical" : "firing";
  mixed.curve_block = a.curve_block + 1;
  mixed.negReinforcement = -0.25;
  Config far = preset("SE2");  // many keys differ from SE1b
  far.MAXBABBLE = a.MAXBABBLE;
  int replicate = 0;
  for (const Config* c :
       std::vector<const Config*>{&a, &one_key, &mixed, &far, &a, &far, &one_key}) {
    SCOPED_TRACE(replicate);
    const RunSpec spec = make_spec(*c, replicate++);
    const std::string path = write_run(dir.str(), spec, synthesize(*c, 11));
    Id f(open_ro(path), H5Fclose);
    expect_config_attributes(f, *c);
    EXPECT_EQ(read_strings(f, "/config_json").at(0), spec.config_json);
  }
}

TEST(RunFile, FilesOfOneProcessHoldTheirOwnIdentityAndSettingsOnly) {
  // One process writes many files of different settings one after another: each must hold its
  // own values, no other run's (not even in its free space), and the datasets and filters its
  // settings ask for.
  TempDir dir("skeleton");
  const Config config = small_config();
  Config no_table = config;
  no_table.record_attempts = false;
  Config other = config;
  other.curve_block = 50;
  other.test_attempts = 7;
  OutputSettings plain;
  plain.compression = 0;
  OutputSettings no_weights;
  no_weights.write_weights = false;
  struct Case {
    const Config* config;
    OutputSettings output;
    const char* sweep;
  };
  const std::vector<Case> cases{{&config, {}, "s1"},    {&config, {}, "s2"},
                                {&config, {}, "s1"},    {&no_table, {}, "s1"},
                                {&config, plain, "s1"}, {&config, no_weights, "s3"},
                                {&other, {}, "s1"},     {&config, {}, "s1"}};
  std::vector<RunSpec> specs;
  std::vector<std::string> paths;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    specs.push_back(make_spec(*cases[i].config, static_cast<std::int64_t>(i)));
    paths.push_back(write_run(dir.str(), specs.back(), synthesize(*cases[i].config, 40 + i),
                              cases[i].output, cases[i].sweep));
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    const RunSpec& spec = specs[i];
    const Config& c = *cases[i].config;
    EXPECT_TRUE(run_status(dir.str(), spec.key).complete());
    {
      Id f(open_ro(paths[i]), H5Fclose);
      EXPECT_EQ(attr_string(f, "/", "key"), spec.key);
      EXPECT_EQ(attr_string(f, "/", "sweep"), cases[i].sweep);
      EXPECT_EQ(attr_values<std::uint64_t>(f, "/", "seed", H5T_NATIVE_UINT64).at(0), spec.seed);
      EXPECT_EQ(attr_i64(f, "/", "replicate"), spec.replicate);
      EXPECT_EQ(attr_values<std::uint64_t>(f, "/", "config_hash", H5T_NATIVE_UINT64).at(0),
                spec.config_hash);
      EXPECT_EQ(read_strings(f, "/config_json").at(0), spec.config_json);
      expect_config_attributes(f, c);
      EXPECT_EQ(attr_i64(f, "/curve", "curve_block"), c.curve_block);
      EXPECT_EQ(attr_i64(f, "/test", "test_attempts"), c.test_attempts);
      EXPECT_EQ(H5Lexists(f, "/attempts", H5P_DEFAULT) > 0, c.record_attempts);
      EXPECT_EQ(H5Lexists(f, "/weights", H5P_DEFAULT) > 0, cases[i].output.write_weights);
      if (c.record_attempts) {
        Id dset(H5Dopen2(f, "/attempts/E", H5P_DEFAULT), H5Dclose);
        Id dcpl(H5Dget_create_plist(dset), H5Pclose);
        EXPECT_EQ(H5Pget_nfilters(dcpl), cases[i].output.compression > 0 ? 2 : 0);
      }
    }
    std::ifstream in(paths[i], std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t j = 0; j < specs.size(); ++j) {
      EXPECT_EQ(bytes.find(specs[j].key) != std::string::npos, i == j) << "key of run " << j;
    }
  }
}

TEST(RunFile, AFileThatCannotBeCreatedFailsItsRunByNameAndTheNextIsWritten) {
  TempDir dir("createfail");
  const Config config = small_config();
  const RunSpec first = make_spec(config, 0), second = make_spec(config, 1),
                third = make_spec(config, 2);
  write_run(dir.str(), first, synthesize(config, 1));
  // A directory where the second run's temporary file must go: it cannot be created.
  const std::string blocked = run_temp_path(dir.str(), second.key);
  fs::create_directories(blocked);
  std::ofstream(blocked + "/inside") << "x";  // not removable as a stale temporary
  try {
    RunFileWriter writer(dir.str(), second, "s", {});
    FAIL() << "the writer did not fail";
  } catch (const RunError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(blocked), std::string::npos) << message;
    EXPECT_NE(message.find("create file"), std::string::npos) << message;
  }
  // and the next run is written whole
  const std::string path = write_run(dir.str(), third, synthesize(config, 3));
  EXPECT_TRUE(run_status(dir.str(), third.key).complete());
  Id f(open_ro(path), H5Fclose);
  EXPECT_EQ(attr_string(f, "/", "key"), third.key);
}

/// Every dataset of the file carries a non-empty `description` and a `units` attribute.
TEST(RunFile, EveryDatasetDocumentsItself) {
  TempDir dir("doc");
  const Config config = small_config();
  const std::string path = write_run(dir.str(), make_spec(config, 0), synthesize(config, 1));
  Id f(open_ro(path), H5Fclose);
  std::vector<std::string> datasets;
  H5Lvisit(
      f, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t g, const char* name, const H5L_info_t*, void* data) -> herr_t {
        H5O_info_t info;
        H5Oget_info_by_name(g, name, &info, H5P_DEFAULT);
        if (info.type == H5O_TYPE_DATASET)
          static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &datasets);
  // config_json, the weights and their attempts, curve, test, conditions, test_conditions,
  // postures, posture_segments, the attempt table; the dimension scales: block, snapshot,
  // condition, sample, five metric coordinates and segment, segment_end, xyz at the root,
  // snapshot and four unit dimensions in /weights
  EXPECT_EQ(datasets.size(), 1u + 5u + 7u + 10u + 12u + 5u) << ::testing::PrintToString(datasets);
  for (const auto& d : datasets) {
    SCOPED_TRACE(d);
    EXPECT_FALSE(attr_string(f, d, "description").empty());
    EXPECT_GT(H5Aexists_by_name(f, d.c_str(), "units", H5P_DEFAULT), 0);
  }
}

TEST(RunFile, StandardToolsReadIt) {
  if (!have_command("h5dump") || !have_command("h5ls"))
    ILGM_SKIP_OR_FAIL("h5dump or h5ls not installed (Debian package hdf5-tools)");
  TempDir dir("tools");
  const Config config = small_config();
  const std::string path = write_run(dir.str(), make_spec(config, 0), synthesize(config, 2));
  const auto [ls_status, ls] = run_command("h5ls -r '" + path + "'");
  EXPECT_EQ(ls_status, 0) << ls;
  for (const char* name :
       {"/curve ", "/test ", "/weights/W_HR", "/attempts/outcome", "/postures ", "/config_json"}) {
    EXPECT_NE(ls.find(name), std::string::npos) << name << " not in\n" << ls;
  }
  const auto [dump_status, dump] = run_command("h5dump -A '" + path + "'");
  EXPECT_EQ(dump_status, 0) << dump.substr(0, 2000);
  EXPECT_NE(dump.find("\"ilgm-run\""), std::string::npos);
  // column 2 of /curve is `attempts`: 100 per block, 50 in the last
  const auto [data_status, data] =
      run_command("h5dump -y -w 0 -d '/curve[0,2;1,1;10,1;1,1]' '" + path + "'");
  EXPECT_EQ(data_status, 0) << data;
  std::string values = data.substr(data.find("DATA {"));  // one value per line: join them
  values.erase(std::remove_if(values.begin(), values.end(), ::isspace), values.end());
  EXPECT_NE(values.find("{100,100,100,100,100,100,100,100,100,50}"), std::string::npos) << data;
}

// ---- interrupted, foreign and damaged files ---------------------------------------------------

TEST(RunFile, AbortedOrAbandonedWritesLeaveNothing) {
  TempDir dir("abort");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const SyntheticRun run = synthesize(config, 3);
  {
    RunFileWriter writer(dir.str(), spec, "s", {});
    feed(writer, run);
    EXPECT_TRUE(fs::exists(writer.temp_path()));
    writer.abort();
    EXPECT_FALSE(fs::exists(writer.temp_path()));
    writer.abort();  // idempotent
  }
  {
    RunFileWriter writer(dir.str(), spec, "s", {});
    feed(writer, run);
  }  // destroyed without finish()
  EXPECT_FALSE(fs::exists(run_temp_path(dir.str(), spec.key)));
  EXPECT_FALSE(fs::exists(run_file_path(dir.str(), spec.key)));
  EXPECT_EQ(run_status(dir.str(), spec.key).state, RunState::kMissing);
}

TEST(RunFile, AnInterruptedRunIsIncompleteAndItsHalfFileNeverComplete) {
  TempDir dir("tmp");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const std::string temp = run_temp_path(dir.str(), spec.key);
  const std::string snapshot = dir.str() + "/copy-of-temp";
  {
    RunFileWriter writer(dir.str(), spec, "s", {});
    feed(writer, synthesize(config, 4));
    fs::copy_file(temp, snapshot);  // what a crash at this moment would leave on disk
  }
  EXPECT_FALSE(fs::exists(temp)) << "the writer removes its temporary";
  // The claim of a process that is gone: the run was interrupted.
  write_stale_claim(dir.str(), spec.key);
  const RunStatus status = run_status(dir.str(), spec.key);
  EXPECT_EQ(status.state, RunState::kIncomplete) << status.reason;
  EXPECT_NE(status.reason.find("interrupted"), std::string::npos) << status.reason;
  // Even published under the final name by mistake, the half-written file is not complete.
  fs::copy_file(snapshot, run_file_path(dir.str(), spec.key));
  const RunStatus published = run_status(dir.str(), spec.key);
  EXPECT_FALSE(published.complete()) << run_state_name(published.state);
  EXPECT_FALSE(published.reason.empty());

  // A later run succeeds and publishes.
  write_run(dir.str(), spec, synthesize(config, 4));
  EXPECT_TRUE(run_status(dir.str(), spec.key).complete());
  EXPECT_FALSE(fs::exists(temp));
}

/// Opens a published file for writing and applies `damage` to it.
template <class F>
void damage(const std::string& path, F change) {
  Id f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  ASSERT_GE(f.id, 0);
  change(f.id);
}

TEST(RunFile, AnyChangeToAPublishedFileBreaksItsCompletionRecord) {
  TempDir dir("marker");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const std::string path = write_run(dir.str(), spec, synthesize(config, 5));
  ASSERT_TRUE(run_status(dir.str(), spec.key).complete());
  damage(path, [](hid_t f) {
    const std::int8_t zero = 0;
    Id a(H5Aopen(f, "complete", H5P_DEFAULT), H5Aclose);
    H5Awrite(a, H5T_NATIVE_INT8, &zero);
  });
  const RunStatus changed = run_status(dir.str(), spec.key);
  EXPECT_EQ(changed.state, RunState::kCorrupt);
  EXPECT_NE(changed.reason.find("damaged"), std::string::npos) << changed.reason;
}

TEST(RunFile, ForeignAndDamagedFilesAreCorrupt) {
  TempDir dir("foreign");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const RunSpec other = make_spec(config, 1);
  fs::create_directories(run_dir(dir.str(), spec.key));

  // not HDF5 at all
  // run_status() trusts no file without its completion record and never opens one with HDF5.
  const std::string path = run_file_path(dir.str(), spec.key);
  std::ofstream(path) << "key,value\n1,2\n";
  RunStatus s = run_status(dir.str(), spec.key);
  EXPECT_EQ(s.state, RunState::kCorrupt);
  EXPECT_NE(s.reason.find("no completion record"), std::string::npos) << s.reason;

  // HDF5, but not ours
  fs::remove(run_file_path(dir.str(), spec.key));
  {
    Id f(H5Fcreate(run_file_path(dir.str(), spec.key).c_str(), H5F_ACC_TRUNC, H5P_DEFAULT,
                   H5P_DEFAULT),
         H5Fclose);
  }
  EXPECT_EQ(run_status(dir.str(), spec.key).state, RunState::kCorrupt);

  // a complete run file of another run under this key's name
  const std::string other_path = write_run(dir.str(), other, synthesize(config, 6));
  fs::copy_file(other_path, run_file_path(dir.str(), spec.key),
                fs::copy_options::overwrite_existing);
  EXPECT_EQ(run_status(dir.str(), spec.key).state, RunState::kCorrupt);
  // ... and with the other run's record copied too, the record names the other run
  fs::copy_file(run_record_path(dir.str(), other.key), run_record_path(dir.str(), spec.key),
                fs::copy_options::overwrite_existing);
  s = run_status(dir.str(), spec.key);
  EXPECT_EQ(s.state, RunState::kCorrupt);
  EXPECT_NE(s.reason.find("records run " + other.key), std::string::npos) << s.reason;
  fs::remove(run_record_path(dir.str(), spec.key));

  // a complete file of an older format version (an older ilgm, whose results differ): rerun
  fs::remove(run_file_path(dir.str(), spec.key));
  const std::string mine = write_run(dir.str(), spec, synthesize(config, 7));
  ASSERT_TRUE(run_status(dir.str(), spec.key).complete());
  {
    Id f(H5Fopen(mine.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    Id a(H5Aopen(f, "format_version", H5P_DEFAULT), H5Aclose);
    const std::int64_t old_version = kRunFormatVersion - 1;
    ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT64, &old_version), 0);
  }
  EXPECT_EQ(run_status(dir.str(), spec.key).state, RunState::kCorrupt);

  // a complete file cut short (a copy that did not finish)
  const auto size = fs::file_size(other_path);
  fs::resize_file(other_path, size / 2);
  s = run_status(dir.str(), other.key);
  EXPECT_EQ(s.state, RunState::kCorrupt) << s.reason;
}

// Numbers of a completion record are read as nlohmann's get<T>() reads them (a fraction is cut
// off), but one outside the field's type is refused, never wrapped nor converted with undefined
// behaviour (found by tests/fuzz/fuzz_run_status: "bytes": -1.5e308 under UBSan).
TEST(RunFile, CompletionRecordNumbersOutsideTheirTypeAreRefused) {
  TempDir dir("record_numbers");
  const std::string key = "0123456789abcdef";
  fs::create_directories(run_dir(dir.str(), key));
  const std::string bytes = "\x89HDF\r\n\x1a\n not really a run file";
  std::ofstream(run_file_path(dir.str(), key), std::ios::binary) << bytes;
  const CompletionRecord valid{key,
                               key + ".h5",
                               kRunFormatVersion,
                               {bytes.size(), sha256_hex(bytes)},
                               "2026-12-23T00:00:00.000Z"};
  const auto with = [&](const char* field, const nlohmann::json& value) {
    nlohmann::json j = nlohmann::json::parse(completion_record_text(valid));
    j[field] = value;
    return j.dump();
  };
  const auto status_with = [&](const char* field, const nlohmann::json& value) {
    std::ofstream(run_record_path(dir.str(), key)) << with(field, value);
    return run_status(dir.str(), key);
  };
  ASSERT_TRUE(status_with("bytes", bytes.size()).complete());
  EXPECT_TRUE(status_with("bytes", static_cast<double>(bytes.size()) + 0.5).complete());

  const std::vector<std::pair<const char*, nlohmann::json>> outside{
      {"bytes", -1.5e308},
      {"bytes", 1e300},
      {"bytes", -1},
      {"bytes", 18446744073709551616.0},          // 2^64
      {"format_version", 9223372036854775808.0},  // 2^63
      {"format_version", -1e19},
      {"record_version", 4294967297LL},  // 2^32 + 1, which int would read as 1
      {"record_version", 3e9},
  };
  for (const auto& [field, value] : outside) {
    const std::string text = with(field, value);
    try {
      parse_completion_record(text, "r.json");
      ADD_FAILURE() << "accepted " << text;
    } catch (const RunError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + field + "' out of range"),
                std::string::npos)
          << e.what();
    }
    const RunStatus s = status_with(field, value);
    EXPECT_EQ(s.state, RunState::kCorrupt) << text;
    EXPECT_NE(s.reason.find("out of range"), std::string::npos) << s.reason;
  }
}

// ---- failure records ---------------------------------------------------------------------------

TEST(RunFile, FailureRecordLastsUntilASuccess) {
  TempDir dir("fail");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  write_failure(dir.str(), spec, "RunError: weights became NaN at attempt 17");
  RunStatus s = run_status(dir.str(), spec.key);
  EXPECT_EQ(s.state, RunState::kFailed);
  EXPECT_EQ(s.reason, "RunError: weights became NaN at attempt 17");
  const auto record = read_failure(dir.str(), spec.key);
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->time.size(), std::string("2024-01-01T00:00:00.000Z").size());
  EXPECT_FALSE(read_failure(dir.str(), "no-such-key").has_value());

  write_run(dir.str(), spec, synthesize(config, 7));
  EXPECT_TRUE(run_status(dir.str(), spec.key).complete());
  EXPECT_FALSE(fs::exists(run_failure_path(dir.str(), spec.key)));
}

// ---- options and record checks -----------------------------------------------------------------

TEST(RunFile, WeightsOffAndNoAttemptTable) {
  TempDir dir("options");
  Config config = small_config();
  config.record_attempts = false;
  OutputSettings output;
  output.write_weights = false;
  output.compression = 0;
  const RunSpec spec = make_spec(config, 0);
  const SyntheticRun run = synthesize(config, 8);
  ASSERT_TRUE(run.attempts.empty());
  const std::string path = write_run(dir.str(), spec, run, output);
  EXPECT_TRUE(run_status(dir.str(), spec.key).complete());
  Id f(open_ro(path), H5Fclose);
  EXPECT_LE(H5Lexists(f, "weights", H5P_DEFAULT), 0);
  EXPECT_LE(H5Lexists(f, "attempts", H5P_DEFAULT), 0);
  EXPECT_EQ(table_f64(f, "/curve", "success_rate").size(), run.blocks.size());

  RunFileWriter writer(dir.str(), make_spec(config, 1), "s", output);
  EXPECT_THROW(writer.on_attempt(learn::AttemptRecord{}), InternalError);
}

/// The filters of one dataset, in pipeline order: each one's id and its first parameter (the
/// level, for deflate).
std::vector<std::pair<int, unsigned>> filter_pipeline(hid_t file, const char* name) {
  Id dset(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  Id plist(H5Dget_create_plist(dset), H5Pclose);
  std::vector<std::pair<int, unsigned>> filters;
  for (int i = 0; i < H5Pget_nfilters(plist); ++i) {
    unsigned flags = 0, values[8] = {};
    std::size_t n_values = 8;
    unsigned config = 0;
    char filter_name[32];
    const int id = H5Pget_filter2(plist, static_cast<unsigned>(i), &flags, &n_values, values,
                                  sizeof filter_name, filter_name, &config);
    filters.emplace_back(id, n_values > 0 ? values[0] : 0U);
  }
  return filters;
}

std::vector<int> filters_of(hid_t file, const char* name) {
  std::vector<int> ids;
  for (const auto& [id, value] : filter_pipeline(file, name)) ids.push_back(id);
  return ids;
}

/// The deflate level of one dataset (0 if it has no deflate filter).
int deflate_level(hid_t file, const char* name) {
  for (const auto& [id, value] : filter_pipeline(file, name)) {
    if (id == H5Z_FILTER_DEFLATE) return static_cast<int>(value);
  }
  return 0;
}

/// `run` written into `dir` with these deflate levels for the tables and the weights.
std::string write_with_levels(const TempDir& dir, const RunSpec& spec, const SyntheticRun& run,
                              int tables, int weights) {
  OutputSettings output;
  output.compression = tables;
  output.weights_compression = weights;
  return write_run(dir.str(), spec, run, output);
}

TEST(RunFile, AttemptTableAndWeightsHaveTheirOwnCompressionLevels) {
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const SyntheticRun run = synthesize(config, 5);
  for (const auto& [tables, weights] : {std::pair{4, 0}, std::pair{0, 6}}) {
    TempDir dir("levels");
    Id f(open_ro(write_with_levels(dir, spec, run, tables, weights)), H5Fclose);
    EXPECT_EQ(deflate_level(f, "/attempts/outcome"), tables);
    EXPECT_EQ(deflate_level(f, "/attempts/E"), tables);
    // small tables are never deflated: nothing to gain
    EXPECT_EQ(deflate_level(f, "/curve"), 0);
    EXPECT_EQ(deflate_level(f, "/test"), 0);
    EXPECT_EQ(deflate_level(f, "/postures"), 0);
    EXPECT_EQ(deflate_level(f, "/weights/attempt"), 0);
    EXPECT_EQ(deflate_level(f, "/weights/W_HR"), weights);
    EXPECT_EQ(deflate_level(f, "/weights/W_AH"), weights);
    // the table's numbers are shuffled first; the weights are not (a snapshot repeats most of
    // the previous one's bytes, which deflate finds only unshuffled)
    const std::vector<int> none, shuffle_deflate{H5Z_FILTER_SHUFFLE, H5Z_FILTER_DEFLATE},
        deflate{H5Z_FILTER_DEFLATE};
    EXPECT_EQ(filters_of(f, "/attempts/E"), tables > 0 ? shuffle_deflate : none);
    EXPECT_EQ(filters_of(f, "/weights/W_HR"), weights > 0 ? deflate : none);
  }
  OutputSettings default_output;
  EXPECT_EQ(default_output.compression, 1);
  EXPECT_EQ(default_output.weights_compression, 0);
}

TEST(RunFile, EachPostureStoresTheSegmentsTheEnginesKinematicsGiveItsJoints) {
  TempDir dir("segments");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const SyntheticRun run = synthesize(config, 12);
  ASSERT_FALSE(run.postures.empty());
  const std::string path = write_run(dir.str(), spec, run);
  Id f(open_ro(path), H5Fclose);
  Id d(H5Dopen2(f, "/posture_segments", H5P_DEFAULT), H5Dclose);
  ASSERT_GE(d.id, 0);
  Id space(H5Dget_space(d), H5Sclose);
  hsize_t dims[4] = {};
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 4);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  ASSERT_EQ(dims[0], run.postures.size());
  ASSERT_EQ(dims[1], 13u);
  ASSERT_EQ(dims[2], 2u);
  ASSERT_EQ(dims[3], 3u);
  std::vector<double> ends(dims[0] * 13 * 6);
  ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, ends.data()), 0);
  EXPECT_EQ(attr_strings(f, "/posture_segments", "segment_names").at(2), "thumb_metacarpal");
  const sim::ArmHandModel arm(config);
  for (std::size_t i = 0; i < run.postures.size(); ++i) {
    SCOPED_TRACE(i);
    const sim::JointVector& q = run.postures[i].joints;
    const sim::ArmFrames frames = sim::arm_frames(arm, q);
    const sim::HandPose hand = sim::hand_pose(arm, q);
    auto point = [&](int segment, int end) {
      const double* p = &ends[(i * 13 + static_cast<std::size_t>(segment)) * 6 + end * 3];
      return sim::Vec3(p[0], p[1], p[2]);
    };
    EXPECT_EQ(point(0, 0), sim::Vec3::Zero());  // the shoulder
    EXPECT_EQ(point(0, 1), frames.p_elbow_W);
    EXPECT_EQ(point(1, 0), frames.p_elbow_W);
    EXPECT_EQ(point(1, 1), frames.p_wrist_W);
    for (int s = 0; s < sim::kNumSegments; ++s) {
      EXPECT_EQ(point(2 + s, 0), hand.segments[static_cast<std::size_t>(s)].p_start_W) << s;
      EXPECT_EQ(point(2 + s, 1), hand.segments[static_cast<std::size_t>(s)].p_end_W) << s;
    }
  }
}

TEST(RunFile, MatricesThatDoNotExistAreLeftOut) {
  TempDir dir("nor");
  const Config config = small_config();
  Shapes shapes;
  shapes.has_R = false;  // SE1a: no R layer
  const RunSpec spec = make_spec(config, 0);
  const std::string path = write_run(dir.str(), spec, synthesize(config, 9, shapes));
  EXPECT_TRUE(run_status(dir.str(), spec.key).complete());
  Id f(open_ro(path), H5Fclose);
  EXPECT_GT(H5Lexists(f, "/weights/W_AH", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/weights/W_AV", H5P_DEFAULT), 0);
  for (const char* absent : {"/weights/W_AR", "/weights/W_HR", "/weights/W_VR"}) {
    EXPECT_LE(H5Lexists(f, absent, H5P_DEFAULT), 0) << absent;
  }
}

TEST(RunFile, WeightSnapshotsShareChunksOfAtMost64KiBSplitEvenly) {
  // Several snapshots per chunk (one write per chunk, not per snapshot), bounded in bytes (the
  // writer buffers one chunk per matrix), in as few chunks as fit, filled evenly.
  TempDir dir("wchunks");
  Config config = small_config();
  config.snapshot_every = 25;  // 38 snapshots, plus the one at attempt 0
  Shapes shapes;
  shapes.A = 100;
  shapes.H = 100;  // W_AH 100 x 100: 80,000 bytes, more than a chunk may hold
  const RunSpec spec = make_spec(config, 0);
  const SyntheticRun run = synthesize(config, 21, shapes);
  const std::string path = write_run(dir.str(), spec, run);
  Id f(open_ro(path), H5Fclose);
  const auto n = static_cast<hsize_t>(run.snapshots.size());
  ASSERT_GT(n, 30u);
  for (const char* name : {"W_AH", "W_AV", "W_AR", "W_HR", "W_VR"}) {
    SCOPED_TRACE(name);
    const std::string d = std::string("/weights/") + name;
    const std::vector<hsize_t> dims = dims_of(f, d);
    ASSERT_EQ(dims.size(), 3u);
    EXPECT_EQ(dims[0], n);
    Id dset(H5Dopen2(f, d.c_str(), H5P_DEFAULT), H5Dclose);
    Id dcpl(H5Dget_create_plist(dset), H5Pclose);
    hsize_t chunk[3] = {0, 0, 0};
    ASSERT_EQ(H5Pget_chunk(dcpl, 3, chunk), 3);
    EXPECT_EQ(chunk[1], dims[1]);
    EXPECT_EQ(chunk[2], dims[2]);
    const hsize_t bytes = dims[1] * dims[2] * sizeof(double);
    const hsize_t fit = std::max<hsize_t>(1, 65536 / bytes);
    if (bytes > 65536) {
      EXPECT_EQ(chunk[0], 1u);
    } else {
      EXPECT_LE(chunk[0] * bytes, 65536u);
    }
    const hsize_t chunks = (n + chunk[0] - 1) / chunk[0];
    EXPECT_EQ(chunks, (n + fit - 1) / fit);    // as few as fit
    EXPECT_LT(chunks * chunk[0] - n, chunks);  // evenly: less than a snapshot spare per chunk
  }
  // and the values are the snapshots, in order (the last chunk is a partial one)
  const std::vector<double> w = read_f64(f, "/weights/W_AR");
  const Eigen::MatrixXd& last = run.snapshots.back().W_AR;
  const std::size_t per = static_cast<std::size_t>(last.size());
  ASSERT_EQ(w.size(), per * n);
  for (Eigen::Index i = 0; i < last.rows(); ++i) {
    for (Eigen::Index j = 0; j < last.cols(); ++j) {
      EXPECT_EQ(w[per * (n - 1) + static_cast<std::size_t>(i * last.cols() + j)], last(i, j));
    }
  }
}

TEST(RunFile, AttemptTableChunksHoldTheRunsRowsSplitEvenly) {
  // A chunk is filtered whole, fill included: chunks of the run's MAXBABBLE rows (at most 4096
  // per chunk, as few chunks as hold them, split evenly) compress no padding beyond a row per
  // chunk.
  struct Case {
    std::int64_t rows;
    hsize_t chunk;
  };
  for (const Case c : {Case{950, 950}, Case{4096, 4096}, Case{4097, 2049}, Case{10000, 3334}}) {
    SCOPED_TRACE(c.rows);
    TempDir dir("achunks");
    Config config = small_config();
    config.MAXBABBLE = c.rows;
    config.curve_block = 1000;
    config.snapshot_every = c.rows;
    config.test_attempts = 1;
    const RunSpec spec = make_spec(config, 0);
    const SyntheticRun run = synthesize(config, 5, Shapes{});
    ASSERT_EQ(run.attempts.size(), static_cast<std::size_t>(c.rows));
    const std::string path = write_run(dir.str(), spec, run);
    Id f(open_ro(path), H5Fclose);
    for (const char* name : {"attempt", "condition", "h_unit", "v_unit", "r_unit", "outcome", "E",
                             "reward", "n_contacts", "grasp_type"}) {
      SCOPED_TRACE(name);
      const std::string d = std::string("/attempts/") + name;
      EXPECT_EQ(dims_of(f, d), std::vector<hsize_t>{static_cast<hsize_t>(c.rows)});
      Id dset(H5Dopen2(f, d.c_str(), H5P_DEFAULT), H5Dclose);
      Id dcpl(H5Dget_create_plist(dset), H5Pclose);
      hsize_t chunk = 0;
      ASSERT_EQ(H5Pget_chunk(dcpl, 1, &chunk), 1);
      EXPECT_EQ(chunk, c.chunk);
    }
    // the values across the chunk boundaries are the records, in order
    const std::vector<std::int64_t> attempt = read_i64(f, "/attempts/attempt");
    ASSERT_EQ(attempt.size(), run.attempts.size());
    for (std::size_t i = 0; i < attempt.size(); ++i) {
      ASSERT_EQ(attempt[i], run.attempts[i].attempt) << i;
    }
    const std::vector<double> e = read_f64(f, "/attempts/E");
    ASSERT_EQ(e.size(), run.attempts.size());
    for (std::size_t i = 0; i < e.size(); ++i) {
      if (std::isnan(run.attempts[i].E)) {
        ASSERT_TRUE(std::isnan(e[i])) << i;
      } else {
        ASSERT_EQ(e[i], run.attempts[i].E) << i;
      }
    }
  }
}

TEST(RunFile, ARunWithoutRecordsIsStillAValidFile) {
  TempDir dir("empty");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  {
    RunFileWriter writer(dir.str(), spec, "s", {});
    writer.finish(times_at(1700000000, 0.0));
  }
  const RunStatus status = run_status(dir.str(), spec.key);
  EXPECT_TRUE(status.complete()) << status.reason;
  Id f(open_ro(run_file_path(dir.str(), spec.key)), H5Fclose);
  EXPECT_EQ(dims_of(f, "/curve"), (std::vector<hsize_t>{0, curve_columns().size()}));
  EXPECT_EQ(dims_of(f, "/postures"), (std::vector<hsize_t>{0, posture_columns().size()}));
  EXPECT_EQ(dims_of(f, "/weights/attempt"), std::vector<hsize_t>{0});
  EXPECT_EQ(dims_of(f, "/attempts/outcome"), std::vector<hsize_t>{0});
}

TEST(RunFile, RejectsBlocksOutOfOrderAndChangingShapes) {
  TempDir dir("order");
  const Config config = small_config();
  const SyntheticRun run = synthesize(config, 10);
  RunFileWriter writer(dir.str(), make_spec(config, 0), "s", {});
  writer.on_block(run.blocks[0]);
  EXPECT_THROW(writer.on_block(run.blocks[2]), InternalError);
  writer.on_snapshot(run.snapshots[0]);
  learn::WeightSnapshot bigger = run.snapshots[1];
  bigger.W_HR.conservativeResize(bigger.W_HR.rows() + 1, Eigen::NoChange);
  EXPECT_THROW(writer.on_snapshot(bigger), InternalError);
}

// ---- content hashes ----------------------------------------------------------------------------

TEST(RunFile, HashesAreEqualForIdenticalRunsWhateverTheProvenance) {
  TempDir a("hash_a"), b("hash_b");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  const SyntheticRun run = synthesize(config, 11);
  OutputSettings fast, small;
  fast.compression = 0;
  small.compression = 9;
  // different times, sweep names and compression: the same data
  const std::string pa = write_run(a.str(), spec, run, fast, "sweep-one", 1700000000);
  const std::string pb = write_run(b.str(), spec, run, small, "sweep-two", 1800000000);
  const auto ha = dataset_hashes(pa);
  const auto hb = dataset_hashes(pb);
  EXPECT_EQ(ha, hb);
  EXPECT_NE(fs::file_size(pa), fs::file_size(pb));  // compression did change the bytes on disk

  // every dataset is covered, provenance is not
  for (const char* d :
       {"/config_json", "/curve", "/test", "/conditions", "/test_conditions", "/postures",
        "/weights/W_HR", "/weights/attempt", "/attempts/outcome", "/@attrs", "/config@attrs",
        "/curve@attrs"}) {
    EXPECT_EQ(ha.count(d), 1u) << d;
  }
  for (const auto& [path, hash] : ha) {
    EXPECT_EQ(path.find("/provenance"), std::string::npos) << path;
    EXPECT_EQ(hash.size(), 64u);
  }
  std::size_t datasets = 0;
  for (const auto& [path, hash] : ha) datasets += path.find('@') == std::string::npos ? 1 : 0;
  EXPECT_EQ(datasets, 1u + 5u + 7u + 10u + 12u + 5u);  // config_json, curve, ..., the scales
}

TEST(RunFile, HashesSeeASingleChangedValue) {
  TempDir a("hash_c"), b("hash_d");
  const Config config = small_config();
  const RunSpec spec = make_spec(config, 0);
  SyntheticRun run = synthesize(config, 12);
  const auto ha = dataset_hashes(write_run(a.str(), spec, run));
  double& w = run.snapshots[2].W_HR(3, 1);
  w = std::nextafter(w, 10.0);  // one ulp in one weight of one snapshot
  const auto hb = dataset_hashes(write_run(b.str(), spec, run));
  ASSERT_EQ(ha.size(), hb.size());
  for (const auto& [path, hash] : ha) {
    if (path == "/weights/W_HR") {
      EXPECT_NE(hash, hb.at(path));
    } else {
      EXPECT_EQ(hash, hb.at(path)) << path;
    }
  }
  // a different replicate changes the identity attributes only
  TempDir c("hash_e");
  const auto hc = dataset_hashes(write_run(c.str(), make_spec(config, 1), synthesize(config, 12)));
  EXPECT_NE(hc.at("/@attrs"), ha.at("/@attrs"));
  EXPECT_EQ(hc.at("/curve"), ha.at("/curve"));
}

TEST(RunFile, HashOfAFileThatIsNotHdf5IsAnInputError) {
  TempDir dir("hash_bad");
  const std::string path = dir.str() + "/x.h5";
  std::ofstream(path) << "not hdf5";
  EXPECT_THROW(dataset_hashes(path), InputError);
  EXPECT_THROW(dataset_hashes(dir.str() + "/missing.h5"), InputError);
}

TEST(RunFile, HashCommandPrintsTheSameHashes) {
  const std::string ilgm = std::string(ILGM_BINARY_DIR) + "/src/app/ilgm";
  if (!fs::exists(ilgm)) ILGM_SKIP_OR_FAIL(ilgm << " not built (cmake --build build --target ilgm)");
  TempDir dir("hash_cli");
  const Config config = small_config();
  const std::string path = write_run(dir.str(), make_spec(config, 0), synthesize(config, 13));
  const auto [status, out] = run_command("'" + ilgm + "' hash '" + path + "'");
  ASSERT_EQ(status, 0) << out;
  std::string expected;
  for (const auto& [d, h] : dataset_hashes(path)) expected += h + "  " + path + ":" + d + "\n";
  EXPECT_EQ(out, expected);
  EXPECT_EQ(run_command("'" + ilgm + "' hash '" + dir.str() + "/none.h5'").first, 2);
}

// ---- threads -----------------------------------------------------------------------------------

/// The storage functions may be called from several threads (they serialise HDF5, whose serial
/// build must not be entered twice at once): writers on four threads and a status checker give
/// exactly the files written one after the other. (On the 2-core development machine this did
/// not fail even with the lock removed, so it guards the contract, not the lock itself.)
TEST(RunFile, WritersOnSeveralThreadsProduceTheSameFiles) {
  TempDir serial("serial"), parallel("parallel");
  const Config config = small_config();
  std::vector<RunSpec> specs;
  std::vector<SyntheticRun> runs;
  for (int r = 0; r < 4; ++r) {
    specs.push_back(make_spec(config, r));
    runs.push_back(synthesize(config, 100 + r));
    write_run(serial.str(), specs[r], runs[r]);
  }
  std::vector<std::thread> threads;
  for (int r = 0; r < 4; ++r) {
    threads.emplace_back([&, r] { write_run(parallel.str(), specs[r], runs[r]); });
  }
  threads.emplace_back([&] {
    for (int i = 0; i < 20; ++i) {
      for (const auto& s : specs) run_status(parallel.str(), s.key);
    }
  });
  for (auto& t : threads) t.join();
  for (int r = 0; r < 4; ++r) {
    EXPECT_TRUE(run_status(parallel.str(), specs[r].key).complete());
    EXPECT_EQ(dataset_hashes(run_file_path(parallel.str(), specs[r].key)),
              dataset_hashes(run_file_path(serial.str(), specs[r].key)));
  }
}

}  // namespace
}  // namespace ilgm::engine

namespace ilgm::engine::testing {
namespace {

// Claims appear whole (linked into place), so a claim that does not parse is no one's: a
// process killed while it wrote one must not hold its run for the lease.
TEST(Claims, AClaimThatDoesNotParseIsTakenOverAndALiveOneIsNot) {
  TempDir dir("claims");
  fs::create_directories(run_dir(dir.str(), "k1"));
  std::ofstream(run_claim_path(dir.str(), "k1")) << "{\"own";
  auto taken = RunClaim::acquire(dir.str(), "k1");
  ASSERT_TRUE(std::holds_alternative<std::unique_ptr<RunClaim>>(taken));
  EXPECT_TRUE(std::get<std::unique_ptr<RunClaim>>(taken)->held());
  auto again = RunClaim::acquire(dir.str(), "k1");  // this process's own claim is live
  ASSERT_TRUE(std::holds_alternative<ClaimInfo>(again));
  EXPECT_FALSE(std::get<ClaimInfo>(again).stale);
  EXPECT_NE(std::get<ClaimInfo>(again).describe().find("held by pid"), std::string::npos);
}

}  // namespace
}  // namespace ilgm::engine::testing

namespace ilgm::engine::testing {
namespace {

std::string names_in(const fs::path& dir) {
  std::string names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names += e.path().string() + "\n";
  return names;
}

// A folder written by an older version holds every run's files in runs/ itself: each run reads
// as it would from its subfolder, and a run computed again is published into its subfolder,
// which is read first.
TEST(RunLayout, AFolderOfTheFlatLayoutReadsAsItsSubfoldersWould) {
  TempDir dir("flat");
  Config config = preset("SE1a");
  config.MAXBABBLE = 200;
  config.curve_block = 100;
  const RunSpec done = make_spec(config, 0), failed = make_spec(config, 1),
                claimed = make_spec(config, 2), damaged = make_spec(config, 3);
  write_run(dir.str(), done, synthesize(config, 1));
  write_failure(dir.str(), failed, "exploded");
  write_stale_claim(dir.str(), claimed.key);
  write_run(dir.str(), damaged, synthesize(config, 2));
  std::map<std::string, RunStatus> before;
  for (const RunSpec* r : {&done, &failed, &claimed, &damaged}) {
    before[r->key] = run_status(dir.str(), r->key);
    ilgm::test::move_to_flat_layout(dir.str(), r->key);
  }
  const std::string flat = (dir.path() / "runs" / (done.key + ".h5")).string();
  ASSERT_TRUE(fs::is_regular_file(flat));
  EXPECT_FALSE(fs::exists(run_file_path(dir.str(), done.key)));
  EXPECT_EQ(found_run_path(run_file_path(dir.str(), done.key)), flat);
  EXPECT_EQ(relative_run_file(dir.str(), done.key), "runs/" + done.key + ".h5");
  for (const auto& [key, status] : before) {
    const RunStatus now = run_status(dir.str(), key);
    EXPECT_EQ(now.state, status.state) << key << ": " << now.reason;
  }
  EXPECT_TRUE(run_status(dir.str(), done.key).complete());
  EXPECT_EQ(run_status(dir.str(), failed.key).reason, "exploded");
  EXPECT_EQ(run_status(dir.str(), claimed.key).state, RunState::kIncomplete);
  EXPECT_EQ(dataset_hashes(found_run_path(run_file_path(dir.str(), done.key))),
            dataset_hashes(flat));

  // Damaged in place, then computed again: the new file goes to the subfolder, read first.
  const std::string old = found_run_path(run_file_path(dir.str(), damaged.key));
  fs::resize_file(old, fs::file_size(old) / 2);
  EXPECT_EQ(run_status(dir.str(), damaged.key).state, RunState::kCorrupt);
  write_run(dir.str(), damaged, synthesize(config, 2));
  EXPECT_TRUE(run_status(dir.str(), damaged.key).complete());
  EXPECT_EQ(relative_run_file(dir.str(), damaged.key),
            "runs/" + damaged.key.substr(0, 2) + "/" + damaged.key + ".h5");
}

// A symbolic link planted at a run's subfolder, to a folder holding that run's genuine files:
// nothing is read through it (the run is corrupt) and nothing is written through it.
TEST(RunLayout, ALinkAtARunSubfolderIsNeverFollowed) {
  TempDir dir("sublink"), victim("sublink_victim");
  Config config = preset("SE1a");
  config.MAXBABBLE = 200;
  config.curve_block = 100;
  const RunSpec spec = make_spec(config, 0);
  write_run(victim.str(), spec, synthesize(config, 1));
  ASSERT_TRUE(run_status(victim.str(), spec.key).complete());
  const std::string listing = names_in(victim.path());
  fs::create_directories(dir.path() / "runs");
  const std::string sub = run_dir(dir.str(), spec.key);
  fs::create_directory_symlink(run_dir(victim.str(), spec.key), sub);

  const RunStatus s = run_status(dir.str(), spec.key);
  EXPECT_EQ(s.state, RunState::kCorrupt);
  EXPECT_EQ(s.reason, sub + ": is a symbolic link (never followed)");
  try {
    RunClaim::acquire(dir.str(), spec.key);
    ADD_FAILURE() << "claimed through a link";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find(sub + ": is a symbolic link"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(write_failure(dir.str(), spec, "exploded"), RunError);
  RunFileWriter writer(dir.str(), spec, "test", {});
  feed(writer, synthesize(config, 1));
  try {
    writer.finish(times_at(1700000000, 1.25));
    ADD_FAILURE() << "published through a link";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find(sub + ": is a symbolic link"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(names_in(victim.path()), listing);
}

}  // namespace
}  // namespace ilgm::engine::testing
