// index.h5 and summary.csv: the curve stacks read back as the per-run curves with NaN padding,
// in any order of the runs, the run table, external links, moving the directory, h5py, and the
// statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilgm/store/index.hpp"
#include "ilgm/store/statistics.hpp"
#include "flat_layout.hpp"
#include "skip_or_fail.hpp"
#include "store_test_util.hpp"

namespace ilgm::engine {
namespace {

using namespace ilgm::engine::testing;

/// A sweep of three configurations (Randomness 0.5 / 0.9 / 0.7) x 3 replicates:
/// A: 5 blocks, all complete; B: 3 blocks, all complete; C: failed, missing, interrupted.
struct SweepOnDisk {
  std::vector<RunSpec> runs;
  std::vector<SyntheticRun> records;  // for the complete runs, by run index (empty otherwise)
  static constexpr double kRateA[3] = {0.2, 0.4, 0.9};  // block 0 success rates of A

  explicit SweepOnDisk(const std::string& dir) {
    Config base = preset("SE1a");
    base.curve_block = 100;
    base.snapshot_every = 100;
    base.test_attempts = 20;
    base.record_attempts = true;
    const double randomness[3] = {0.5, 0.9, 0.7};
    const std::int64_t babble[3] = {500, 300, 500};
    for (int c = 0; c < 3; ++c) {
      Config config = base;
      config.Randomness = randomness[c];
      config.MAXBABBLE = babble[c];
      for (int r = 0; r < 3; ++r) {
        RunSpec spec =
            make_spec(config, r, {{"Randomness", randomness[c]}, {"MAXBABBLE", babble[c]}});
        SyntheticRun run;
        if (c < 2) {
          run = synthesize(config, spec.seed);
          if (c == 0) run.blocks[0].success_rate = kRateA[r];
          write_run(dir, spec, run);
        } else if (r == 0) {
          write_failure(dir, spec, "exploded");
        } else if (r == 2) {
          write_stale_claim(dir, spec.key);  // interrupted
        }
        runs.push_back(spec);
        records.push_back(std::move(run));
      }
    }
  }
};

double curve_value(const learn::BlockStats& b, const std::string& metric) {
  if (metric == "first_attempt") return static_cast<double>(b.first_attempt);
  if (metric == "attempts") return static_cast<double>(b.attempts);
  if (metric == "successes") return static_cast<double>(b.successes);
  if (metric == "success_rate") return b.success_rate;
  if (metric == "mean_reward") return b.mean_reward;
  if (metric == "mean_E") return b.mean_E;
  if (metric == "reach1_failures") return static_cast<double>(b.reach1_failures);
  if (metric == "no_contact") return static_cast<double>(b.no_contact);
  if (metric == "hand_in_object") return static_cast<double>(b.hand_in_object);
  if (metric == "grasp_power") return static_cast<double>(b.grasp_counts[0]);
  if (metric == "grasp_precision") return static_cast<double>(b.grasp_counts[1]);
  if (metric == "grasp_side") return static_cast<double>(b.grasp_counts[2]);
  if (metric == "grasp_other") return static_cast<double>(b.grasp_counts[3]);
  ADD_FAILURE() << "unknown metric " << metric;
  return 0;
}

double test_value(const learn::TestPoint& t, const std::string& metric) {
  if (metric == "attempt") return static_cast<double>(t.attempt);
  if (metric == "trials") return static_cast<double>(t.trials);
  if (metric == "successes") return static_cast<double>(t.successes);
  if (metric == "success_rate") return t.success_rate;
  if (metric == "mean_E") return t.mean_E;
  if (metric == "grasp_power") return static_cast<double>(t.grasp_counts[0]);
  if (metric == "grasp_precision") return static_cast<double>(t.grasp_counts[1]);
  if (metric == "grasp_side") return static_cast<double>(t.grasp_counts[2]);
  if (metric == "grasp_other") return static_cast<double>(t.grasp_counts[3]);
  if (metric == "offgrid_trials") return static_cast<double>(t.offgrid_trials);
  if (metric == "offgrid_successes") return static_cast<double>(t.offgrid_successes);
  if (metric == "offgrid_success_rate") return t.offgrid_success_rate;
  ADD_FAILURE() << "unknown metric " << metric;
  return 0;
}

/// Checks /curves and /test_curves of `index` against the records.
void expect_stacks_match(const std::string& index, const SweepOnDisk& sweep) {
  Id f(open_ro(index), H5Fclose);
  ASSERT_GE(f.id, 0) << index;
  const auto metrics = curve_metric_names();
  const auto dims = dims_of(f, "/curves");
  ASSERT_EQ(dims, (std::vector<hsize_t>{9, 5, metrics.size()}));
  EXPECT_EQ(attr_strings(f, "/curves", "metrics"), metrics);
  const auto curves = read_f64(f, "/curves");
  for (std::size_t r = 0; r < 9; ++r) {
    const auto& blocks = sweep.records[r].blocks;
    for (std::size_t b = 0; b < 5; ++b) {
      for (std::size_t m = 0; m < metrics.size(); ++m) {
        const double got = curves[(r * 5 + b) * metrics.size() + m];
        const double want = b < blocks.size() ? curve_value(blocks[b], metrics[m]) : std::nan("");
        ASSERT_TRUE(same(got, want))
            << "run " << r << " block " << b << " " << metrics[m] << ": " << got << " vs " << want;
      }
    }
  }
  const auto tmetrics = test_metric_names();
  const auto tdims = dims_of(f, "/test_curves");
  ASSERT_EQ(tdims, (std::vector<hsize_t>{9, 6, tmetrics.size()}));  // snapshots 0..500 of A
  const auto tests = read_f64(f, "/test_curves");
  for (std::size_t r = 0; r < 9; ++r) {
    const auto& points = sweep.records[r].tests;
    for (std::size_t s = 0; s < 6; ++s) {
      for (std::size_t m = 0; m < tmetrics.size(); ++m) {
        const double got = tests[(r * 6 + s) * tmetrics.size() + m];
        const double want = s < points.size() ? test_value(points[s], tmetrics[m]) : std::nan("");
        ASSERT_TRUE(same(got, want)) << "run " << r << " snapshot " << s << " " << tmetrics[m];
      }
    }
  }
  // test mode per condition: [run, snapshot, condition, metric], every synthetic run has 3
  const auto cmetrics = condition_test_columns().size();
  ASSERT_EQ(dims_of(f, "/test_conditions"), (std::vector<hsize_t>{9, 6, 3, cmetrics}));
  EXPECT_EQ(attr_strings(f, "/test_conditions", "dims"),
            (std::vector<std::string>{"run", "snapshot", "condition", "metric"}));
  ASSERT_EQ(dims_of(f, "/conditions"),
            (std::vector<hsize_t>{9, 3, condition_columns().size()}));
  const auto per_condition = read_f64(f, "/test_conditions");
  const auto fields = read_f64(f, "/conditions");
  for (std::size_t r = 0; r < 9; ++r) {
    const auto& points = sweep.records[r].tests;
    const bool present = !points.empty();  // the complete runs have records
    for (std::size_t s = 0; s < 6; ++s) {
      for (std::size_t c = 0; c < 3; ++c) {
        const std::size_t at = ((r * 6 + s) * 3 + c) * cmetrics;
        if (!present || s >= points.size()) {
          ASSERT_TRUE(std::isnan(per_condition[at])) << "run " << r << " snapshot " << s;
          continue;
        }
        const std::vector<double> want = condition_test_row(points[s].conditions[c]);
        for (std::size_t m = 0; m < cmetrics; ++m) {
          ASSERT_TRUE(same(per_condition[at + m], want[m]))
              << "run " << r << " snapshot " << s << " condition " << c << " metric " << m;
        }
      }
    }
    for (std::size_t c = 0; present && c < 3; ++c) {
      const std::vector<double> want = condition_row(points[0].conditions[c]);
      for (std::size_t k = 0; k < want.size(); ++k) {
        ASSERT_EQ(fields[(r * 3 + c) * want.size() + k], want[k]) << "run " << r;
      }
    }
  }
}

TEST(Index, StacksEqualThePerRunCurvesWithNanPadding) {
  TempDir dir("index");
  const SweepOnDisk sweep(dir.str());
  const IndexReport report = build_index(dir.str(), sweep.runs, {"unit-sweep", {"Randomness"}});
  EXPECT_EQ(report.runs, 9u);
  EXPECT_EQ(report.complete, 6u);
  EXPECT_EQ(report.failed, 1u);
  EXPECT_EQ(report.missing, 1u);
  EXPECT_EQ(report.incomplete, 1u);
  EXPECT_EQ(report.corrupt, 0u);
  EXPECT_FALSE(fs::exists(report.index_path + ".tmp"));
  expect_stacks_match(report.index_path, sweep);

  // Copies: the stacks read the same without the run files.
  fs::remove_all(dir.str() + "/runs");
  expect_stacks_match(report.index_path, sweep);
}

std::string hex16_of(std::uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value));
  return text;
}

