// manifest.json: round trip, updates when the sweep grows or shrinks, one sweep per directory.
#include "ilgm/sweep/manifest.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "ilgm/sweep/sweep.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

constexpr const char* kSweep = R"(
name = "m"
base = "SE1a"
master_seed = 42
description = "manifest test"
[set]
MAXBABBLE = 300
[product]
Randomness = [0.5, 0.85]
plate_size = [[150, 150, 30], [100, 100, 20]]
[[zip]]
sampler = ["categorical", "firing"]
use_VR = [true, false]
[seeds]
replicates = 2
[output]
compression = 2
weights_compression = 3
weights = false
)";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void expect_same_runs(const RunTable& a, const RunTable& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].key, b[i].key);
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_EQ(a[i].replicate, b[i].replicate);
    EXPECT_EQ(a[i].config_hash, b[i].config_hash);
    EXPECT_EQ(a[i].config_json, b[i].config_json);
    EXPECT_EQ(a[i].varied, b[i].varied);
  }
}

TEST(Manifest, RoundTrip) {
  test::TempDir tmp;
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  ASSERT_EQ(sweep.runs.size(), 16u);
  const std::string dir = tmp.path("results/m");
  write_or_check_manifest(dir, sweep);
  const Manifest m = read_manifest(dir);
  EXPECT_EQ(m.sweep.name, "m");
  EXPECT_EQ(m.sweep.file, sweep.file);
  EXPECT_EQ(m.sweep.base, "SE1a");
  EXPECT_EQ(m.sweep.description, "manifest test");
  EXPECT_EQ(m.sweep.master_seed, 42u);
  EXPECT_EQ(m.sweep.axes, sweep.axes);
  EXPECT_EQ(m.sweep.output.dir, "results/m");
  EXPECT_EQ(m.sweep.output.compression, 2);
  EXPECT_EQ(m.sweep.output.weights_compression, 3);
  EXPECT_FALSE(m.sweep.output.write_weights);
  EXPECT_TRUE(m.sweep.output.enabled);
  expect_same_runs(m.sweep.runs, sweep.runs);
  EXPECT_TRUE(m.earlier_runs.empty());
  // one line per run, so `grep KEY manifest.json` finds it
  const std::string text = slurp(manifest_path(dir).string());
  for (const auto& r : sweep.runs)
    EXPECT_NE(text.find("{\"key\":\"" + r.key + "\""), std::string::npos);
}

TEST(Manifest, SameSweepAgainChangesNothing) {
  test::TempDir tmp;
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  const std::string dir = tmp.path("out");
  write_or_check_manifest(dir, sweep);
  const std::string first = slurp(manifest_path(dir).string());
  write_or_check_manifest(dir, sweep);
  EXPECT_EQ(slurp(manifest_path(dir).string()), first);
  EXPECT_EQ(slurp(expanded_sweep_path(dir).string()), sweep.expanded);
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    files.insert(e.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"manifest.json", "sweep.toml", ".manifest.lock"}))
      << "no temporary file is left behind";
}

TEST(Manifest, EveryInvocationIsKeptAndItsEndRecorded) {
  test::TempDir tmp;
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  const std::string dir = tmp.path("out");
  Invocation first;
  first.command = "ilgm run m.toml --threads 2";
  first.host = "h";
  first.pid = 10;
  first.started = "2026-01-01T00:00:00Z";
  first.git_commit = "abc";
  Invocation second = first;
  second.command = "ilgm run m.toml --shard 1 --of 2";  // another command line: not refused
  second.pid = 11;
  second.started = "2026-01-02T00:00:00Z";
  write_or_check_manifest(dir, sweep);
  record_invocation(dir, first);
  write_or_check_manifest(dir, sweep);  // a second shard or a resume
  record_invocation(dir, second);
  second.ended = "2026-01-02T01:00:00Z";
  second.exit_status = 1;
  record_invocation(dir, second);  // its end replaces its entry
  const Manifest m = read_manifest(dir);
  ASSERT_EQ(m.invocations.size(), 2u);
  EXPECT_EQ(m.invocations[0].command, first.command);
  EXPECT_EQ(m.invocations[0].ended, "") << "the first one never ended (killed)";
  EXPECT_EQ(m.invocations[0].exit_status, -1);
  EXPECT_EQ(m.invocations[1].command, second.command);
  EXPECT_EQ(m.invocations[1].ended, "2026-01-02T01:00:00Z");
  EXPECT_EQ(m.invocations[1].exit_status, 1);
  EXPECT_EQ(m.invocations[1].git_commit, "abc");
  EXPECT_EQ(m.sweep.source_text, slurp(tmp.path("m.toml")));
  EXPECT_EQ(m.sweep.expanded, sweep.expanded);
  // checking the sweep again keeps them
  write_or_check_manifest(dir, sweep);
  EXPECT_EQ(read_manifest(dir).invocations.size(), 2u);
}

