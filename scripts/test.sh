#!/usr/bin/env bash
# Runs every test of ilgm: the GoogleTest suite in a Release build, the mutants the tests must
# catch (tests/mutants/run_mutants.py, in build-mutants/), the same suite under
# AddressSanitizer + UndefinedBehaviorSanitizer, the engine and app tests under
# ThreadSanitizer, the Slurm job-array tests on a single-node cluster, the libFuzzer targets
# (tests/fuzz, a minute each) and the Python analysis tests (pytest, notebooks). Every build
# has the test hooks on (-DILGM_TEST_HOOKS=ON). Installs missing Debian packages first (as root).
#
#   scripts/test.sh            everything (what CI runs)
#   scripts/test.sh --quick    the Release suite only (for quick iterations)
#   scripts/test.sh --sanitize address|thread   one sanitizer build only
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
jobs=$(nproc)

mode=all
case "${1:-}" in
  "") ;;
  --quick) mode=quick ;;
  --sanitize) mode="${2:?--sanitize needs address or thread}" ;;
  *) echo "usage: scripts/test.sh [--quick | --sanitize address|thread]" >&2; exit 2 ;;
esac

if [[ $mode == all ]]; then scripts/install-deps.sh --with-slurm; else scripts/install-deps.sh; fi

run_suite() {  # run_suite BUILD_DIR SANITIZER [ctest label]
  local dir=$1 sanitize=$2 label=${3:-}
  local compilers=()
  # ThreadSanitizer needs an OpenMP runtime it can see through: clang's libomp with the Archer
  # tool (libgomp's barriers are invisible to TSan and give false reports).
  [[ $sanitize == thread ]] && compilers=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++)
  echo "== build $dir (sanitize='${sanitize}')"
  # ILGM_TEST_HOOKS compiles in the fault injection (ILGM_INJECT_FAULT) that the run tests and
  # the Slurm tests (which use build/) need; a build without it ignores the variable.
  cmake -S . -B "$dir" "${compilers[@]}" -G Ninja -DCMAKE_BUILD_TYPE=$([[ -z $sanitize ]] && echo Release || echo RelWithDebInfo) \
        -DILGM_SANITIZE="$sanitize" -DILGM_BUILD_BENCH=$([[ -z $sanitize ]] && echo ON || echo OFF) \
        -DILGM_TEST_HOOKS=ON >/dev/null
  cmake --build "$dir" -j "$jobs"
  echo "== ctest $dir"
  local args=(--test-dir "$dir" --output-on-failure -j "$jobs")
  [[ -n $label ]] && args+=(-L "$label")
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1" \
  OMP_TOOL_LIBRARIES=$([[ $sanitize == thread ]] && ls /usr/lib/llvm-*/lib/libarcher.so 2>/dev/null | tail -n 1) \
  ctest "${args[@]}"
}

case $mode in
  quick) run_suite build "" ;;
  address) run_suite build-asan address ;;
  thread) run_suite build-tsan thread 'sweep|store|exec|app' ;;
  all)
    run_suite build ""
    # The tests must catch the mutants of tests/mutants/mutants.toml (docs/EXECUTION.md,
    # "Mutants"): about 7 minutes on 2 cores the first time, mostly building build-mutants/,
    # and 3 after that. The bound turns a hang into a failure.
    echo "== mutants"
    timeout 30m /usr/bin/python3 tests/mutants/run_mutants.py --jobs "$jobs"
    run_suite build-asan address
    run_suite build-tsan thread 'sweep|store|exec|app'
    echo "== Slurm job-array tests"
    ILGM="$root/build/src/app/ilgm" tests/slurm/test_slurm.sh
    # libFuzzer on the sweep loader and the completeness check, 60 s each (docs/RELIABILITY.md,
    # "Fuzzing"); builds build-fuzz/ with clang.
    echo "== fuzz"
    tests/fuzz/run_fuzz.sh 60
    if [[ -d analysis/tests ]]; then
      echo "== pytest analysis"
      ILGM_BIN="$root/build/src/app/ilgm" /usr/bin/python3 -m pytest -q analysis/tests
    fi
    ;;
esac
echo "== all requested tests passed"
