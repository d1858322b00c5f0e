// Bad command lines of every command, end to end through the built program: each is rejected
// with exit status 2, nothing on stdout, and one line on stderr of the form
// `ilgm <command>: error: <message>` whose message names the flag (and suggests the nearest
// valid name where one is close). src/app/cli.hpp describes the conventions.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>
#include <vector>

namespace {

const std::string kIlgm = std::string(ILGM_BINARY_DIR) + "/src/app/ilgm";
const std::string kSweep = std::string(ILGM_SOURCE_DIR) + "/sweeps/default.toml";

struct Output {
  int status = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::string text;
  if (FILE* f = std::fopen(path.c_str(), "r")) {
    char buffer[4096];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) text.append(buffer, n);
    std::fclose(f);
  }
  return text;
}

/// Runs the program with `args`; stdout and stderr apart.
Output run_ilgm(const std::vector<std::string>& args) {
  const std::string base = ::testing::TempDir() + "ilgm_cli_args_" + std::to_string(getpid());
  std::string command = kIlgm;
  for (const auto& a : args) command += " '" + a + "'";
  command += " >" + base + ".out 2>" + base + ".err";
  Output r;
  const int raw = std::system(command.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

struct BadLine {
  std::vector<std::string> args;  ///< the command and its arguments
  std::string message;            ///< expected after "ilgm <command>: error: "
};

std::string describe(const std::vector<std::string>& args) {
  std::string text = "ilgm";
  for (const auto& a : args) text += " " + a;
  return text;
}

void expect_rejected(const BadLine& c) {
  const Output r = run_ilgm(c.args);
  const std::string prefix = "ilgm " + c.args.front() + ": error: ";
  EXPECT_EQ(r.status, 2) << describe(c.args) << "\n" << r.err;
  EXPECT_EQ(r.out, "") << describe(c.args);
  EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << describe(c.args) << "\n" << r.err;
  EXPECT_NE(r.err.find(c.message), std::string::npos)
      << describe(c.args) << "\nexpected: " << c.message << "\ngot:      " << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
}

TEST(CliArgs, SweepCommands) {
  for (const std::string cmd : {"run", "plan"}) {
    for (const BadLine& c : std::vector<BadLine>{
             {{cmd, kSweep, "--thread", "2"},
              "unknown option '--thread' (did you mean '--threads'?) (see 'ilgm " + cmd +
                  " --help')"},
             {{cmd, kSweep, "--frobnicate"}, "unknown option '--frobnicate' (see"},
             {{cmd, kSweep, "--output"}, "--output: missing value"},
             {{cmd, kSweep, "--output", ""}, "--output: must not be empty"},
             {{cmd, kSweep, "--threads", "many"},
              "--threads: expected an integer in 1..1024, got 'many'"},
             {{cmd, kSweep, "--threads", "0"},
              "--threads: expected an integer in 1..1024, got '0'"},
             {{cmd, kSweep, "--threads", "200000"},
              "--threads: expected an integer in 1..1024, got '200000'"},
             {{cmd, kSweep, "--threads=-2"}, "--threads: expected an integer in 1..1024"},
             {{cmd, kSweep, "--shard", "1"}, "--shard needs --of N"},
             {{cmd, kSweep, "--of", "2"}, "--of needs --shard K"},
             {{cmd, kSweep, "--shard", "3", "--of", "2"},
              "--shard 3 --of 2: K must be between 1 and N"},
             {{cmd, kSweep, "--shard", "x", "--of", "2"},
              "--shard: expected an integer >= 1, got 'x'"},
             {{cmd, kSweep, "--fail-fast=1"}, "--fail-fast: takes no value"},
             {{cmd, kSweep, "--set", "eta"}, "--set: 'eta': expected KEY=VALUE"},
             {{cmd, kSweep, "--set", "Randomnes=1"},
              "--set: key 'Randomnes': unknown key (did you mean 'Randomness'?)"},
             {{cmd, kSweep, "--set", "replicates=1"},
              "--set: key 'replicates': not a configuration key; 'replicates' belongs in a sweep "
              "file (under [seeds]"},
             {{cmd, kSweep, "--set", "MAXBABBLE=-3"}, "--set: key 'MAXBABBLE': "},
             {{cmd, kSweep, "--set"}, "--set: missing value"},
             {{cmd}, "missing the sweep: a sweep file (SWEEP.toml) or a preset name (SE1a"},
             {{cmd, kSweep, "b.toml"}, "unexpected argument 'b.toml': the sweep is already"},
         }) {
      expect_rejected(c);
    }
  }
}

TEST(CliArgs, Presets) {
  for (const BadLine& c : std::vector<BadLine>{
           {{"presets", "--group", "nope"}, "--group: unknown group 'nope' (groups: "},
           {{"presets", "--group", "layer"}, "unknown group 'layer' (did you mean 'layers'?)"},
           {{"presets", "--group"}, "--group: missing value"},
           {{"presets", "--preset", "SE5"}, "--preset: unknown preset 'SE5' (did you mean 'SE2'?)"},
           {{"presets", "--preset", "nope"}, "unknown preset 'nope' (presets: SE1a, SE1b, SE2"},
           {{"presets", "--grup", "arm"}, "unknown option '--grup' (did you mean '--group'?)"},
           {{"presets", "extra"}, "unexpected argument 'extra'"},
       }) {
    expect_rejected(c);
  }
}

TEST(CliArgs, ResultsDirectoryCommands) {
  for (const std::string cmd : {"status", "index"}) {
    for (const BadLine& c : std::vector<BadLine>{
             {{cmd}, "missing results directory"},
             {{cmd, "a", "b"}, "unexpected argument 'b': the results directory is already 'a'"},
             {{cmd, "--all", "a"}, "unknown option '--all'"},
         }) {
      expect_rejected(c);
    }
  }
  expect_rejected({{"hash"}, "no file given"});
  expect_rejected({{"hash", "--verbose", "a.h5"}, "unknown option '--verbose'"});
}

TEST(CliArgs, SingleLearnerCommands) {
  for (const std::string cmd : {"attempt", "learn", "babble"}) {
    for (const BadLine& c : std::vector<BadLine>{
             {{cmd, "--preset", "SE1c"}, "--preset: unknown preset 'SE1c' (did you mean 'SE1a'?)"},
             {{cmd, "--preset"}, "--preset: missing value"},
             {{cmd, "--set", "replicates=1"}, "key 'replicates': not a configuration key"},
             {{cmd, "--set", "master_seed=3"},
              "key 'master_seed': not a configuration key; 'master_seed' belongs in a sweep file "
              "(at the top level"},
             {{cmd, "--set", "Randomnes=1"}, "unknown key (did you mean 'Randomness'?)"},
             {{cmd, "--set", "palm_rule=pull"}, "--set: key 'palm_rule': "},
             {{cmd, "--set", "=1"}, "--set: '=1': expected KEY=VALUE"},
             {{cmd, "--seed", "-1"}, "--seed: expected an integer >= 0, got '-1'"},
             {{cmd, "--seed", "1.5"}, "--seed: expected an integer >= 0, got '1.5'"},
             {{cmd, "--seeed", "1"}, "unknown option '--seeed' (did you mean '--seed'?)"},
             {{cmd, "stray"}, "unexpected argument 'stray'"},
         }) {
      expect_rejected(c);
    }
  }
  for (const BadLine& c : std::vector<BadLine>{
           {{"attempt", "--azimuth", "abc"}, "--azimuth: expected a number, got 'abc'"},
           {{"attempt", "--azimuth", "inf"}, "--azimuth: expected a number, got 'inf'"},
           {{"attempt", "--elevation"}, "--elevation: missing value"},
           {{"attempt", "--v", "2"}, "--v: v must be in [0, 1]"},
           {{"learn", "--trials", "0"}, "--trials: expected an integer >= 1, got '0'"},
           {{"learn", "--trails", "5"}, "unknown option '--trails' (did you mean '--trials'?)"},
           {{"learn", "--trials", "5"}, "--trials and --trials-csv go together"},
           {{"babble", "--attempts", "0"}, "--attempts: expected an integer >= 1, got '0'"},
           {{"babble", "--attempts"}, "--attempts: missing value"},
       }) {
    expect_rejected(c);
  }
}

TEST(CliArgs, UnknownCommand) {
  const Output r = run_ilgm({"lern"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("ilgm: error: unknown command 'lern' (did you mean 'learn'?)"),
            std::string::npos)
      << r.err;
}

// Help is not an error: the usage on stdout, exit 0, for every command.
TEST(CliArgs, HelpOfEveryCommand) {
  for (const std::string cmd :
       {"run", "plan", "presets", "status", "index", "hash", "attempt", "learn", "babble"}) {
    for (const std::string flag : {"--help", "-h"}) {
      const Output r = run_ilgm({cmd, flag});
      EXPECT_EQ(r.status, 0) << cmd << " " << flag << "\n" << r.err;
      EXPECT_EQ(r.out.rfind("usage: ilgm " + cmd, 0), 0u) << cmd << "\n" << r.out;
      EXPECT_EQ(r.err, "") << cmd;
    }
  }
  const Output run = run_ilgm({"run", "--help"});
  EXPECT_NE(run.out.find("--threads N       worker threads, 1..1024"), std::string::npos)
      << run.out;
}

}  // namespace