/// The lines of a summary.csv after its header, sorted.
std::vector<std::string> sorted_rows(const std::string& path) {
  std::ifstream csv(path);
  std::vector<std::string> rows;
  for (std::string line; std::getline(csv, line);) rows.push_back(line);
  rows.erase(rows.begin());
  std::sort(rows.begin(), rows.end());
  return rows;
}

TEST(Index, ShortRunsFirstAndConfigurationsInterleaved) {
  // The stacks grow when a longer run comes (B's 3 blocks first, then A's 5), and summary.csv
  // groups the runs of each configuration wherever they are: the same rows as in sweep order.
  TempDir dir("order");
  const SweepOnDisk sweep(dir.str());
  const IndexReport ordered = build_index(dir.str(), sweep.runs, {"s", {"Randomness"}});
  const std::vector<std::string> expected = sorted_rows(ordered.summary_path);
  SweepOnDisk shuffled = sweep;
  const std::size_t order[9] = {3, 0, 6, 4, 1, 7, 5, 2, 8};
  for (std::size_t r = 0; r < 9; ++r) {
    shuffled.runs[r] = sweep.runs[order[r]];
    shuffled.records[r] = sweep.records[order[r]];
  }
  const IndexReport report = build_index(dir.str(), shuffled.runs, {"s", {"Randomness"}});
  expect_stacks_match(report.index_path, shuffled);
  EXPECT_EQ(sorted_rows(report.summary_path), expected);
  std::ifstream csv(report.summary_path);
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  EXPECT_EQ(first.rfind(hex16_of(sweep.runs[3].config_hash) + ",0.9,", 0), 0u) << first;
}

