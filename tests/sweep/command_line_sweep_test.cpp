// Sweeps given on the command line (SweepArgs: a preset or a file, --set lists as axes,
// --replicates, --name, --master-seed, --output) and the written sweep file (Sweep::expanded):
// both must give the runs, keys and seeds of the equivalent sweep file.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "ilgm/sweep/sweep.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

/// key -> (seed, varied values as text): what must agree between equivalent sweeps.
std::map<std::string, std::pair<std::uint64_t, std::string>> identity(const Sweep& s) {
  std::map<std::string, std::pair<std::uint64_t, std::string>> out;
  for (const auto& r : s.runs) {
    std::string varied;
    for (const auto& [k, v] : r.varied) varied += k + "=" + format_value(v) + ";";
    out[r.key] = {r.seed, varied};
  }
  return out;
}

std::string error_of(const SweepArgs& a) {
  try {
    load_sweep(a);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

SweepArgs args(const std::string& source, std::vector<std::string> set) {
  SweepArgs a;
  a.source = source;
  a.set = std::move(set);
  return a;
}

class CommandLineSweep : public ::testing::Test {
 protected:
  test::TempDir dir_;
};

TEST_F(CommandLineSweep, EqualsTheEquivalentSweepFile) {
  SweepArgs a = args("SE1b", {"Randomness=0.5,0.85,1.0", "negReinforcement=0,-0.1"});
  a.replicates = 5;
  a.name = "explore";
  const Sweep cli = load_sweep(a);
  const std::string file = dir_.write("explore.toml", R"(
name = "explore"
base = "SE1b"
[product]
Randomness = [0.5, 0.85, 1.0]
negReinforcement = [0, -0.1]
[seeds]
replicates = 5
)");
  const Sweep from_file = load_sweep(file);
  EXPECT_EQ(cli.runs.size(), 30u);
  EXPECT_EQ(cli.name, "explore");
  EXPECT_EQ(cli.output.dir, "results/explore");
  EXPECT_EQ(cli.axes, from_file.axes);
  EXPECT_EQ(identity(cli), identity(from_file));
  ASSERT_EQ(cli.runs.size(), from_file.runs.size());
  for (std::size_t i = 0; i < cli.runs.size(); ++i) {  // the same order too
    EXPECT_EQ(cli.runs[i].key, from_file.runs[i].key);
    EXPECT_EQ(cli.runs[i].config_json, from_file.runs[i].config_json);
  }
}

TEST_F(CommandLineSweep, MasterSeedChangesSeedsNotKeys) {
  SweepArgs a = args("SE1a", {"Randomness=0.5,1"});
  const Sweep zero = load_sweep(a);
  a.master_seed = 7;
  const Sweep seven = load_sweep(a);
  const std::string file =
      dir_.write("s.toml", "name = \"SE1a\"\nbase = \"SE1a\"\nmaster_seed = 7\n"
                           "[product]\nRandomness = [0.5, 1.0]\n");
  EXPECT_EQ(identity(seven), identity(load_sweep(file)));
  ASSERT_EQ(zero.runs.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(zero.runs[i].key, seven.runs[i].key);
    EXPECT_NE(zero.runs[i].seed, seven.runs[i].seed);
  }
}

TEST_F(CommandLineSweep, APresetAloneIsOneRunNamedAfterIt) {
  const Sweep s = load_sweep(args("SE2", {}));
  EXPECT_EQ(s.name, "SE2");
  EXPECT_EQ(s.base, "SE2");
  EXPECT_TRUE(s.axes.empty());
  ASSERT_EQ(s.runs.size(), 1u);
  EXPECT_EQ(s.runs[0].key, make_run(preset("SE2"), 0, 0).key);
  EXPECT_TRUE(s.source_text.empty());
}

TEST_F(CommandLineSweep, ListsOnAFileReplaceOrAddProductAxes) {
  const std::string file = dir_.write("g.toml", R"(
name = "g"
base = "SE1a"
[set]
MAXBABBLE = 600
eta = 0.2
[product]
Randomness = [0.5, 0.85]
[[zip]]
costThreshold = [0.7, 0.8]
palmThreshold = [125, 150]
)");
  // Randomness replaced in place, eta (fixed in the file) becomes an axis before the zip group
  SweepArgs a = args(file, {"Randomness=0.1,0.2,0.3", "eta=0.1,0.3"});
  a.replicates = 2;
  const Sweep s = load_sweep(a);
  EXPECT_EQ(s.axes, (std::vector<std::string>{"Randomness", "eta", "costThreshold",
                                              "palmThreshold"}));
  EXPECT_EQ(s.runs.size(), 3u * 2u * 2u * 2u);
  const std::string same = dir_.write("same.toml", R"(
name = "g"
base = "SE1a"
[set]
MAXBABBLE = 600
[product]
Randomness = [0.1, 0.2, 0.3]
eta = [0.1, 0.3]
[[zip]]
costThreshold = [0.7, 0.8]
palmThreshold = [125, 150]
[seeds]
replicates = 2
)");
  EXPECT_EQ(identity(s), identity(load_sweep(same)));
  // a zip column cannot be replaced by a list
  EXPECT_NE(error_of(args(file, {"costThreshold=0.5,0.6"}))
                .find("--set: key 'costThreshold': is paired with other keys in the [[zip]] "
                      "group at " + file + ":9"),
            std::string::npos)
      << error_of(args(file, {"costThreshold=0.5,0.6"}));
  // ...but fixed to one value, as before
  EXPECT_EQ(load_sweep(args(file, {"costThreshold=0.5"})).runs.size(), 2u * 2u);
}

TEST_F(CommandLineSweep, ListTypedKeysTakeOneListOrBracketedLists) {
  const Sweep one = load_sweep(args("SE1a", {"obj_locRAD_range=700,1200"}));
  EXPECT_EQ(one.runs.size(), 1u);
  EXPECT_TRUE(one.axes.empty());
  const Sweep bracketed = load_sweep(args("SE1a", {"obj_locRAD_range=[700,1200]"}));
  EXPECT_EQ(one.runs[0].key, bracketed.runs[0].key);
  const Sweep two = load_sweep(args("SE1a", {"obj_locRAD_range=[700,1200],[800,1300]"}));
  EXPECT_EQ(two.axes, (std::vector<std::string>{"obj_locRAD_range"}));
  EXPECT_EQ(two.runs.size(), 2u);
}

TEST_F(CommandLineSweep, BadInputNamesTheArgumentAndKey) {
  EXPECT_NE(error_of(args("SE1a", {"Randomnes=0.5,1"}))
                .find("--set: key 'Randomnes': unknown key (did you mean 'Randomness'?)"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"Randomness=0.5,,1"}))
                .find("--set: key 'Randomness': element 2 of the list '0.5,,1' is empty"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"Randomness=0.5,"}))
                .find("--set: key 'Randomness': element 2 of the list '0.5,' is empty"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"Randomness="})).find("--set: key 'Randomness': empty value"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"MAXBABBLE=10,abc"}))
                .find("--set: key 'MAXBABBLE': cannot read 'abc' as integer"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"Randomness=0.5,2"}))
                .find("--set: key 'Randomness': value 2 out of range"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"Randomness=0.5,0.5"}))
                .find("--set: key 'Randomness': duplicate value 0.5"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1a", {"snapshot_every=10,20"})).find("is a run option"),
            std::string::npos);
  EXPECT_NE(error_of(args("SE1c", {}))
                .find("'SE1c': neither a preset (did you mean 'SE1a'?)"),
            std::string::npos)
      << error_of(args("SE1c", {}));
  SweepArgs a = args("SE1a", {});
  a.replicates = 0;
  EXPECT_NE(error_of(a).find("--replicates 0: out of range"), std::string::npos);
  a.replicates.reset();
  a.name = "../x";
  EXPECT_NE(error_of(a).find("--name '../x': a sweep name is letters"), std::string::npos);
}