/// The manifest of `sweep` as an ilgm of manifest format 2 wrote it: every run with its
/// configuration, the invocations inside, no base configuration.
std::string version2_text(const Sweep& sweep, const std::string& invocation_line) {
  nlohmann::ordered_json head;
  head["name"] = sweep.name;
  head["file"] = sweep.file;
  head["base"] = sweep.base;
  head["description"] = sweep.description;
  head["master_seed"] = sweep.master_seed;
  head["axes"] = sweep.axes;
  head["output"] = {{"dir", sweep.output.dir},
                    {"enabled", true},
                    {"weights", false},
                    {"compression", 2},
                    {"weights_compression", 3}};
  std::string text =
      "{\n \"format\": \"ilgm-manifest\",\n \"format_version\": 2,\n \"sweep\": " + head.dump() +
      ",\n \"invocations\": [\n  " + invocation_line +
      "\n ],\n \"run_count\": " + std::to_string(sweep.runs.size()) +
      ",\n \"earlier_run_count\": 0,\n \"runs\": [";
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const RunSpec r = sweep.runs[i];
    nlohmann::ordered_json j;
    j["key"] = r.key;
    j["replicate"] = r.replicate;
    j["seed"] = r.seed;
    j["config_hash"] = r.config_hash;
    nlohmann::ordered_json varied = nlohmann::ordered_json::object();
    for (const auto& entry : r.varied) {
      const std::string& k = entry.first;
      std::visit([&](const auto& x) { varied[k] = x; }, entry.second);
    }
    j["varied"] = varied;
    j["config"] = nlohmann::ordered_json::parse(r.config_json);
    text += (i ? ",\n  " : "\n  ") + j.dump();
  }
  return text + "\n ],\n \"earlier_runs\": []\n}\n";
}

// A folder written by an ilgm of manifest format 2 reads as it was written, and the next run
// on it rewrites the manifest as version 3 with its invocations moved to invocations.jsonl.
TEST(Manifest, AManifestOfVersion2ReadsAndIsRewrittenAsVersion3) {
  test::TempDir tmp;
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  const std::string dir = tmp.path("out");
  std::filesystem::create_directories(dir);
  const std::string invocation =
      R"({"command":"ilgm run m.toml","cwd":"/","ilgm_version":"0.9","git_commit":"abc",)"
      R"("git_dirty":0,"host":"h","pid":7,"sweep_file":"m.toml","sweep_sha256":"",)"
      R"("started":"2026-01-01T00:00:00Z","ended":"2026-01-01T00:10:00Z","exit_status":0})";
  tmp.write("out/manifest.json", version2_text(sweep, invocation));
  const Manifest old = read_manifest(dir);
  EXPECT_EQ(old.format_version, 2);
  expect_same_runs(old.sweep.runs, sweep.runs);
  ASSERT_EQ(old.invocations.size(), 1u);
  EXPECT_EQ(old.invocations[0].pid, 7);
  EXPECT_NO_THROW(check_manifest_runs(old));

  const Manifest now = write_or_check_manifest(dir, sweep);
  EXPECT_EQ(now.format_version, 3);
  expect_same_runs(now.sweep.runs, sweep.runs);
  EXPECT_TRUE(now.earlier_runs.empty());
  ASSERT_EQ(now.invocations.size(), 1u) << "the invocation moved, not lost";
  EXPECT_EQ(now.invocations[0].ended, "2026-01-01T00:10:00Z");
  EXPECT_TRUE(std::filesystem::exists(invocations_path(dir)));
  EXPECT_EQ(slurp(manifest_path(dir).string()).find("\"invocations\""), std::string::npos);
}