TEST(Index, RunTableAndExternalLinks) {
  TempDir dir("table");
  const SweepOnDisk sweep(dir.str());
  const IndexReport report = build_index(dir.str(), sweep.runs, {"unit-sweep", {"Randomness"}});
  Id f(open_ro(report.index_path), H5Fclose);
  EXPECT_EQ(attr_string(f, "/", "format"), kIndexFormat);
  EXPECT_EQ(attr_string(f, "/", "sweep"), "unit-sweep");
  const auto keys = read_strings(f, "/run_table/key");
  ASSERT_EQ(keys.size(), 9u);
  const auto status = read_codes(f, "/run_table/status");
  const auto replicate = read_i64(f, "/run_table/replicate");
  const auto seed = read_all<std::uint64_t>(f, "/run_table/seed", H5T_NATIVE_UINT64);
  const auto wall = read_f64(f, "/run_table/wall_time_s");
  const auto randomness = read_f64(f, "/run_table/Randomness");
  const auto babble = read_i64(f, "/run_table/MAXBABBLE");
  const auto reason = read_strings(f, "/run_table/reason");
  const std::vector<RunState> expected{
      RunState::kComplete, RunState::kComplete, RunState::kComplete,
      RunState::kComplete, RunState::kComplete, RunState::kComplete,
      RunState::kFailed,   RunState::kMissing,  RunState::kIncomplete};
  for (std::size_t r = 0; r < 9; ++r) {
    EXPECT_EQ(keys[r], sweep.runs[r].key);
    EXPECT_EQ(status[r], static_cast<std::int8_t>(expected[r])) << r;
    EXPECT_EQ(replicate[r], sweep.runs[r].replicate);
    EXPECT_EQ(seed[r], sweep.runs[r].seed);
    EXPECT_EQ(randomness[r], sweep.runs[r].config.Randomness);
    EXPECT_EQ(babble[r], sweep.runs[r].config.MAXBABBLE);
    EXPECT_TRUE(r < 6 ? wall[r] == 1.25 : std::isnan(wall[r])) << r;
    // only complete runs are linked
    const std::string link = "/runs/" + sweep.runs[r].key;
    EXPECT_EQ(H5Lexists(f, link.c_str(), H5P_DEFAULT) > 0, r < 6) << r;
    if (r < 6) {
      EXPECT_EQ(attr_string(f, link, "key"), sweep.runs[r].key);  // resolved through the link
    }
  }
  EXPECT_EQ(reason[6], "exploded");
  const auto members = enum_members(f, "/run_table/status");
  for (int s = 0; s <= 4; ++s) EXPECT_EQ(members.at(s), run_state_name(static_cast<RunState>(s)));
  EXPECT_EQ(attr_strings(f, "/run_table", "varied_keys"),
            (std::vector<std::string>{"Randomness", "MAXBABBLE"}));  // axes first, then by name
}

