// tests/support/skip_or_fail.hpp — a test that needs a tool (h5dump, h5py, the ilgm program,
// SCHED_IDLE) skips on a developer machine without it, and fails in CI, where
// scripts/install-deps.sh installs every tool: there a missing tool means the test checks nothing.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace ilgm::test {

/// True when the environment says this is CI (CI=true, as GitHub Actions and most CI set it).
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  if (ci == nullptr) return false;
  const std::string value(ci);
  return !value.empty() && value != "false" && value != "0";
}

}  // namespace ilgm::test

/// Skips the current test with `what` (a stream expression saying what is missing), or fails it
/// when running in CI. Use in a TEST body (it returns from the function).
#define ILGM_SKIP_OR_FAIL(what)                                                             \
  do {                                                                                      \
    if (::ilgm::test::in_ci()) {                                                            \
      GTEST_FAIL() << what                                                                  \
                   << " (CI is set: scripts/install-deps.sh installs it, so in CI this test " \
                      "must run)";                                                          \
    } else {                                                                                \
      GTEST_SKIP() << what << " (in CI, with CI=true, this test fails instead)";            \
    }                                                                                       \
  } while (0)