TEST_F(CommandLineSweep, TheExpandedFileGivesTheSameRuns) {
  const std::string base = dir_.write("base.toml", "base = \"SE1a\"\n[set]\nMAXBABBLE = 600\n");
  const std::string file = dir_.write("top.toml", R"(
name = "top"
base = "base.toml"
master_seed = 11
description = "a \"quoted\" description\nover two lines"
[set]
eta = 0.25
record_attempts = true
[product]
Randomness = {start = 0.1, stop = 0.3, step = 0.1}
[[zip]]
costThreshold = [0.7, 0.8]
palmThreshold = [125, 150]
[seeds]
list = [3, 1]
)");
  SweepArgs a = args(file, {"negReinforcement=0,-0.1", "Reach2Target=MIDDLE1"});
  a.output_dir = "somewhere/else";
  const Sweep s = load_sweep(a);
  EXPECT_EQ(s.output.dir, "somewhere/else");
  EXPECT_NE(s.source_text.find("name = \"top\""), std::string::npos);
  const std::string written = dir_.write("written/sweep.toml", s.expanded);
  const Sweep again = load_sweep(written);
  EXPECT_EQ(again.name, "top");
  EXPECT_EQ(again.base, "SE1a");
  EXPECT_EQ(again.master_seed, 11u);
  EXPECT_EQ(again.description, s.description);
  EXPECT_EQ(again.output.dir, "somewhere/else");
  EXPECT_EQ(again.axes, s.axes);
  EXPECT_EQ(identity(again), identity(s));
  ASSERT_EQ(again.runs.size(), s.runs.size());
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    EXPECT_EQ(again.runs[i].config_json, s.runs[i].config_json);  // run options too
  }
  EXPECT_EQ(again.expanded, s.expanded);  // a fixed point: rewriting it changes nothing
}

TEST(ExpandedSweep, EveryCommittedSweepReloadsToTheSameRuns) {
  test::TempDir tmp;
  std::size_t files = 0;
  for (const auto& entry :
       std::filesystem::recursive_directory_iterator(ILGM_SOURCE_DIR "/sweeps")) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    SCOPED_TRACE(entry.path().string());
    const Sweep s = load_sweep(entry.path());
    const Sweep again = load_sweep(tmp.write("x/" + std::to_string(files) + "/sweep.toml",
                                             s.expanded));
    EXPECT_EQ(again.name, s.name);
    EXPECT_EQ(again.master_seed, s.master_seed);
    EXPECT_EQ(again.axes, s.axes);
    EXPECT_EQ(again.output.dir, s.output.dir);
    ASSERT_EQ(again.runs.size(), s.runs.size());
    for (std::size_t i = 0; i < s.runs.size(); ++i) {
      EXPECT_EQ(again.runs[i].key, s.runs[i].key);
      EXPECT_EQ(again.runs[i].seed, s.runs[i].seed);
      EXPECT_EQ(again.runs[i].config_json, s.runs[i].config_json);
    }
  }
  EXPECT_GT(files, 5u);
}

}  // namespace
}  // namespace ilgm::engine
