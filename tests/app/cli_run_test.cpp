// `ilgm run` end to end, as users run it: the real program, real learners, real HDF5 files.
// Determinism across thread and shard counts, resume after SIGKILL, clean stop on SIGINT,
// failure isolation, bad input that runs nothing, and a rerun that does nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"
#include "ilgm/store/run_file.hpp"
#include "ilgm/sweep/manifest.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

using namespace cli_test;

// 6 runs of a small SE1a: 2 Randomness values x 3 replicates.
const char* kSweep = R"(name = "cli-small"
base = "SE1a"
master_seed = 11
[set]
MAXBABBLE = 120
snapshot_every = 40
curve_block = 40
test_attempts = 20
record_attempts = true
posture_samples = 4
[product]
Randomness = [0.85, 1.0]
[seeds]
replicates = 3
)";

class CliRun : public ::testing::Test {
 protected:
  void SetUp() override { sweep_ = tmp_.write("small.toml", kSweep); }
  std::string dir(const std::string& name) const { return tmp_.path(name); }
  ilgm::test::TempDir tmp_;
  std::string sweep_;
};

TEST_F(CliRun, OneTwoThreadsAndThreeShardsGiveBitIdenticalRunFiles) {
  const Result one = run_ilgm({"run", sweep_, "--output", dir("one"), "--threads", "1"});
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_NE(one.output.find("final test success"), std::string::npos) << one.output;
  // what writing the results cost, from the threads' CPU clocks
  EXPECT_NE(one.output.find("ilgm run: writing the results took "), std::string::npos)
      << one.output;
  EXPECT_NE(one.output.find(" % of the learners' "), std::string::npos) << one.output;
  EXPECT_NE(one.output.find(" s; after the last learner, "), std::string::npos) << one.output;
  const Result two = run_ilgm({"run", sweep_, "--output", dir("two"), "--threads", "2"});
  ASSERT_EQ(two.status, 0) << two.output;
  for (int k = 1; k <= 3; ++k) {
    const Result shard = run_ilgm({"run", sweep_, "--output", dir("shards"), "--shard",
                                   std::to_string(k), "--of", "3", "--no-index"});
    ASSERT_EQ(shard.status, 0) << shard.output;
  }
  const auto a = sweep_hashes(dir("one")), b = sweep_hashes(dir("two")), c = sweep_hashes(dir("shards"));
  ASSERT_EQ(a.size(), 6u);
  for (const auto& [key, hashes] : a) {
    EXPECT_GT(hashes.size(), 10u) << key;
    EXPECT_EQ(hashes, b.at(key)) << key << " differs between 1 and 2 threads";
    EXPECT_EQ(hashes, c.at(key)) << key << " differs between one process and 3 shards";
  }
  EXPECT_TRUE(fs::exists(dir("one") + "/index.h5"));
  EXPECT_TRUE(fs::exists(dir("one") + "/summary.csv"));
  EXPECT_FALSE(fs::exists(dir("shards") + "/index.h5")) << "--no-index";

  const Result again = run_ilgm({"run", sweep_, "--output", dir("one")});
  EXPECT_EQ(again.status, 0);
  EXPECT_NE(again.output.find("nothing to do"), std::string::npos) << again.output;
  const Result status = run_ilgm({"status", dir("one")});
  EXPECT_EQ(status.status, 0) << status.output;
  EXPECT_NE(status.output.find("done     6"), std::string::npos) << status.output;
}

