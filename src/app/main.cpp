// ilgm — Infant Learning to Grasp Model: command-line entry point. It picks the command; each
// command parses its own arguments (cli.hpp). Bad input of any command exits with status 2 and
// `ilgm <command>: error: <message>` on stderr.
#include <cstring>
#include <functional>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "ilgm/build_info.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/suggest.hpp"

namespace {

struct Command {
  std::function<int(const ilgm::app::Args&)> run;
  const char* summary;
};

const std::map<std::string, Command>& commands() {
  using namespace ilgm::app;
  static const std::map<std::string, Command> table{
      {"run", {cmd_run, "run a sweep: one learner per run, HDF5 results, index and summary"}},
      {"attempt", {cmd_attempt, "one grasp attempt from given plan values, with what happened"}},
      {"learn", {cmd_learn, "one learner in memory: its learning and test curves"}},
      {"babble", {cmd_babble, "random attempts without learning: what they end in, and why"}},
      {"presets", {cmd_presets, "list every configuration key with default, range and meaning"}},
      {"plan", {cmd_plan, "expand a sweep file and list its runs (key, values, seed) without running"}},
      {"status", {cmd_status, "done / failed / pending runs of a results directory"}},
      {"verify", {cmd_verify, "check every run file of a results directory against its record"}},
      {"report",
       {cmd_report, "figures and report.html of a results directory (python3 -m ilgm_analysis)"}},
      {"index", {cmd_index, "build index.h5 and summary.csv of a results directory"}},
      {"hash",
       {cmd_hash, "content hashes of the datasets of HDF5 files (compare runs bit for bit)"}},
  };
  return table;
}

void usage(std::ostream& out) {
  out << "usage: ilgm <command> [arguments]\n\n"
         "ILGM, the Infant Learning to Grasp Model (Oztop, Bradley & Arbib 2004), as a batch\n"
         "experiment engine.\n\ncommands:\n";
  for (const auto& [name, command] : commands()) {
    out << "  " << name << std::string(12 - std::min<std::size_t>(11, name.size()), ' ')
        << command.summary << '\n';
  }
  out << "\n'ilgm <command> --help' describes a command.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::cout << "ilgm " << ilgm::build_info::kVersion << " (" << ilgm::build_info::kGitCommit
              << ")"
#ifdef ILGM_TEST_HOOKS
              << " with test hooks (ILGM_INJECT_FAULT)"
#endif
              << '\n';
    return 0;
  }
  const auto it = commands().find(argv[1]);
  if (it == commands().end()) {
    std::vector<std::string> names;
    for (const auto& entry : commands()) names.push_back(entry.first);
    std::cerr << "ilgm: error: unknown command '" << argv[1] << "'"
              << ilgm::did_you_mean(argv[1], names) << "\n\n";
    usage(std::cerr);
    return 2;
  }
  ilgm::app::Args args(argv + 2, argv + argc);
  try {
    return it->second.run(args);
  } catch (const ilgm::InputError& e) {
    std::cerr << "ilgm " << argv[1] << ": error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ilgm " << argv[1] << ": " << e.what() << '\n';
    return 1;
  }
}
