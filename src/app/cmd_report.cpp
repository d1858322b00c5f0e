// `ilgm report DIR [args...]`: the figures and report of a results directory, made by the Python
// analysis package (analysis/ilgm_analysis): runs `/usr/bin/python3 -m ilgm_analysis report DIR
// args...` with the package found without the user setting PYTHONPATH (README.md, "Where the
// results and figures are"). Where the package comes from, first match wins:
//   1. ILGM_ANALYSIS_PATH, a folder holding ilgm_analysis/ (put first on PYTHONPATH);
//   2. the package as python3 imports it already (installed, or on the user's PYTHONPATH);
//   3. the source tree's analysis/ folder, compiled in (ILGM_ANALYSIS_DIR).
// ILGM_PYTHON names another interpreter than /usr/bin/python3 (a virtual environment).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "ilgm/core/error.hpp"

extern char** environ;

namespace ilgm::app {
namespace {

namespace fs = std::filesystem;

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

bool holds_package(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(dir) / "ilgm_analysis" / "__main__.py", ec);
}

/// Whether `python` imports ilgm_analysis with the environment as it is (output discarded).
bool importable(const std::string& python) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<std::string> words{python, "-c", "import ilgm_analysis"};
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return false;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return false;
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void prepend_pythonpath(const std::string& dir) {
  const std::string old = env_or("PYTHONPATH", "");
  ::setenv("PYTHONPATH", (old.empty() ? dir : dir + ":" + old).c_str(), 1);
}

const char* const kUsage =
    "usage: ilgm report RESULTS... [--out DIR] [--snapshot N] [--seed S]\n"
    "Writes the figures and report.html of the results directories into RESULTS/report/\n"
    "(the arguments go to 'python3 -m ilgm_analysis report', whose --help lists them).\n"
    "The analysis package is found without PYTHONPATH: ILGM_ANALYSIS_PATH (a folder holding\n"
    "ilgm_analysis/) if set, else the installed package, else the source tree's analysis/.\n"
    "ILGM_PYTHON names another interpreter than /usr/bin/python3.\n";

}  // namespace

int cmd_report(const Args& args) {
  if (args.empty()) throw InputError("missing the results directory (see 'ilgm report --help')");
  if (args.front() == "--help" || args.front() == "-h") {
    std::cout << kUsage;
    return 0;
  }
  const std::string python = env_or("ILGM_PYTHON", "/usr/bin/python3");
  if (::access(python.c_str(), X_OK) != 0) {
    throw InputError("cannot run " + python + ": " +
                     (errno == ENOENT ? std::string("no such file") : std::strerror(errno)) +
                     " (install python3 with scripts/install-deps.sh, or set ILGM_PYTHON)");
  }
  if (const char* override_dir = std::getenv("ILGM_ANALYSIS_PATH");
      override_dir != nullptr && *override_dir != '\0') {
    if (!holds_package(override_dir)) {
      throw InputError("ILGM_ANALYSIS_PATH=" + std::string(override_dir) +
                       ": no ilgm_analysis/__main__.py there (it names the folder that holds "
                       "the package, e.g. the source tree's analysis/)");
    }
    prepend_pythonpath(override_dir);
  } else if (!importable(python)) {
    const std::string built_in = ILGM_ANALYSIS_DIR;
    if (!holds_package(built_in)) {
      throw InputError("the analysis package ilgm_analysis is not importable by " + python +
                       " and not in " + built_in +
                       " (where this ilgm was built from): set ILGM_ANALYSIS_PATH to the folder "
                       "that holds ilgm_analysis/");
    }
    prepend_pythonpath(built_in);
  }
  std::vector<std::string> words{python, "-m", "ilgm_analysis", "report"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  std::cout.flush();
  ::execv(python.c_str(), argv.data());  // its exit status is ilgm report's
  throw std::runtime_error("cannot run " + python + ": " + std::strerror(errno));
}

}  // namespace ilgm::app