// Status and resume do not hash a run file again that is unchanged since it was last verified
// (the digests are kept in .verified-digests); a file written to since is hashed and its damage
// found; `ilgm verify` hashes every file whatever the cache says.
TEST_F(CliRun, StatusHashesOnlyTheFilesChangedSinceTheyWereVerified) {
  ASSERT_EQ(run_ilgm({"run", sweep_, "--output", dir("v"), "--threads", "2"}).status, 0);
  ASSERT_TRUE(fs::is_regular_file(dir("v") + "/.verified-digests")) << "the index verified them";
  Result status = run_ilgm({"status", dir("v")});
  EXPECT_EQ(status.status, 0) << status.output;
  EXPECT_NE(status.output.find("checked  6 run files against their records: 0 hashed, 6 unchanged"),
            std::string::npos)
      << status.output;

  const Manifest m = read_manifest(dir("v"));
  const std::string victim = run_file_path(dir("v"), m.sweep.runs.key(0));
  {
    std::fstream f(victim, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(fs::file_size(victim) / 2));
    const char c = static_cast<char>(f.peek() ^ 0x10);
    f.seekp(static_cast<std::streamoff>(fs::file_size(victim) / 2));
    f.put(c);
  }
  status = run_ilgm({"status", dir("v")});
  EXPECT_EQ(status.status, 1) << status.output;
  EXPECT_NE(status.output.find("corrupt  1"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("1 hashed, 5 unchanged"), std::string::npos) << status.output;

  const Result verify = run_ilgm({"verify", dir("v")});
  EXPECT_EQ(verify.status, 1) << verify.output;
  EXPECT_NE(verify.output.find("5 intact, 1 damaged"), std::string::npos) << verify.output;

  // A resume reruns the damaged run only; the status after it hashes nothing.
  const Result resume = run_ilgm({"run", sweep_, "--output", dir("v"), "--no-index"});
  EXPECT_EQ(resume.status, 0) << resume.output;
  EXPECT_NE(resume.output.find("1 done, 5 already complete"), std::string::npos) << resume.output;
  status = run_ilgm({"status", dir("v")});
  EXPECT_EQ(status.status, 0) << status.output;
  EXPECT_NE(status.output.find("0 hashed, 6 unchanged"), std::string::npos) << status.output;
}

TEST_F(CliRun, ASweepKilledWithSigkillResumesToBitIdenticalResults) {
  // Longer runs so the kill lands while learners are writing.
  const std::vector<std::string> set{"--set", "MAXBABBLE=1200", "--set", "snapshot_every=300",
                                     "--set", "curve_block=100"};
  std::vector<std::string> reference{"run", sweep_, "--output", dir("ref"), "--threads", "2"};
  reference.insert(reference.end(), set.begin(), set.end());
  ASSERT_EQ(run_ilgm(reference).status, 0);

  std::vector<std::string> args{"run", sweep_, "--output", dir("killed"), "--threads", "2"};
  args.insert(args.end(), set.begin(), set.end());
  const pid_t pid = spawn_ilgm(args, dir("killed.log"));
  // Wait until a run is being computed (its claim exists), then kill without warning.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (count_files(dir("killed") + "/runs", ".claim") == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int raw = 0;
  waitpid(pid, &raw, 0);
  ASSERT_TRUE(WIFSIGNALED(raw)) << "the sweep finished before it could be killed";
  const int complete_before = count_files(dir("killed") + "/runs", ".h5");
  EXPECT_LT(complete_before, 6) << "the kill should land before every run is done";
  EXPECT_GE(count_files(dir("killed") + "/runs", ".claim"), 1) << "the claims of the killed runs";
  // No incomplete file is taken as complete.
  for (const auto& run : read_manifest(dir("killed")).sweep.runs) {
    const RunStatus s = run_status(dir("killed"), run.key);
    if (s.complete()) {
      EXPECT_TRUE(fs::exists(run_file_path(dir("killed"), run.key)));
    }
    if (fs::exists(run_claim_path(dir("killed"), run.key))) {
      EXPECT_FALSE(s.complete()) << run.key;
      EXPECT_NE(s.reason.find("interrupted"), std::string::npos) << s.reason;
    }
  }
  const Result status = run_ilgm({"status", dir("killed")});
  EXPECT_EQ(status.status, 1) << status.output;

  const Result resumed = run_ilgm(args);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find(std::to_string(complete_before) + " already complete"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(sweep_hashes(dir("killed")), sweep_hashes(dir("ref")));
  EXPECT_EQ(count_files(dir("killed") + "/runs", ".claim"), 0) << "stale claims are taken over";
  EXPECT_EQ(count_private_dirs(dir("killed") + "/runs"), 0) << "the killed process's too";
}

TEST_F(CliRun, SigintStopsCleanlyKeepingFinishedRuns) {
  std::vector<std::string> args{"run", sweep_, "--output", dir("int"), "--threads", "1",
                                "--set", "MAXBABBLE=3000", "--set", "snapshot_every=1000",
                                "--set", "curve_block=500"};
  const pid_t pid = spawn_ilgm(args, dir("int.log"));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (count_files(dir("int") + "/runs", ".claim") == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int raw = 0;
  waitpid(pid, &raw, 0);
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 128 + SIGINT);
  EXPECT_EQ(count_files(dir("int") + "/runs", ".claim"), 0) << "claims are released";
  EXPECT_EQ(count_private_dirs(dir("int") + "/runs"), 0) << "temporaries are removed";
  std::ifstream log(dir("int.log"));
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("stopped by signal"), std::string::npos) << text;
}

TEST_F(CliRun, AFailingRunIsReportedWhileTheOthersComplete) {
  const std::string sweep = tmp_.write("fail.toml", R"(name = "cli-fail"
base = "SE1a"
[set]
snapshot_every = 20
curve_block = 20
test_attempts = 10
fail_at_attempt = 25
[product]
MAXBABBLE = [20, 60]
[seeds]
replicates = 2
)");
  const Result r = run_ilgm({"run", sweep, "--output", dir("fail")});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("2 done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 failed"), std::string::npos) << r.output;
  const Result status = run_ilgm({"status", dir("fail")});
  EXPECT_EQ(status.status, 1);
  EXPECT_NE(status.output.find("failed   2"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("attempt 25"), std::string::npos) << status.output;
}

// ILGM_INJECT_FAULT (src/app/cmd_run.cpp) exists only in builds with the CMake option
// ILGM_TEST_HOOKS: there it fails the chosen runs; a plain build ignores the variable.
TEST_F(CliRun, FaultInjectionOnlyInTestHookBuilds) {
  ASSERT_EQ(setenv("ILGM_INJECT_FAULT", "shard:1", 1), 0);
  const Result r = run_ilgm({"run", sweep_, "--output", dir("fault"), "--set", "MAXBABBLE=40",
                             "--set", "snapshot_every=40", "--set", "curve_block=40"});
  unsetenv("ILGM_INJECT_FAULT");
#ifdef ILGM_TEST_HOOKS
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("0 done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("injected fault (ILGM_INJECT_FAULT=shard:1)"), std::string::npos)
      << r.output;
  EXPECT_NE(run_ilgm({"--version"}).output.find("test hooks"), std::string::npos);
  ASSERT_EQ(setenv("ILGM_INJECT_FAULT", "bogus", 1), 0);
  const Result bad = run_ilgm({"run", sweep_, "--output", dir("bogus")});
  unsetenv("ILGM_INJECT_FAULT");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("ILGM_INJECT_FAULT: expected shard:K or key:PREFIX"),
            std::string::npos)
      << bad.output;
  EXPECT_FALSE(fs::exists(dir("bogus"))) << "bad input writes nothing";
#else
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("injected fault"), std::string::npos) << r.output;
  EXPECT_EQ(run_ilgm({"--version"}).output.find("test hooks"), std::string::npos);
#endif
}