// A manifest holds each run's varied values, not its configuration: the base configuration
// is written once, so the file grows by about 150 bytes a run.
TEST(Manifest, ARunLineHoldsItsVariedValuesAndNotItsConfiguration) {
  test::TempDir tmp;
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  const std::string dir = tmp.path("out");
  write_or_check_manifest(dir, sweep);
  const std::string text = slurp(manifest_path(dir).string());
  EXPECT_EQ(text.find("\"config\":"), std::string::npos);
  EXPECT_NE(text.find("\"base_config\": {"), std::string::npos);
  std::istringstream lines(text);
  std::size_t longest = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  {\"key\"", 0) == 0) longest = std::max(longest, line.size());
  }
  EXPECT_GT(longest, 0u);
  EXPECT_LT(longest, 250u);
}

// A manifest cut short (a crash of a tool copying it, a full disk) is refused, naming it.
TEST(Manifest, AManifestCutShortIsRefused) {
  test::TempDir tmp;
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  const std::string dir = tmp.path("out");
  write_or_check_manifest(dir, sweep);
  const std::string text = slurp(manifest_path(dir).string());
  for (const std::size_t cut : {text.size() - 2, text.find("  {\"key\"") + 40, std::size_t{30}}) {
    tmp.write("out/manifest.json", text.substr(0, cut));
    try {
      read_manifest(dir);
      ADD_FAILURE() << "a manifest cut at " << cut << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
    }
  }
}

TEST(Manifest, GrowingAndShrinkingTheSweepKeepsEveryRunListed) {
  test::TempDir tmp;
  const std::string dir = tmp.path("out");
  const Sweep small = load_sweep(tmp.write(
      "a/m.toml", "name = \"m\"\nbase = \"SE1a\"\n[product]\nRandomness = [0.5, 0.85]\n"));
  const Sweep big = load_sweep(tmp.write(
      "b/m.toml", "name = \"m\"\nbase = \"SE1a\"\n[product]\nRandomness = [0.5, 0.7, 0.85]\n"));
  const Sweep other = load_sweep(
      tmp.write("c/m.toml", "name = \"m\"\nbase = \"SE1a\"\n[product]\nRandomness = [0.7]\n"));
  write_or_check_manifest(dir, small);
  const Manifest grown = write_or_check_manifest(dir, big);
  expect_same_runs(read_manifest(dir).sweep.runs, big.runs);
  EXPECT_TRUE(grown.earlier_runs.empty());
  write_or_check_manifest(dir, other);
  const Manifest shrunk = read_manifest(dir);
  expect_same_runs(shrunk.sweep.runs, other.runs);
  std::set<std::string> earlier;
  for (const auto& r : shrunk.earlier_runs) earlier.insert(r.key);
  std::set<std::string> expected;
  for (const auto& r : big.runs) {
    if (r.key != other.runs[0].key) expected.insert(r.key);
  }
  EXPECT_EQ(earlier, expected);
  EXPECT_EQ(earlier.size(), 2u);
  // a value that comes back is a current run again, not listed twice
  write_or_check_manifest(dir, big);
  const Manifest back = read_manifest(dir);
  expect_same_runs(back.sweep.runs, big.runs);
  EXPECT_TRUE(back.earlier_runs.empty());
}

