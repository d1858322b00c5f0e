// Sweeps from the command line end to end (`ilgm plan|run PRESET-OR-FILE --set K=V1,V2
// --replicates N --name NAME --master-seed S`), the sweep.toml and the provenance a run leaves
// in its results folder, `ilgm plan --print-output-dir`, and `ilgm report`.
#include <gtest/gtest.h>

#include <cstdlib>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "ilgm/build_info.hpp"
#include "ilgm/sweep/manifest.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

using namespace cli_test;

/// The run rows of `ilgm plan` output (key, values, replicate, seed), in order.
std::vector<std::string> plan_rows(const std::string& output) {
  std::vector<std::string> rows;
  std::istringstream lines(output);
  const std::regex row("^[0-9a-f]{16}  .*");
  for (std::string line; std::getline(lines, line);) {
    if (std::regex_match(line, row)) rows.push_back(line);
  }
  return rows;
}

/// Sets an environment variable for the lifetime of the object (the program inherits it).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value != nullptr) {
      ::setenv(name, value, 1);
    } else {
      ::unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (had_) {
      ::setenv(name_.c_str(), old_.c_str(), 1);
    } else {
      ::unsetenv(name_.c_str());
    }
  }

 private:
  std::string name_, old_;
  bool had_ = false;
};

const std::vector<std::string> kSmall{"--set", "MAXBABBLE=40",  "--set", "snapshot_every=20",
                                      "--set", "curve_block=20", "--set", "test_attempts=10"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

class CliSweepArgs : public ::testing::Test {
 protected:
  ilgm::test::TempDir tmp_;
};

TEST_F(CliSweepArgs, PlanOfTheCommandLineEqualsPlanOfTheEquivalentFile) {
  const Result cli = run_ilgm({"plan", "SE1b", "--set", "Randomness=0.5,0.85,1.0", "--set",
                               "negReinforcement=0,-0.1", "--replicates", "5", "--name",
                               "explore", "--master-seed", "3"});
  ASSERT_EQ(cli.status, 0) << cli.output;
  const std::string file = tmp_.write("explore.toml", R"(name = "explore"
base = "SE1b"
master_seed = 3
[product]
Randomness = [0.5, 0.85, 1.0]
negReinforcement = [0, -0.1]
[seeds]
replicates = 5
)");
  const Result from_file = run_ilgm({"plan", file});
  ASSERT_EQ(from_file.status, 0) << from_file.output;
  EXPECT_EQ(plan_rows(cli.output).size(), 30u) << cli.output;
  EXPECT_EQ(plan_rows(cli.output), plan_rows(from_file.output));
  EXPECT_NE(cli.output.find("output: results/explore"), std::string::npos) << cli.output;
  EXPECT_NE(cli.output.find("30 runs (6 configurations x 5 replicates)"), std::string::npos);
}

TEST_F(CliSweepArgs, BadInputExitsWithTwoNamingTheArgumentAndKey) {
  const struct {
    std::vector<std::string> args;
    std::string message;
  } cases[] = {
      {{"plan", "SE1a", "--set", "Randomnes=0.5,1"},
       "--set: key 'Randomnes': unknown key (did you mean 'Randomness'?)"},
      {{"plan", "SE1a", "--set", "Randomness=0.5,,1"},
       "--set: key 'Randomness': element 2 of the list '0.5,,1' is empty"},
      {{"plan", "SE1a", "--set", "MAXBABBLE=10,x"},
       "--set: key 'MAXBABBLE': cannot read 'x' as integer"},
      {{"run", "SE1a", "--set", "Randomness=0.5,true", "--output", tmp_.path("never")},
       "--set: key 'Randomness': cannot read 'true' as number"},
      {{"plan", "SE1x"}, "'SE1x': neither a preset (did you mean 'SE1a'?"},
      {{"plan", "SE1a", "--replicates", "0"}, "--replicates: expected an integer >= 1, got '0'"},
      {{"plan", "SE1a", "--name", "a/b"}, "--name 'a/b': a sweep name is letters"},
      {{"plan", "SE1a", "--set", "replicates=3"}, "on the command line it is --replicates N"},
  };
  for (const auto& c : cases) {
    const Result r = run_ilgm(c.args);
    EXPECT_EQ(r.status, 2) << c.args[2] << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(tmp_.path("never"))) << "bad input writes nothing";
}

TEST_F(CliSweepArgs, PrintOutputDirIsTheFolderTheSweepWritesTo) {
  const std::string plain = tmp_.write("plain.toml", "base = \"SE1a\"\n");
  const std::string dir = tmp_.write("dir.toml", "base = \"SE1a\"\n[output]\ndir = \"x/y\"\n");
  EXPECT_EQ(run_ilgm({"plan", plain, "--print-output-dir"}).output, "results/plain\n");
  EXPECT_EQ(run_ilgm({"plan", dir, "--print-output-dir"}).output, "x/y\n");
  EXPECT_EQ(run_ilgm({"plan", plain, "--name", "n", "--print-output-dir"}).output, "results/n\n");
  EXPECT_EQ(run_ilgm({"plan", dir, "--output", "o", "--print-output-dir"}).output, "o\n");
  EXPECT_EQ(run_ilgm({"plan", "SE2", "--print-output-dir"}).output, "results/SE2\n");
  EXPECT_EQ(run_ilgm({"run", plain, "--print-output-dir"}).status, 2);  // plan only
}

TEST_F(CliSweepArgs, TheResultsFolderAloneResumesTheSweepAndRecordsEachInvocation) {
  const std::string dir = tmp_.path("explore");
  const std::vector<std::string> run = with(
      {"run", "SE1a", "--set", "Randomness=0.85,1.0", "--replicates", "2", "--name", "explore",
       "--output", dir, "--threads", "2"},
      kSmall);
  const Result first = run_ilgm(run);
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string written = (fs::path(dir) / "sweep.toml").string();
  ASSERT_TRUE(fs::exists(written));

  // the written file plans the same runs as the command line, and resumes them: nothing to do
  std::vector<std::string> plan = run;
  plan[0] = "plan";
  EXPECT_EQ(plan_rows(run_ilgm({"plan", written}).output), plan_rows(run_ilgm(plan).output));
  const Manifest before = read_manifest(dir);
  ASSERT_EQ(before.sweep.runs.size(), 4u);
  const Result again = run_ilgm({"run", written});
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("nothing to do: all 4 runs are already complete"),
            std::string::npos)
      << again.output;

  const Manifest m = read_manifest(dir);
  EXPECT_EQ(m.sweep.runs.size(), 4u);
  EXPECT_TRUE(m.earlier_runs.empty()) << "the written file gives the same keys";
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(m.sweep.runs[i].key, before.sweep.runs[i].key);
  EXPECT_EQ(m.sweep.expanded, read_text(written));
  EXPECT_EQ(m.sweep.source_text, read_text(written)) << "the second run was of the written file";
  ASSERT_EQ(m.invocations.size(), 2u);
  const Invocation& i0 = m.invocations[0];
  EXPECT_EQ(i0.command.rfind("ilgm run SE1a --set Randomness=0.85,1.0 --replicates 2", 0), 0u)
      << i0.command;
  EXPECT_EQ(i0.sweep_file, "SE1a");
  EXPECT_EQ(m.invocations[1].command, "ilgm run " + written);
  for (const auto& i : m.invocations) {
    EXPECT_EQ(i.version, build_info::kVersion);
    EXPECT_FALSE(i.git_commit.empty());
    EXPECT_EQ(i.git_commit, std::string(build_info::kGitCommit));
    EXPECT_FALSE(i.host.empty());
    EXPECT_GT(i.pid, 0);
    EXPECT_TRUE(std::regex_match(i.started, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
        << i.started;
    EXPECT_GE(i.ended, i.started);
    EXPECT_EQ(i.exit_status, 0);
    EXPECT_EQ(i.sweep_sha256.size(), 64u);
  }
  EXPECT_EQ(m.invocations[0].sweep_sha256, m.invocations[1].sweep_sha256);

  // a resume with another command line, another thread count and another start is not refused,
  // but changed [output] settings still are
  const Result resumed = run_ilgm(with(run, {"--threads", "1"}));
  EXPECT_EQ(resumed.status, 0) << resumed.output;
  ASSERT_EQ(read_manifest(dir).invocations.size(), 3u);
  std::string text = read_text(written);
  text.replace(text.find("compression = 1"), 15, "compression = 5");
  const std::string changed = tmp_.write("changed.toml", text);
  const Result refused = run_ilgm({"run", changed});
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("[output] compression = 1, now it is 5"), std::string::npos)
      << refused.output;
  EXPECT_EQ(read_manifest(dir).invocations.size(), 3u) << "a refused run is not recorded";
}

TEST_F(CliSweepArgs, ReportFindsTheAnalysisPackageWithoutPythonpath) {
  const std::string dir = tmp_.path("rep");
  ASSERT_EQ(run_ilgm(with({"run", "SE1a", "--set", "Randomness=0.85,1.0", "--name", "rep",
                           "--output", dir},
                          kSmall))
                .status,
            0);
  {
    const ScopedEnv no_path("PYTHONPATH", nullptr);
    const ScopedEnv no_override("ILGM_ANALYSIS_PATH", nullptr);
    const Result r = run_ilgm({"report", dir, "--out", tmp_.path("figures")});
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(tmp_.path("figures") + "/report.html")) << r.output;
    // the package's own errors come through with its exit status
    const Result missing = run_ilgm({"report", tmp_.path("no-such-results")});
    EXPECT_EQ(missing.status, 2) << missing.output;
    EXPECT_NE(missing.output.find("no-such-results"), std::string::npos) << missing.output;
  }
  {
    const ScopedEnv bad("ILGM_ANALYSIS_PATH", tmp_.path("").c_str());
    const Result r = run_ilgm({"report", dir});
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("ILGM_ANALYSIS_PATH=" + tmp_.path("") +
                            ": no ilgm_analysis/__main__.py there"),
              std::string::npos)
        << r.output;
  }
  {
    const ScopedEnv good("ILGM_ANALYSIS_PATH", ILGM_SOURCE_DIR "/analysis");
    const Result r = run_ilgm({"report", dir, "--out", tmp_.path("again")});
    EXPECT_EQ(r.status, 0) << r.output;
  }
  {
    const ScopedEnv no_python("ILGM_PYTHON", "/nonexistent/python3");
    const Result r = run_ilgm({"report", dir});
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("cannot run /nonexistent/python3: no such file"), std::string::npos)
        << r.output;
  }
  const Result help = run_ilgm({"report", "--help"});
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.output.find("usage: ilgm report RESULTS"), std::string::npos);
}

}  // namespace
}  // namespace ilgm::engine