TEST_F(CliRun, BadInputNamesFileLineAndKeyAndRunsNothing) {
  const std::string bad = tmp_.write("bad.toml", "name = \"bad\"\nbase = \"SE1a\"\n[set]\nRandomnes = 0.5\n");
  const Result r = run_ilgm({"run", bad, "--output", dir("bad")});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.toml:4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'Randomnes'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean 'Randomness'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir("bad"))) << "nothing may run or be written";

  const Result set = run_ilgm({"run", sweep_, "--output", dir("bad2"), "--set", "MAXBABBLE=-3"});
  EXPECT_EQ(set.status, 2) << set.output;
  EXPECT_NE(set.output.find("MAXBABBLE"), std::string::npos) << set.output;
  EXPECT_FALSE(fs::exists(dir("bad2")));

  // A results directory that holds another sweep's manifest.
  ASSERT_EQ(run_ilgm({"run", sweep_, "--output", dir("mine"), "--set", "MAXBABBLE=40",
                      "--set", "snapshot_every=20", "--set", "curve_block=20"}).status, 0);
  const std::string other = tmp_.write("other.toml", "name = \"other\"\nbase = \"SE1a\"\n");
  const Result clash = run_ilgm({"run", other, "--output", dir("mine")});
  EXPECT_EQ(clash.status, 2) << clash.output;
  EXPECT_NE(clash.output.find("cli-small"), std::string::npos) << clash.output;
  EXPECT_NE(clash.output.find("other"), std::string::npos) << clash.output;
}