TEST(Manifest, AnotherSweepInTheSameDirectoryIsAnError) {
  test::TempDir tmp;
  const std::string dir = tmp.path("out");
  write_or_check_manifest(dir, load_sweep(tmp.write("m.toml", kSweep)));
  const Sweep intruder = load_sweep(tmp.write("other.toml", "name = \"other\"\nbase = \"SE2\"\n"));
  try {
    write_or_check_manifest(dir, intruder);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(dir), std::string::npos) << msg;
    EXPECT_NE(msg.find("'m'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'other'"), std::string::npos) << msg;
  }
  EXPECT_EQ(read_manifest(dir).sweep.name, "m");  // untouched
}

TEST(Manifest, ChangingTheMasterSeedIsAnError) {
  test::TempDir tmp;
  const std::string dir = tmp.path("out");
  const std::string text = kSweep;
  write_or_check_manifest(dir, load_sweep(tmp.write("m.toml", text)));
  std::string reseeded = text;
  reseeded.replace(reseeded.find("master_seed = 42"), 16, "master_seed = 43");
  try {
    write_or_check_manifest(dir, load_sweep(tmp.write("m2.toml", reseeded)));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("master_seed 42"), std::string::npos) << e.what();
  }
}

// A run option changes no run's key, so a finished run file would stand for a value it was
// not made with: another value in the same directory is refused, naming the key.
TEST(Manifest, ChangingARunOptionIsAnError) {
  test::TempDir tmp;
  const std::string dir = tmp.path("out");
  const std::string text = kSweep;
  write_or_check_manifest(dir, load_sweep(tmp.write("m.toml", text)));
  write_or_check_manifest(dir, load_sweep(tmp.write("m.toml", text), {"posture_samples=16"}));
  try {
    write_or_check_manifest(dir, load_sweep(tmp.write("m.toml", text), {"posture_samples=0"}));
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("posture_samples = 16, now it has 0"), std::string::npos) << msg;
    EXPECT_NE(msg.find("another --output"), std::string::npos) << msg;
  }
  // a science key makes other runs, which join the directory
  EXPECT_NO_THROW(write_or_check_manifest(dir, load_sweep(tmp.write("m.toml", text), {"eta=0.25"})));
}

TEST(Manifest, MissingOrDamagedManifestIsAnInputError) {
  test::TempDir tmp;
  EXPECT_THROW(read_manifest(tmp.path("nothing")), InputError);
  const std::string dir = tmp.path("out");
  const Sweep sweep = load_sweep(tmp.write("m.toml", kSweep));
  write_or_check_manifest(dir, sweep);
  std::string text = slurp(manifest_path(dir).string());
  // edit one run's seed by hand: the manifest no longer agrees with itself
  const std::string seed = "\"seed\":" + std::to_string(sweep.runs[0].seed);
  text.replace(text.find(seed), seed.size(), "\"seed\":1");
  tmp.write("out/manifest.json", text);
  try {
    check_manifest_runs(read_manifest(dir));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(sweep.runs[0].key), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("manifest.json:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("edited or damaged"), std::string::npos) << e.what();
  }
  // a manifest of an ilgm with one configuration key less (an older version): said so
  write_or_check_manifest(tmp.path("out2"), sweep);
  text = slurp(manifest_path(tmp.path("out2")).string());
  const std::string key_entry = "\"via_retreat_max\":600.0,";
  ASSERT_NE(text.find(key_entry), std::string::npos);
  for (std::size_t at; (at = text.find(key_entry)) != std::string::npos;) {
    text.erase(at, key_entry.size());
  }
  // (its keys hashed another canonical JSON; here the seed stands in for that mismatch)
  text.replace(text.find(seed), seed.size(), "\"seed\":1");
  tmp.write("out2/manifest.json", text);
  try {
    check_manifest_runs(read_manifest(tmp.path("out2")));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("other configuration keys"), std::string::npos)
        << e.what();
  }
  tmp.write("out/manifest.json", "{ not json");
  EXPECT_THROW(read_manifest(dir), InputError);
}

}  // namespace
}  // namespace ilgm::engine
