#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz in build-fuzz/ (clang, -DILGM_FUZZ=ON) and runs
# each for SECONDS (default 60) over a scratch copy of its committed corpus, so the inputs
# libFuzzer adds never land in the repository. Prints each target's executions; exits non-zero
# if any target crashes, leaks, hangs past -timeout or exceeds -rss_limit_mb. The input that did
# it is kept in build-fuzz/fuzz-artifacts/<target>/ (rerun it: build-fuzz/tests/fuzz/<target> FILE).
#
#   tests/fuzz/run_fuzz.sh [SECONDS]
#
# ILGM_FUZZ_ARGS adds libFuzzer flags to every target (e.g. "-jobs=2", or "-seed=1" to repeat).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
seconds=${1:-60}
build=$root/build-fuzz
jobs=$(nproc)

echo "== build $build (libFuzzer, address+undefined)"
cmake -S . -B "$build" -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DILGM_FUZZ=ON -DILGM_BUILD_TESTS=OFF \
      -DILGM_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target fuzz_sweep_file fuzz_run_status

scratch=$(mktemp -d "${TMPDIR:-/tmp}/ilgm-fuzz.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
status=0
for target in sweep_file:sweep run_status:run_status; do
  name=fuzz_${target%%:*}
  seeds=${target##*:}
  work=$scratch/$name
  mkdir -p "$work/corpus" "$work/artifacts" "$work/tmp"
  cp tests/fuzz/corpus/"$seeds"/* "$work/corpus/"
  args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
        -artifact_prefix="$work/artifacts/")
  [[ -f tests/fuzz/$seeds.dict ]] && args+=(-dict="$root/tests/fuzz/$seeds.dict")
  read -r -a extra <<<"${ILGM_FUZZ_ARGS:-}"
  args+=("${extra[@]}")
  echo "== $name ${seconds}s over $(ls "$work/corpus" | wc -l) seeds"
  start=$(date +%s)
  rc=0
  # The targets' scratch directories go to the scratch TMPDIR, removed with it.
  (cd "$work" && TMPDIR=$work/tmp UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     "$build/tests/fuzz/$name" "${args[@]}" corpus >"$work/log" 2>&1) || rc=$?
  execs=$(awk '/stat::number_of_executed_units/ {print $2}' "$work/log")
  echo "$name: ${execs:-?} executions in $(( $(date +%s) - start )) s, corpus $(ls "$work/corpus" | wc -l) inputs, exit $rc"
  if (( rc != 0 )); then
    status=1
    kept=$build/fuzz-artifacts/$name
    mkdir -p "$kept"
    cp -r "$work/artifacts/." "$kept/" 2>/dev/null || true
    tail -n 60 "$work/log"
    echo "$name FAILED; its input is in $kept/"
  fi
done
exit $status