// `ilgm babble`: random attempts of a preset, no learning; the outcome shares add up to 100 %
// and bad flags are named (exit 2).
TEST(CliBabble, PrintsOutcomesThatAddUpAndNamesBadFlags) {
  const Result r = run_ilgm({"babble", "--preset", "SE1b", "--attempts", "300", "--seed", "2"});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("SE1b: 300 random babbling attempts"), std::string::npos) << r.output;
  std::istringstream lines(r.output);
  std::string line;
  double total = 0.0;
  int outcomes = 0;
  bool in_outcomes = false;
  while (std::getline(lines, line)) {
    if (line == "outcomes:") {
      in_outcomes = true;
      continue;
    }
    if (in_outcomes && line.rfind("  ", 0) == 0 && line.find(" %") != std::string::npos) {
      std::istringstream row(line);
      std::string name;
      double share = 0.0;
      row >> name >> share;
      total += share;
      ++outcomes;
    } else {
      in_outcomes = false;
    }
  }
  EXPECT_EQ(outcomes, 7) << r.output;
  EXPECT_NEAR(total, 100.0, 0.5) << r.output;
  EXPECT_NE(r.output.find("palm as a virtual finger (counteract)"), std::string::npos);
  EXPECT_NE(r.output.find("grasp types of the"), std::string::npos);

  const Result bad = run_ilgm({"babble", "--attempts", "0"});
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--attempts"), std::string::npos) << bad.output;
  const Result key = run_ilgm({"babble", "--set", "palm_rule=pull"});
  EXPECT_EQ(key.status, 2) << key.output;
  EXPECT_NE(key.output.find("palm_rule"), std::string::npos) << key.output;
}

// `ilgm learn --trials N --trials-csv FILE`: N traced test trials of the final weights, one CSV
// row each, whose outcomes and grasp types agree with the other columns.
TEST(CliLearn, TracedTrialsOfTheFinalWeights) {
  ilgm::test::TempDir dir;
  const std::string csv = dir.path("trials.csv");
  const Result r = run_ilgm({"learn", "--preset", "SE3b", "--seed", "3", "--set", "MAXBABBLE=600",
                             "--set", "snapshot_every=300", "--set", "curve_block=300",
                             "--set", "test_conditions=both",
                             "--trials", "40", "--trials-csv", csv});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("final test per condition"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("off-grid test success"), std::string::npos) << r.output;
  std::ifstream in(csv);
  std::string header, line;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("trial,condition,object_tilt_deg,", 0), 0u) << header;
  const auto column = [&](const std::string& name) {
    std::istringstream h(header);
    std::string c;
    for (int i = 0; std::getline(h, c, ','); ++i)
      if (c == name) return i;
    return -1;
  };
  const int outcome = column("outcome"), type = column("grasp_type"), parts = column("parts"),
            condition = column("condition"), palm = column("palm");
  ASSERT_GE(std::min({outcome, type, parts, condition, palm}), 0) << header;
  int rows = 0, successes = 0;
  std::map<int, int> per_condition;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream row(line);
    for (std::string x; std::getline(row, x, ',');) f.push_back(x);
    f.resize(std::max<std::size_t>(f.size(), 30));  // trailing empty fields
    ++rows;
    ++per_condition[std::stoi(f[condition])];
    if (f[outcome] == "success") {
      ++successes;
      EXPECT_NE(f[type], "none") << line;
      EXPECT_FALSE(f[parts].empty()) << line;
      if (f[type] == "power") {
        EXPECT_NE(f[palm], "none") << line;
      }
    } else {
      EXPECT_EQ(f[type], f[outcome] == "reach1_failed" ? "" : "none") << line;
    }
  }
  EXPECT_EQ(rows, 40);
  EXPECT_EQ(per_condition.size(), 10u);  // the training tilts, 4 trials each
  for (const auto& [c, n] : per_condition) EXPECT_EQ(n, 4) << c;
  EXPECT_GT(successes, 0);

  const Result half = run_ilgm({"learn", "--trials", "5"});
  EXPECT_EQ(half.status, 2) << half.output;
  EXPECT_NE(half.output.find("--trials-csv"), std::string::npos) << half.output;
}

// The single-learner commands share one integer parse for --seed: a negative or fractional
// seed is an error naming the flag, not a seed silently wrapped around or truncated.
TEST(CliSingleLearner, SeedMustBeANonNegativeInteger) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"learn", "--seed", "-1"},
        std::vector<std::string>{"attempt", "--azimuth", "0", "--elevation", "0", "--seed", "1.5"},
        std::vector<std::string>{"babble", "--seed", "x"}}) {
    const Result r = run_ilgm(args);
    EXPECT_EQ(r.status, 2) << args[0] << ": " << r.output;
    EXPECT_NE(r.output.find("--seed"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace ilgm::engine
