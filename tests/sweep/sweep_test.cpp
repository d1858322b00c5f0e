// Sweep files -> run lists: expansion, identity of runs, overrides, base files, errors, shards.
#include "ilgm/sweep/sweep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include "ilgm/core/hash.hpp"
#include "ilgm/core/rng.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

using Keyed = std::map<std::string, std::uint64_t>;  // key -> seed

Keyed keyed(const Sweep& s) {
  Keyed out;
  for (const auto& r : s.runs) out[r.key] = r.seed;
  return out;
}

class SweepTest : public ::testing::Test {
 protected:
  test::TempDir dir_;
  std::string write(const std::string& name, const std::string& text) {
    return dir_.write(name, text);
  }
};

// ---- expansion ----------------------------------------------------------------------------------

TEST_F(SweepTest, ProductExpandsLikeNestedLoopsWithReplicatesInnermost) {
  const auto path = write("grid.toml", R"(
name = "grid"
base = "SE1a"
master_seed = 2004
[set]
MAXBABBLE = 600
[product]
Randomness = [0.5, 0.85]
eta = [0.1, 0.2, 0.3]
[seeds]
replicates = 2
)");
  const Sweep s = load_sweep(path);
  EXPECT_EQ(s.name, "grid");
  EXPECT_EQ(s.base, "SE1a");
  EXPECT_EQ(s.master_seed, 2004u);
  EXPECT_EQ(s.output.dir, "results/grid");
  EXPECT_EQ(s.axes, (std::vector<std::string>{"Randomness", "eta"}));
  std::vector<RunSpec> expected;
  for (double randomness : {0.5, 0.85}) {
    for (double eta : {0.1, 0.2, 0.3}) {
      Config c = preset("SE1a");
      c.MAXBABBLE = 600;
      c.Randomness = randomness;
      c.eta = eta;
      for (std::int64_t r : {0, 1}) {
        expected.push_back(make_run(c, r, 2004));
        expected.back().varied = {{"Randomness", randomness}, {"eta", eta}};
      }
    }
  }
  ASSERT_EQ(s.runs.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(s.runs[i].key, expected[i].key) << i;
    EXPECT_EQ(s.runs[i].seed, expected[i].seed) << i;
    EXPECT_EQ(s.runs[i].replicate, expected[i].replicate) << i;
    EXPECT_EQ(s.runs[i].config_json, expected[i].config_json) << i;
    EXPECT_EQ(s.runs[i].varied, expected[i].varied) << i;
  }
}

TEST_F(SweepTest, KeyAndSeedFollowTheDocumentedFormulas) {
  const Sweep s =
      load_sweep(write("one.toml", "base = \"SE2\"\nmaster_seed = 99\n[seeds]\nlist = [5]\n"));
  ASSERT_EQ(s.runs.size(), 1u);
  const RunSpec& run = s.runs[0];
  EXPECT_EQ(run.config_json, canonical_json(preset("SE2")));
  const std::string identity = identity_json(preset("SE2"));
  EXPECT_NE(identity, run.config_json);
  EXPECT_EQ(identity.find("posture_samples"), std::string::npos);
  EXPECT_NE(identity.find("Randomness"), std::string::npos);
  EXPECT_EQ(run.config_hash, sha256_u64(identity));
  EXPECT_EQ(run.key, sha256_hex(identity + "\n5").substr(0, 16));
  EXPECT_EQ(run.seed, derive_seed({99, sha256_u64(identity), 5}));
  EXPECT_EQ(s.name, "one");  // file stem
  EXPECT_TRUE(run.varied.empty());
}

TEST_F(SweepTest, ZipGroupsPairElementwiseAndCombineAsAProduct) {
  const auto path = write("zip.toml", R"(
base = "SE2"
[product]
Randomness = [0.9, 1.0]
[[zip]]
costThreshold = [0.7, 0.8, 0.8]
palmThreshold = [125, 150, 175]
[[zip]]
negReinforcement = [-0.1, -0.05]
)");
  const Sweep s = load_sweep(path);
  EXPECT_EQ(s.axes, (std::vector<std::string>{"Randomness", "costThreshold", "palmThreshold",
                                              "negReinforcement"}));
  ASSERT_EQ(s.runs.size(), 2u * 3u * 2u);
  const std::vector<std::pair<double, double>> pairs{{0.7, 125}, {0.8, 150}, {0.8, 175}};
  std::size_t i = 0;
  for (double randomness : {0.9, 1.0}) {
    for (const auto& [cost, palm] : pairs) {
      for (double neg : {-0.1, -0.05}) {
        const Config& c = s.runs[i++].config;
        EXPECT_EQ(c.Randomness, randomness);
        EXPECT_EQ(c.costThreshold, cost);
        EXPECT_EQ(c.palmThreshold, palm);
        EXPECT_EQ(c.negReinforcement, neg);
      }
    }
  }
}

std::vector<double> values_of(const Sweep& s, const std::string& key) {
  std::vector<double> out;
  for (const auto& r : s.runs) out.push_back(std::get<double>(r.varied.at(key)));
  return out;
}

