// The shared flags of `ilgm plan` / `ilgm run` (src/app/cli.hpp).
#include "cli.hpp"

#include <gtest/gtest.h>

#include "ilgm/core/error.hpp"

namespace ilgm::app {
namespace {

SweepOptions parse(const Args& args, unsigned accepted = kAllSweepFlags) {
  return parse_sweep_options(args, accepted, "run");
}

std::string error_of(const Args& args, unsigned accepted = kAllSweepFlags) {
  try {
    parse(args, accepted);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Cli, EveryFlagInBothSpellings) {
  const auto o = parse({"sweeps/x.toml", "--set", "eta=0.1", "--set=MAXBABBLE=5", "--shard", "2",
                        "--of=3", "--output", "out", "--threads=4", "--fail-fast"});
  EXPECT_EQ(o.sweep_file, "sweeps/x.toml");
  EXPECT_EQ(o.set_overrides, (std::vector<std::string>{"eta=0.1", "MAXBABBLE=5"}));
  EXPECT_EQ(o.shard, 2);
  EXPECT_EQ(o.shards, 3);
  EXPECT_EQ(o.output_dir, "out");
  EXPECT_EQ(o.threads, 4);
  EXPECT_TRUE(o.fail_fast);
  EXPECT_FALSE(o.help);
}

TEST(Cli, Defaults) {
  const auto o = parse({"x.toml"});
  EXPECT_EQ(o.shard, 1);
  EXPECT_EQ(o.shards, 1);
  EXPECT_EQ(o.threads, 0);
  EXPECT_TRUE(o.output_dir.empty());
  EXPECT_TRUE(o.set_overrides.empty());
  EXPECT_FALSE(o.fail_fast);
  EXPECT_TRUE(parse({"--help"}).help);  // help needs no sweep file
}

TEST(Cli, ErrorsNameTheFlag) {
  EXPECT_NE(error_of({"x.toml", "--threads", "many"})
                .find("--threads: expected an integer in 1..1024, got 'many'"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--threads", "0"}).find("--threads"), std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--threads", "1025"}).find("in 1..1024"), std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--thread", "2"}).find("(did you mean '--threads'?)"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--shard", "1"}).find("--shard needs --of"), std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--of", "2"}).find("--of needs --shard"), std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--shard", "3", "--of", "2"}).find("--shard 3 --of 2"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--set", "eta"}).find("--set: 'eta': expected KEY=VALUE"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--output"}).find("--output: missing value"), std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--fail-fast=1"}).find("--fail-fast: takes no value"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--frobnicate"}).find("unknown option '--frobnicate'"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "-t"}).find("unknown option '-t'"), std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--threads", "2"}, kFlagSet).find("unknown option '--threads'"),
            std::string::npos);
  EXPECT_NE(error_of({}).find("missing the sweep: a sweep file"), std::string::npos);
  EXPECT_NE(error_of({"a.toml", "b.toml"}).find("unexpected argument 'b.toml'"), std::string::npos);
}

TEST(Cli, SweepFlags) {
  const auto o = parse({"SE1b", "--set", "Randomness=0.5,1.0", "--replicates", "5", "--name",
                        "explore", "--master-seed=7", "--output", "out"});
  const engine::SweepArgs a = o.sweep_args();
  EXPECT_EQ(a.source, "SE1b");
  EXPECT_EQ(a.set, (std::vector<std::string>{"Randomness=0.5,1.0"}));
  EXPECT_EQ(a.replicates, std::optional<std::int64_t>(5));
  EXPECT_EQ(a.name, std::optional<std::string>("explore"));
  EXPECT_EQ(a.master_seed, std::optional<std::uint64_t>(7));
  EXPECT_EQ(a.output_dir, std::optional<std::string>("out"));
  const engine::SweepArgs none = parse({"x.toml"}).sweep_args();
  EXPECT_FALSE(none.replicates || none.name || none.master_seed || none.output_dir);
  EXPECT_NE(error_of({"x.toml", "--replicates", "0"}).find("--replicates: expected an integer >= 1"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--master-seed", "-1"}).find("--master-seed: expected an integer"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--name", ""}).find("--name: must not be empty"),
            std::string::npos);
  EXPECT_NE(error_of({"x.toml", "--print-output-dir"}).find("unknown option"), std::string::npos);
  EXPECT_TRUE(parse({"x.toml", "--print-output-dir"}, kAllSweepFlags | kFlagPrintOutputDir)
                  .print_output_dir);
  EXPECT_NE(set_syntax_error("replicates=3").find("on the command line it is --replicates N"),
            std::string::npos);
}

TEST(Cli, SetKeysAreConfigurationKeys) {
  EXPECT_EQ(set_syntax_error("eta=0.1"), "");
  EXPECT_EQ(set_syntax_error(" eta =0.1"), "");  // trimmed, as the sweep's --set trims
  EXPECT_EQ(set_syntax_error("Randomnes=1"),
            "key 'Randomnes': unknown key (did you mean 'Randomness'?)");
  EXPECT_NE(set_syntax_error("replicates=1").find("belongs in a sweep file (under [seeds]"),
            std::string::npos);
  EXPECT_NE(set_syntax_error("zzzzzzzz=1").find("unknown key ('ilgm presets' lists the keys)"),
            std::string::npos);
  EXPECT_EQ(set_syntax_error("=1"), "'=1': expected KEY=VALUE");
}

TEST(Cli, HelpListsOnlyAcceptedFlags) {
  const std::string help = sweep_options_help(kFlagSet | kFlagShard);
  EXPECT_NE(help.find("--set"), std::string::npos);
  EXPECT_NE(help.find("--shard K --of N"), std::string::npos);
  EXPECT_EQ(help.find("--threads"), std::string::npos);
}

}  // namespace
}  // namespace ilgm::app