// A folder of the flat layout of older versions (here every other run, the others in their
// subfolders): the index links and maps each run file where it is.
TEST(Index, AFolderOfTheFlatLayoutIsIndexedWhereItsFilesAre) {
  TempDir dir("flat");
  const SweepOnDisk sweep(dir.str());
  for (std::size_t r = 0; r < sweep.runs.size(); r += 2) {
    ilgm::test::move_to_flat_layout(dir.str(), sweep.runs[r].key);
  }
  const IndexReport report = build_index(dir.str(), sweep.runs, {"unit-sweep", {"Randomness"}});
  EXPECT_EQ(report.complete, 6u);
  EXPECT_EQ(report.failed, 1u);
  EXPECT_EQ(report.missing, 1u);
  EXPECT_EQ(report.incomplete, 1u);
  expect_stacks_match(report.index_path, sweep);
  Id f(open_ro(report.index_path), H5Fclose);
  const auto files = read_strings(f, "/run_table/file");
  ASSERT_EQ(files.size(), 9u);
  for (std::size_t r = 0; r < 9; ++r) {
    const std::string& key = sweep.runs[r].key;
    const std::string want = r >= 6       ? ""
                             : r % 2 == 0 ? "runs/" + key + ".h5"
                                          : "runs/" + key.substr(0, 2) + "/" + key + ".h5";
    EXPECT_EQ(files[r], want) << r;
    if (r < 6) {
      EXPECT_EQ(attr_string(f, "/runs/" + key, "key"), key);  // through the link
    }
  }
}

TEST(Index, SurvivesMovingTheResultsDirectory) {
  TempDir parent("move");
  const std::string before = parent.str() + "/a", after = parent.str() + "/b";
  fs::create_directories(before);
  const SweepOnDisk sweep(before);
  build_index(before, sweep.runs);
  fs::rename(before, after);
  expect_stacks_match(after + "/index.h5", sweep);
}

TEST(Index, EmptySweepGivesEmptyStacks) {
  TempDir dir("empty");
  const IndexReport report = build_index(dir.str(), {});
  Id f(open_ro(report.index_path), H5Fclose);
  EXPECT_EQ(dims_of(f, "/curves"), (std::vector<hsize_t>{0, 0, curve_metric_names().size()}));
  std::ifstream csv(report.summary_path);
  std::string header, extra;
  std::getline(csv, header);
  EXPECT_EQ(header, "config,curve,step,metric,n,mean,sd,ci95_low,ci95_high");
  EXPECT_FALSE(std::getline(csv, extra));
}

// ---- summary.csv -------------------------------------------------------------------------------

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

TEST(Index, SummaryAgainstHandComputedStatistics) {
  TempDir dir("summary");
  const SweepOnDisk sweep(dir.str());
  const IndexReport report = build_index(dir.str(), sweep.runs, {"s", {"Randomness"}});
  std::ifstream csv(report.summary_path);
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line, "config,Randomness,MAXBABBLE,curve,step,metric,n,mean,sd,ci95_low,ci95_high");
  std::map<std::string, std::vector<std::string>> rows;  // "<Randomness>|<curve>|<step>|<metric>"
  std::size_t count = 0;
  while (std::getline(csv, line)) {
    const auto f = split_csv(line);
    ASSERT_EQ(f.size(), 11u) << line;
    rows[f[1] + "|" + f[3] + "|" + f[4] + "|" + f[5]] = f;
    ++count;
  }
  const std::size_t nc = curve_metric_names().size(), nt = test_metric_names().size();
  // A: 5 blocks and 6 test points, B: 3 blocks and 4 test points, C: no complete run, no rows.
  EXPECT_EQ(count, (5 + 3) * nc + (6 + 4) * nt);
  EXPECT_EQ(rows.count("0.7|learning|0|success_rate"), 0u);

  // block 0 success rate of A: 0.2, 0.4, 0.9 -> mean 0.5, sd sqrt(0.13), t(0.975, 2) = 4.302653
  const auto& a = rows.at("0.5|learning|0|success_rate");
  EXPECT_EQ(a[0].size(), 16u);  // configuration hash in hex
  EXPECT_EQ(a[2], "500");
  EXPECT_EQ(a[6], "3");
  const double sd = std::sqrt(0.13), half = 4.302652729911 * sd / std::sqrt(3.0);
  EXPECT_NEAR(std::stod(a[7]), 0.5, 1e-15);
  EXPECT_NEAR(std::stod(a[8]), sd, 1e-15);
  EXPECT_NEAR(std::stod(a[9]), 0.5 - half, 1e-9);
  EXPECT_NEAR(std::stod(a[10]), 0.5 + half, 1e-9);

  // a metric of B summed by hand from the records (runs 3, 4, 5)
  const auto& b = rows.at("0.9|learning|2|mean_reward");
  double mean = 0, squares = 0;
  for (int r = 3; r < 6; ++r) mean += sweep.records[r].blocks[2].mean_reward / 3;
  for (int r = 3; r < 6; ++r) {
    squares += std::pow(sweep.records[r].blocks[2].mean_reward - mean, 2);
  }
  EXPECT_NEAR(std::stod(b[7]), mean, 1e-14);
  EXPECT_NEAR(std::stod(b[8]), std::sqrt(squares / 2), 1e-14);

  // no E in block 1 of any run: n = 0, NaN statistics
  const auto& e = rows.at("0.5|learning|1|mean_E");
  EXPECT_EQ(e[6], "0");
  EXPECT_EQ(e[7], "NaN");
  EXPECT_EQ(e[10], "NaN");

  // the test curve: success rate of the first test point, by hand
  const auto& t = rows.at("0.9|test|0|success_rate");
  double tm = 0;
  for (int r = 3; r < 6; ++r) tm += sweep.records[r].tests[0].success_rate / 3;
  EXPECT_EQ(t[6], "3");
  EXPECT_NEAR(std::stod(t[7]), tm, 1e-15);
}