TEST_F(SweepTest, RangesAreInclusiveAndFloatStepsGiveTheTypedDecimals) {
  const Sweep a = load_sweep(write("a.toml",
                                   "base = \"SE1a\"\n[product]\nnegReinforcement = { start = -0.1, "
                                   "stop = 0.0, step = 0.05 }\n"));
  EXPECT_EQ(values_of(a, "negReinforcement"), (std::vector<double>{-0.1, -0.05, 0.0}));
  // 0.1 + 2 * 0.1 is 0.30000000000000004 in binary; the range must give the literal 0.3, so a
  // range and the list of its values are the same runs.
  const Sweep range = load_sweep(write(
      "r.toml", "base = \"SE1a\"\n[product]\neta = { start = 0.1, stop = 0.3, step = 0.1 }\n"));
  const Sweep list =
      load_sweep(write("l.toml", "base = \"SE1a\"\n[product]\neta = [0.1, 0.2, 0.3]\n"));
  EXPECT_EQ(values_of(range, "eta"), (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(keyed(range), keyed(list));
  const Sweep down = load_sweep(write(
      "d.toml", "base = \"SE1a\"\n[product]\neta = { start = 0.3, stop = 0.1, step = -0.1 }\n"));
  EXPECT_EQ(values_of(down, "eta"), (std::vector<double>{0.3, 0.2, 0.1}));
  // stop not on the grid: the last value is the last step before it
  const Sweep partial = load_sweep(write(
      "p.toml", "base = \"SE1a\"\n[product]\neta = { start = 0.1, stop = 0.35, step = 0.1 }\n"));
  EXPECT_EQ(values_of(partial, "eta"), (std::vector<double>{0.1, 0.2, 0.3}));
  const Sweep ints = load_sweep(
      write("i.toml",
            "base = \"SE1a\"\n[product]\nMAXBABBLE = { start = 200, stop = 1000, step = 400 }\n"));
  std::vector<std::int64_t> babble;
  for (const auto& r : ints.runs) babble.push_back(r.config.MAXBABBLE);
  EXPECT_EQ(babble, (std::vector<std::int64_t>{200, 600, 1000}));
}

TEST_F(SweepTest, LinspaceEqualsTheListOfItsValues) {
  const Sweep lin = load_sweep(
      write("lin.toml", "base = \"SE1a\"\n[product]\neta = { linspace = [0.1, 0.5, 5] }\n"));
  const Sweep list = load_sweep(
      write("list.toml", "base = \"SE1a\"\n[product]\neta = [0.1, 0.2, 0.3, 0.4, 0.5]\n"));
  EXPECT_EQ(values_of(lin, "eta"), (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5}));
  EXPECT_EQ(keyed(lin), keyed(list));
  const Sweep one = load_sweep(
      write("one.toml", "base = \"SE1a\"\n[product]\neta = { linspace = [0.3, 0.9, 1] }\n"));
  EXPECT_EQ(values_of(one, "eta"), (std::vector<double>{0.3}));
  const Sweep whole = load_sweep(
      write("w.toml", "base = \"SE1a\"\n[product]\nMAXBABBLE = { linspace = [100, 300, 3] }\n"));
  ASSERT_EQ(whole.runs.size(), 3u);
  EXPECT_EQ(std::get<std::int64_t>(whole.runs[1].varied.at("MAXBABBLE")), 200);
}

TEST_F(SweepTest, SeedsAxisCountOrListAndNeverAModelParameter) {
  const Sweep count = load_sweep(write("c.toml", "base = \"SE1a\"\n[seeds]\nreplicates = 3\n"));
  const Sweep list = load_sweep(write("l.toml", "base = \"SE1a\"\n[seeds]\nlist = [0, 3, 7]\n"));
  const Sweep none = load_sweep(write("n.toml", "base = \"SE1a\"\n"));
  std::vector<std::int64_t> reps;
  for (const auto& r : count.runs) reps.push_back(r.replicate);
  EXPECT_EQ(reps, (std::vector<std::int64_t>{0, 1, 2}));
  reps.clear();
  for (const auto& r : list.runs) reps.push_back(r.replicate);
  EXPECT_EQ(reps, (std::vector<std::int64_t>{0, 3, 7}));
  ASSERT_EQ(none.runs.size(), 1u);
  EXPECT_EQ(none.runs[0].replicate, 0);
  // same configuration and replicate -> same run, whichever way the replicates are written
  EXPECT_EQ(count.runs[0].key, list.runs[0].key);
  EXPECT_EQ(count.runs[0].seed, list.runs[0].seed);
  EXPECT_TRUE(count.axes.empty());
  for (const auto& r : count.runs) EXPECT_EQ(r.config_json, count.runs[0].config_json);
}

TEST_F(SweepTest, ListTypedKeysAreValuesInSetAndListsOfListsInAnAxis) {
  const Sweep s = load_sweep(write("plate.toml", R"(
base = "SE2"
[set]
object = "plate"
plate_size = [150, 150, 30]
[product]
hand_locMER_range_deg = [[-30, 90], [-20, 80]]
)"));
  ASSERT_EQ(s.runs.size(), 2u);
  EXPECT_EQ(s.runs[0].config.plate_size, (std::array<double, 3>{150, 150, 30}));
  EXPECT_EQ(s.runs[1].config.hand_locMER_range_deg, (std::array<double, 2>{-20, 80}));
  EXPECT_EQ(std::get<std::vector<double>>(s.runs[1].varied.at("hand_locMER_range_deg")),
            (std::vector<double>{-20, 80}));
}

// ---- overrides ----------------------------------------------------------------------------------

constexpr const char* kGrid = R"(
name = "g"
base = "SE1a"
master_seed = 1
[set]
MAXBABBLE = 600
[product]
Randomness = [0.5, 0.85]
[[zip]]
costThreshold = [0.7, 0.8]
palmThreshold = [125, 150]
[seeds]
replicates = 2
)";

TEST_F(SweepTest, SetOverridesAFixedKey) {
  const auto path = write("g.toml", kGrid);
  const Sweep s = load_sweep(path, {"MAXBABBLE=800", "eta = 0.25"});
  ASSERT_EQ(s.runs.size(), 8u);
  for (const auto& r : s.runs) {
    EXPECT_EQ(r.config.MAXBABBLE, 800);
    EXPECT_EQ(r.config.eta, 0.25);
  }
  EXPECT_EQ(load_sweep(path, {"MAXBABBLE=700", "MAXBABBLE=900"}).runs[0].config.MAXBABBLE,
            900);  // last wins
}

TEST_F(SweepTest, SetOnASweptKeyFixesItAndKeepsTheRunsIdentity) {
  const auto path = write("g.toml", kGrid);
  const Keyed full = keyed(load_sweep(path));
  const Sweep fixed = load_sweep(path, {"Randomness=0.5"});
  EXPECT_EQ(fixed.axes, (std::vector<std::string>{"costThreshold", "palmThreshold"}));
  ASSERT_EQ(fixed.runs.size(), 4u);
  for (const auto& r : fixed.runs) {
    EXPECT_EQ(r.config.Randomness, 0.5);
    EXPECT_EQ(r.varied.count("Randomness"), 0u);
    ASSERT_EQ(full.count(r.key), 1u) << "a run of the full sweep";
    EXPECT_EQ(full.at(r.key), r.seed);
  }
  // a zip column: fixed, its partner still varies
  const Sweep zip = load_sweep(path, {"palmThreshold=140"});
  EXPECT_EQ(zip.axes, (std::vector<std::string>{"Randomness", "costThreshold"}));
  ASSERT_EQ(zip.runs.size(), 8u);
  std::set<double> costs;
  for (const auto& r : zip.runs) {
    EXPECT_EQ(r.config.palmThreshold, 140.0);
    costs.insert(r.config.costThreshold);
  }
  EXPECT_EQ(costs, (std::set<double>{0.7, 0.8}));
}

// ---- identity is stable ------------------------------------------------------------------------

// What a run records or how it is tested is not what it is: the same keys and seeds.
TEST_F(SweepTest, RunOptionsLeaveEveryKeyAndSeedUnchanged) {
  const auto path = write("g.toml", kGrid);
  const Keyed plain = keyed(load_sweep(path));
  const Sweep recorded =
      load_sweep(path, {"posture_samples=0", "record_attempts=true", "snapshot_every=50",
                        "curve_block=25", "test_attempts=7", "fail_at_attempt=99"});
  ASSERT_EQ(recorded.runs.size(), plain.size());
  for (const auto& r : recorded.runs) {
    ASSERT_EQ(plain.count(r.key), 1u) << r.key;
    EXPECT_EQ(plain.at(r.key), r.seed);
    EXPECT_EQ(r.config.posture_samples, 0);
    EXPECT_TRUE(r.config.record_attempts);
  }
  const Sweep other = load_sweep(path, {"eta=0.25"});
  for (const auto& r : other.runs) EXPECT_EQ(plain.count(r.key), 0u) << "a science key";
}

TEST_F(SweepTest, AddingAnAxisValueOrReplicateLeavesExistingRunsUnchanged) {
  const Sweep small = load_sweep(write("s.toml", kGrid));
  std::string bigger = kGrid;
  bigger.replace(bigger.find("[0.5, 0.85]"), 11, "[0.5, 0.7, 0.85]");
  bigger.replace(bigger.find("replicates = 2"), 14, "replicates = 3");
  const Sweep big = load_sweep(write("b.toml", bigger));
  ASSERT_EQ(big.runs.size(), 3u * 2u * 3u);
  const Keyed all = keyed(big);
  for (const auto& r : small.runs) {
    ASSERT_EQ(all.count(r.key), 1u) << r.key;
    EXPECT_EQ(all.at(r.key), r.seed) << r.key;
  }
}

TEST_F(SweepTest, ReorderingTheFileLeavesEveryRunUnchanged) {
  const Sweep original = load_sweep(write("o.toml", kGrid));
  // top-level keys, tables, keys inside tables and values inside axes all in another order
  const Sweep moved = load_sweep(write("m.toml", R"(
master_seed = 1
base = "SE1a"
name = "g"
[seeds]
replicates = 2
[[zip]]
palmThreshold = [150, 125]
costThreshold = [0.8, 0.7]
[product]
Randomness = [0.85, 0.5]
[set]
MAXBABBLE = 600
)"));
  EXPECT_EQ(original.runs.size(), 8u);
  EXPECT_EQ(keyed(original), keyed(moved));
}

// ---- base sweep files ---------------------------------------------------------------------------

TEST_F(SweepTest, BaseSweepFilesPassOnTheirBaseAndFixedSettingsOnly) {
  write("parent.toml", R"(
base = "SE1b"
master_seed = 5
[set]
MAXBABBLE = 2000
eta = 0.3
[product]
Randomness = [0.5, 0.6]
)");
  const auto child = write("sub/child.toml", R"(
base = "../parent.toml"
[set]
eta = 0.4
)");
  const Sweep s = load_sweep(child);
  EXPECT_EQ(s.base, "../parent.toml");
  EXPECT_EQ(s.master_seed, 0u);  // not inherited
  ASSERT_EQ(s.runs.size(), 1u);  // the parent's axes are not inherited
  Config expected = preset("SE1b");
  expected.MAXBABBLE = 2000;
  expected.eta = 0.4;
  EXPECT_EQ(s.runs[0].config_json, canonical_json(expected));
}

// ---- bad input ----------------------------------------------------------------------------------

struct BadCase {
  const char* label;
  const char* text;
  int line;
  const char* key;
  const char* says;
};

void PrintTo(const BadCase& c, std::ostream* out) { *out << c.label; }

class BadInput : public SweepTest, public ::testing::WithParamInterface<BadCase> {};

TEST_P(BadInput, NamesFileLineAndKey) {
  const BadCase& c = GetParam();
  const std::string path = write(std::string(c.label) + ".toml", c.text);
  try {
    load_sweep(path);
    FAIL() << "no error for " << c.label;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ":" + std::to_string(c.line) + ":"), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::string("key '") + c.key + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sweep, BadInput,
    ::testing::Values(
        BadCase{"unknown_key", "base = \"SE1a\"\n[set]\nRandomnes = 0.5\n", 3, "Randomnes",
                "did you mean 'Randomness'"},
        BadCase{"unknown_axis_key", "base = \"SE1a\"\n[product]\nnegReinforcment = [0.1]\n", 3,
                "negReinforcment", "did you mean 'negReinforcement'"},
        BadCase{"wrong_type", "base = \"SE1a\"\n[set]\nMAXBABBLE = 2.5\n", 3, "MAXBABBLE",
                "wrong type"},
        BadCase{"wrong_type_in_axis",
                "base = \"SE1a\"\n[product]\nRandomness = [0.5,\n  \"high\"]\n", 4, "Randomness",
                "wrong type"},
        BadCase{"out_of_range", "base = \"SE1a\"\n[product]\nRandomness = [0.5, 1.5]\n", 3,
                "Randomness", "out of range"},
        BadCase{
            "out_of_range_range",
            "base = \"SE1a\"\n[product]\nRandomness = { start = 0.5, stop = 1.5, step = 0.5 }\n", 3,
            "Randomness", "out of range"},
        BadCase{"unequal_zip",
                "base = \"SE1a\"\n[[zip]]\ncostThreshold = [0.7, 0.8]\npalmThreshold = [125, 150, "
                "175]\n",
                4, "palmThreshold", "unequal length"},
        BadCase{"empty_axis", "base = \"SE1a\"\n[product]\neta = []\n", 3, "eta", "empty"},
        BadCase{"empty_range",
                "base = \"SE1a\"\n[product]\neta = { start = 0.3, stop = 0.1, step = 0.1 }\n", 3,
                "eta", "empty"},
        BadCase{"zero_replicates", "base = \"SE1a\"\n[seeds]\nreplicates = 0\n", 3, "replicates",
                "empty sweep"},
        BadCase{"empty_seed_list", "base = \"SE1a\"\n[seeds]\nlist = []\n", 3, "list",
                "empty sweep"},
        BadCase{"swept_twice",
                "base = \"SE1a\"\n[product]\neta = [0.1, 0.2]\n[[zip]]\neta = [0.3]\n", 5, "eta",
                "swept twice"},
        BadCase{"fixed_and_swept",
                "base = \"SE1a\"\n[set]\neta = 0.3\n[product]\neta = [0.1, 0.2]\n", 5, "eta",
                "both fixed and swept"},
        BadCase{"unknown_preset", "\nbase = \"SE1\"\n", 2, "base", "did you mean 'SE1a'"},
        BadCase{"missing_base_file", "base = \"nowhere.toml\"\n", 1, "base", "no such file"},
        BadCase{"duplicate_values", "base = \"SE1a\"\n[product]\nRandomness = [1, 0.5, 1.0]\n", 3,
                "Randomness", "duplicate value"},
        BadCase{
            "duplicate_zip_rows",
            "base = \"SE1a\"\n[[zip]]\ncostThreshold = [0.7, 0.7]\npalmThreshold = [125, 125]\n", 2,
            "costThreshold", "identical"},
        BadCase{"duplicate_replicate", "base = \"SE1a\"\n[seeds]\nlist = [0, 1, 0]\n", 3, "list",
                "duplicate replicate"},
        BadCase{"unknown_top_level_key", "base = \"SE1a\"\nmaster_sed = 3\n", 2, "master_sed",
                "did you mean 'master_seed'"},
        BadCase{"unknown_top_level_table", "base = \"SE1a\"\n[products]\neta = [0.1]\n", 2,
                "products", "did you mean 'product'"},
        BadCase{"config_key_at_top_level", "base = \"SE1a\"\neta = 0.1\n", 2, "eta",
                "put it in [set]"},
        BadCase{"unknown_seeds_key", "base = \"SE1a\"\n[seeds]\nreplicate = 3\n", 3, "replicate",
                "did you mean 'replicates'"},
        BadCase{"unknown_output_key", "base = \"SE1a\"\n[output]\ncompresion = 3\n", 3,
                "compresion", "did you mean 'compression'"},
        BadCase{"weights_compression_range",
                "base = \"SE1a\"\n[output]\nweights_compression = 10\n", 3,
                "weights_compression", "out of range [0, 9]"},
        BadCase{"list_in_set", "base = \"SE1a\"\n[set]\nRandomness = [0.5, 0.6]\n", 3, "Randomness",
                "[product]"},
        BadCase{"flat_list_key_axis", "base = \"SE1a\"\n[product]\nplate_size = [150, 150, 30]\n",
                3, "plate_size", "list of lists"},
        BadCase{"linspace_not_whole",
                "base = \"SE1a\"\n[product]\nMAXBABBLE = { linspace = [100, 201, 3] }\n", 3,
                "MAXBABBLE", "not an integer"},
        BadCase{"invalid_config", "base = \"SE1a\"\n[product]\nMAXBABBLE = [50, 1000]\n", 3,
                "snapshot_every",
                "must not exceed MAXBABBLE (50) (snapshot_every = 100 is the value of preset SE1a) "
                "(in the run with MAXBABBLE = 50)"},
        BadCase{"run_option_axis",
                "base = \"SE1a\"\n[product]\nRandomness = [0.5, 0.6]\nposture_samples = [0, 16]\n",
                4, "posture_samples", "is a run option"},
        BadCase{"run_option_zip",
                "base = \"SE1a\"\n[[zip]]\nRandomness = [0.5, 0.6]\ntest_attempts = [10, 20]\n",
                4, "test_attempts", "is a run option"},
        BadCase{"missing_base", "name = \"x\"\n", 1, "base", "missing"},
        // 10^9 H units: would pass and then fail every run with an internal error.
        BadCase{"learner_memory",
                "base = \"SE1b\"\n[set]\nhand_locMER_code_len = 1000\nhand_locPAR_code_len = "
                "1000\nhand_locRAD_code_len = 1000\n",
                3, "hand_locMER_code_len",
                "GiB per learner (docs/SWEEPS.md, \"Limits\"): W_HR [R x H = 726 x 1000000000] "
                "alone needs 26.4 TiB, from hand_locMER_code_len = 1000, hand_locPAR_code_len = "
                "1000, hand_locRAD_code_len = 1000, hand_rotBANK_code_len = 11"}),
    [](const auto& info) { return std::string(info.param.label); });

TEST_F(SweepTest, SyntaxErrorsGiveFileLineAndColumn) {
  const auto path = write("syntax.toml", "base = \"SE1a\"\n[set]\nMAXBABBLE = = 3\n");
  try {
    load_sweep(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:13: TOML syntax error"), std::string::npos)
        << e.what();
  }
}

TEST_F(SweepTest, BaseCycleIsAnError) {
  const auto a = write("a.toml", "base = \"b.toml\"\n");
  write("b.toml", "\nbase = \"a.toml\"\n");
  try {
    load_sweep(a);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("b.toml:2: key 'base': base cycle"), std::string::npos) << msg;
  }
}

TEST_F(SweepTest, ErrorsInABaseFileNameThatFile) {
  write("parent.toml", "base = \"SE1a\"\n[set]\n\neta = -1\n");
  const auto child = write("child.toml", "base = \"parent.toml\"\n");
  try {
    load_sweep(child);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("parent.toml:4: key 'eta': value -1"), std::string::npos)
        << e.what();
  }
}

TEST_F(SweepTest, MissingOrUnreadableFile) {
  const std::string missing = dir_.path("missing.toml");
  try {
    load_sweep(missing);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_sweep(dir_.path("")), InputError);  // a directory
}

// ---- limits at the door (docs/SWEEPS.md, "Limits") --------------------------------------------

std::string error_of(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    load_sweep(path, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST_F(SweepTest, AFileStemIsCheckedLikeAnExplicitName) {
  // "...toml" has stem "..": the sweep would write into results/.. (and its summary.csv).
  const auto dots = write("...toml", "base = \"SE1a\"\n");
  const std::string msg = error_of(dots);
  EXPECT_NE(msg.find(dots + ": the file name gives the sweep name '..'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rename the file or write name ="), std::string::npos) << msg;
  EXPECT_NE(error_of(write("a b.toml", "base = \"SE1a\"\n")).find("sweep name 'a b'"),
            std::string::npos);
  // an explicit valid name makes the stem irrelevant; a base file's stem names nothing
  EXPECT_EQ(load_sweep(write("x y.toml", "name = \"xy\"\nbase = \"SE1a\"\n")).name, "xy");
  EXPECT_EQ(load_sweep(write("child.toml", "base = \"...toml\"\n")).name, "child");
}

TEST_F(SweepTest, OnlyRegularFilesBelowTheSizeLimitAreRead) {
  // A device or a FIFO could be read forever (/dev/zero) or block. /dev/null stands for them
  // here: before the fix it read as an empty file (a missing base), /dev/zero would have filled
  // the memory.
  std::string msg = error_of("/dev/null");
  EXPECT_NE(msg.find("cannot read sweep file '/dev/null': it is not a regular file"),
            std::string::npos)
      << msg;
  const auto device = write("device.toml", "\nbase = \"/dev/null\"\n");
  msg = error_of(device);
  EXPECT_NE(msg.find(device + ":2: key 'base': cannot read base sweep file '/dev/null': it is not "
                              "a regular file"),
            std::string::npos)
      << msg;
  // 1 MiB is read, one byte more is not (a comment makes the size).
  const std::string head = "base = \"SE1a\"\n#";
  const std::string fits(std::size_t{1} << 20, 'x');
  const auto at_limit = write("limit.toml", head + fits.substr(head.size() + 1) + "\n");
  ASSERT_EQ(std::filesystem::file_size(at_limit), std::uintmax_t{1} << 20);
  EXPECT_EQ(load_sweep(at_limit).runs.size(), 1u);
  const auto over = write("over.toml", head + fits.substr(head.size()) + "\n");
  msg = error_of(over);
  EXPECT_NE(msg.find("cannot read sweep file '" + over +
                     "': larger than the limit of 1048576 bytes (1 MiB)"),
            std::string::npos)
      << msg;
  const auto via_base = write("via.toml", "base = \"over.toml\"\n");
  EXPECT_NE(error_of(via_base).find("cannot read base sweep file"), std::string::npos);
}

TEST_F(SweepTest, ASweepBeyondTheRunLimitIsRefusedBeforeItExpands) {
  // A three-line file must not make every task of a Slurm array plan ten million runs.
  std::string msg =
      error_of(write("many.toml", "base = \"SE1a\"\n[seeds]\nreplicates = 10000000\n"));
  EXPECT_NE(msg.find("many.toml:3: key 'replicates': value 10000000 out of range [1, 1000000]"),
            std::string::npos)
      << msg;
  msg = error_of(write("range.toml",
                       "base = \"SE1a\"\n[product]\n"
                       "MAXBABBLE = { start = 1000, stop = 1001000, step = 1 }\n"));
  EXPECT_NE(msg.find("range.toml:3: key 'MAXBABBLE': range has more values than a sweep may have "
                     "runs (1000000); check the step"),
            std::string::npos)
      << msg;
  msg = error_of(write("lin.toml",
                       "base = \"SE1a\"\n[product]\n"
                       "Randomness = { linspace = [0, 1, 1000001] }\n"));
  EXPECT_NE(msg.find("linspace count 1000001 is more than a sweep may have runs (1000000)"),
            std::string::npos)
      << msg;
  // 1000 values x 1001 replicates: refused from the sizes alone, before any run is made
  const auto grid = write("grid.toml",
                          "base = \"SE1a\"\n[product]\n"
                          "MAXBABBLE = { start = 1000, stop = 1999, step = 1 }\n"
                          "[seeds]\nreplicates = 1001\n");
  msg = error_of(grid);
  EXPECT_NE(msg.find(grid + ": the sweep expands to more than 1000000 runs (docs/SWEEPS.md, "
                            "\"Limits\"); check the axes"),
            std::string::npos)
      << msg;

  // The same checks at a limit of 10 runs: 10 pass, 11 do not, wherever the runs come from.
  const SweepLimits ten{10};
  auto error_at_ten = [&](const std::string& path, const std::vector<std::string>& overrides = {}) {
    try {
      load_sweep(path, overrides, ten);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto five_by_two = write("ten.toml",
                                 "base = \"SE1a\"\n[product]\neta = [0.1, 0.2, 0.3, 0.4, 0.5]\n"
                                 "[seeds]\nreplicates = 2\n");
  EXPECT_EQ(load_sweep(five_by_two, {}, ten).runs.size(), 10u);
  EXPECT_NE(error_at_ten(write("r11.toml", "base = \"SE1a\"\n[seeds]\nreplicates = 11\n"))
                .find("value 11 out of range [1, 10]"),
            std::string::npos);
  EXPECT_EQ(load_sweep(write("r10.toml", "base = \"SE1a\"\n[seeds]\nreplicates = 10\n"), {}, ten)
                .runs.size(),
            10u);
  EXPECT_NE(error_at_ten(write("range11.toml",
                               "base = \"SE1a\"\n[product]\n"
                               "MAXBABBLE = { start = 100, stop = 110, step = 1 }\n"))
                .find("range has more values than a sweep may have runs (10)"),
            std::string::npos);
  const auto four_by_three = write("twelve.toml",
                                   "base = \"SE1a\"\n[product]\n"
                                   "eta = [0.1, 0.2, 0.3, 0.4]\n[seeds]\nreplicates = 3\n");
  EXPECT_NE(error_at_ten(four_by_three).find("the sweep expands to more than 10 runs"),
            std::string::npos);
  // counted after the overrides: fixing the axis leaves 3 runs
  EXPECT_EQ(load_sweep(four_by_three, {"eta=0.5"}, ten).runs.size(), 3u);
  // a base sweep file is read with the same limits (its axes are not inherited, but read)
  write("wide_base.toml",
        "base = \"SE1a\"\n[product]\n"
        "MAXBABBLE = { start = 100, stop = 110, step = 1 }\n");
  EXPECT_NE(error_at_ten(write("child.toml", "base = \"wide_base.toml\"\n"))
                .find("range has more values than a sweep may have runs (10)"),
            std::string::npos);
}

TEST_F(SweepTest, TheLearnerMemoryBoundIsCheckedOnEveryRunOfTheGrid) {
  // Only the grid point with 1000 x 1000 H units is too large; the error says which one.
  const auto path = write("big.toml",
                          "base = \"SE1a\"\n[set]\nhand_locPAR_code_len = 1000\n"
                          "hand_locRAD_code_len = 1000\n[product]\n"
                          "hand_locMER_code_len = [1, 1000]\n");
  const std::string msg = error_of(path);
  EXPECT_NE(msg.find(path + ":6: key 'hand_locMER_code_len': a learner would need about "),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("W_AH [H x A = 1000000000 x 1] alone needs 37.3 GiB, from "
                     "hand_locMER_code_len = 1000, hand_locPAR_code_len = 1000, "
                     "hand_locRAD_code_len = 1000; make these code lengths smaller"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("(in the run with hand_locMER_code_len = 1000)"), std::string::npos) << msg;
  // the same through --set, and the smaller point alone passes (10^6 H units, 38 MiB)
  EXPECT_NE(error_of(path, {"hand_locMER_code_len=1000"})
                .find("--set: key 'hand_locMER_code_len': a learner would need"),
            std::string::npos);
  EXPECT_EQ(load_sweep(path, {"hand_locMER_code_len=1"}).runs.size(), 1u);
}

TEST_F(SweepTest, BadOverridesNameTheFlagAndKey) {
  const auto path = write("g.toml", kGrid);
  auto message = [&](const std::string& override_) {
    try {
      load_sweep(path, {override_});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("Randomnes=0.5")
                .find("--set: key 'Randomnes': unknown key (did you mean 'Randomness'?)"),
            std::string::npos);
  EXPECT_NE(message("Randomness=abc").find("--set: key 'Randomness': cannot read 'abc'"),
            std::string::npos);
  EXPECT_NE(message("Randomness=2").find("--set: key 'Randomness': value 2 out of range"),
            std::string::npos);
  EXPECT_NE(message("Randomness").find("expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(
      message("snapshot_every=700").find("--set: key 'snapshot_every': must not exceed MAXBABBLE"),
      std::string::npos);
  // fixing a zip column so that two rows become equal
  const auto z =
      write("z.toml",
            "base = \"SE1a\"\n[[zip]]\ncostThreshold = [0.7, 0.7]\npalmThreshold = [125, 150]\n");
  try {
    load_sweep(z, {"palmThreshold=125"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(z + ":2: key 'costThreshold': after --set palmThreshold"),
              std::string::npos)
        << e.what();
  }
}

// ---- the committed sweeps -----------------------------------------------------------------------

TEST(CommittedSweeps, EveryFileInSweepsParses) {
  std::size_t files = 0;
  for (const auto& entry :
       std::filesystem::recursive_directory_iterator(ILGM_SOURCE_DIR "/sweeps")) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    SCOPED_TRACE(entry.path().string());
    const Sweep s = load_sweep(entry.path());
    EXPECT_FALSE(s.runs.empty());
    EXPECT_EQ(s.output.dir, "results/" + s.name);
  }
  EXPECT_GE(files, 25u);  // sweeps/, sweeps/paper/, sweeps/diagnosis/
}

TEST(CommittedSweeps, TheExampleOfDocsSweepsMdExpandsAsDocumented) {
  std::ifstream doc(ILGM_SOURCE_DIR "/docs/SWEEPS.md");
  std::string line, example;
  bool inside = false;
  while (std::getline(doc, line)) {
    if (line == "```toml") {
      inside = example.empty();
    } else if (line == "```") {
      inside = false;
    } else if (inside) {
      example += line + "\n";
    }
  }
  ASSERT_FALSE(example.empty());
  test::TempDir tmp;
  const Sweep s = load_sweep(tmp.write("example.toml", example));
  EXPECT_EQ(s.name, "example");
  EXPECT_EQ(s.runs.size(), 960u);
  EXPECT_EQ(s.runs[0].config.plate_size, (std::array<double, 3>{150, 150, 30}));
  EXPECT_EQ(values_of(s, "negReinforcement").size(), 960u);
}

TEST(CommittedSweeps, DefaultIsSE1aRandomnessTimesFourReplicates) {
  const Sweep s = load_sweep(ILGM_SOURCE_DIR "/sweeps/default.toml");
  EXPECT_EQ(s.name, "default");
  EXPECT_EQ(s.base, "SE1a");
  EXPECT_EQ(s.axes, (std::vector<std::string>{"Randomness"}));
  ASSERT_EQ(s.runs.size(), 8u);
  std::map<double, int> per_value;
  for (const auto& r : s.runs) {
    EXPECT_EQ(r.config.MAXBABBLE, 1000);
    EXPECT_TRUE(r.config.auto_hand_orientation);
    ++per_value[r.config.Randomness];
  }
  EXPECT_EQ(per_value, (std::map<double, int>{{0.85, 4}, {1.0, 4}}));
}

// ---- shards -------------------------------------------------------------------------------------

std::vector<RunSpec> synthetic_runs(std::size_t count, std::size_t first = 0) {
  std::vector<RunSpec> runs(count);
  for (std::size_t i = 0; i < count; ++i)
    runs[i].key = sha256_hex("run " + std::to_string(first + i)).substr(0, 16);
  return runs;
}

std::map<std::string, int> shard_of(const std::vector<RunSpec>& runs, int n) {
  std::map<std::string, int> out;
  for (int k = 1; k <= n; ++k) {
    for (const auto& r : shard_runs(runs, k, n)) {
      EXPECT_TRUE(out.emplace(r.key, k).second) << "run " << r.key << " in two shards";
    }
  }
  return out;
}

TEST(Shards, BalancedDisjointAndComplete) {
  for (std::size_t count : {0u, 1u, 2u, 5u, 17u, 100u, 257u}) {
    const auto runs = synthetic_runs(count);
    for (int n = 1; n <= 12; ++n) {
      std::size_t smallest = count, largest = 0, total = 0;
      std::set<std::string> seen;
      for (int k = 1; k <= n; ++k) {
        const auto shard = shard_runs(runs, k, n);
        smallest = std::min(smallest, shard.size());
        largest = std::max(largest, shard.size());
        total += shard.size();
        for (const auto& r : shard) EXPECT_TRUE(seen.insert(r.key).second) << count << " " << n;
        // the order of the input is kept
        for (std::size_t i = 1; i < shard.size(); ++i) {
          const auto pos = [&](const std::string& key) {
            return std::find_if(runs.begin(), runs.end(),
                                [&](const RunSpec& r) { return r.key == key; }) -
                   runs.begin();
          };
          EXPECT_LT(pos(shard[i - 1].key), pos(shard[i].key));
        }
      }
      EXPECT_EQ(total, count) << count << " " << n;
      EXPECT_EQ(seen.size(), count);
      EXPECT_LE(largest - std::min(smallest, largest), 1u) << count << " runs, " << n << " shards";
    }
  }
}

TEST(Shards, IndependentOfRunOrder) {
  auto runs = synthetic_runs(50);
  const auto before = shard_of(runs, 7);
  std::reverse(runs.begin(), runs.end());
  std::rotate(runs.begin(), runs.begin() + 13, runs.end());
  EXPECT_EQ(shard_of(runs, 7), before);
}

TEST(Shards, AddingARunMovesAtMostNMinusOneRunsToANeighbour) {
  for (int n : {2, 3, 8}) {
    auto runs = synthetic_runs(60);
    for (int added = 0; added < 20; ++added) {
      const auto before = shard_of(runs, n);
      runs.push_back(synthetic_runs(1, 1000 + added)[0]);
      const auto after = shard_of(runs, n);
      int moved = 0;
      for (const auto& [key, k] : before) {
        if (after.at(key) != k) {
          ++moved;
          EXPECT_EQ(std::abs(after.at(key) - k), 1);
        }
      }
      EXPECT_LE(moved, n - 1);
    }
  }
}

TEST(Shards, OutOfRangeNamesTheFlags) {
  const auto runs = synthetic_runs(3);
  for (const auto& [k, n] : std::vector<std::pair<int, int>>{{0, 2}, {3, 2}, {1, 0}}) {
    try {
      shard_runs(runs, k, n);
      FAIL();
    } catch (const InputError& e) {
      EXPECT_NE(
          std::string(e.what()).find("--shard " + std::to_string(k) + " --of " + std::to_string(n)),
          std::string::npos);
    }
  }
}

}  // namespace
}  // namespace ilgm::engine