// ---- Python readers ----------------------------------------------------------------------------

TEST(Index, H5pyReadsTheIndexAndTheRunFiles) {
  if (run_command("/usr/bin/python3 -c 'import h5py'").first != 0) {
    ILGM_SKIP_OR_FAIL("/usr/bin/python3 with h5py not available");
  }
  TempDir dir("h5py");
  const SweepOnDisk sweep(dir.str());
  const IndexReport report = build_index(dir.str(), sweep.runs);
  const RunSpec& spec = sweep.runs[1];
  const SyntheticRun& run = sweep.records[1];
  // Run from another directory, so relative links must resolve against the index's location.
  const std::string script = std::string(ILGM_SOURCE_DIR) + "/tests/store/read_with_h5py.py";
  const auto [status, out] = run_command("cd / && /usr/bin/python3 '" + script + "' '" +
                                         report.index_path + "' " + spec.key);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["curves_shape"],
            (std::vector<int>{9, 5, static_cast<int>(curve_metric_names().size())}));
  EXPECT_FALSE(j["curves_is_virtual"].get<bool>());  // copied
  EXPECT_EQ(j["metrics"].get<std::vector<std::string>>(), curve_metric_names());
  EXPECT_EQ(j["status"][6], "failed");
  EXPECT_EQ(j["status"][8], "incomplete");
  EXPECT_EQ(j["keys"][1], spec.key);
  // curves[1, :, success_rate] as copied; NaN rows for run 7 (missing)
  const std::size_t m = 3;  // success_rate
  ASSERT_EQ(curve_metric_names()[m], "success_rate");
  for (std::size_t b = 0; b < 5; ++b) {
    EXPECT_EQ(j["curves"][1][b][m].get<double>(), run.blocks[b].success_rate);
    EXPECT_TRUE(j["curves"][7][b][m].is_null());
    EXPECT_EQ(j["success_rate"][b].get<double>(), run.blocks[b].success_rate);
  }
  EXPECT_TRUE(j["curves"][4][3][m].is_null());  // B has 3 blocks: padded
  EXPECT_TRUE(j["mean_E"][1].is_null());
  EXPECT_EQ(j["linked_key"], spec.key);
  EXPECT_EQ(j["complete"], 1);
  EXPECT_EQ(j["seed"].get<std::uint64_t>(), spec.seed);
  EXPECT_EQ(j["W_HR_shape"], (std::vector<int>{6, 5, 6}));
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(j["W_HR_first"][k].get<double>(), run.snapshots[0].W_HR(0, k));
  EXPECT_EQ(j["joint_names"].get<std::vector<std::string>>(), joint_names());
  EXPECT_EQ(j["config_json_randomness"].get<double>(), spec.config.Randomness);
  EXPECT_EQ(j["config_Randomness"].get<double>(), spec.config.Randomness);
  EXPECT_EQ(j["config_use_VR_type"], "bool_");  // h5py maps the bool enum to numpy.bool_
  EXPECT_EQ(j["config_use_VR"].get<bool>(), spec.config.use_VR);
  EXPECT_EQ(j["config_list"].get<std::vector<double>>(),
            (std::vector<double>(spec.config.hand_locMER_range_deg.begin(),
                                 spec.config.hand_locMER_range_deg.end())));
  EXPECT_EQ(j["outcome_codes"]["unstable"], static_cast<int>(sim::Outcome::kUnstable));
  EXPECT_EQ(j["units"], "1");
}

}  // namespace
}  // namespace ilgm::engine
