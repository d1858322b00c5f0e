#!/usr/bin/env bash
# Makefile.jobs takes its output folder from the sweep ([output] dir, else results/<name>) unless
# OUT is given; a local run of two shards writes there. Usage: makefile_jobs_test.sh ILGM SOURCE_DIR
set -euo pipefail
ilgm=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
jobs() { make -s -f "$src/Makefile.jobs" ILGM="$ilgm" "$@"; }

cat >named.toml <<'TOML'
name = "named-sweep"
base = "SE1a"
[set]
MAXBABBLE = 40
snapshot_every = 20
curve_block = 20
test_attempts = 10
[product]
Randomness = [0.85, 1.0]
TOML
cat >dir.toml <<'TOML'
name = "with-dir"
base = "SE1a"
[output]
dir = "elsewhere/out"
TOML

# the folder of the sweep: its name, its [output] dir, --name in EXTRA, or OUT (the dry run's
# commands are captured first: grep -q would close the pipe early under pipefail)
expect() {  # expect WHAT PATTERN make-arguments...
  local what=$1 pattern=$2 out
  shift 2
  out=$(jobs -n "$@") || fail "$what: make failed"
  grep -q -- "$pattern" <<<"$out" || fail "$what: no '$pattern' in: $out"
}
expect name "--output results/named-sweep --shard 1 --of 2" SWEEP=named.toml SHARDS=2
expect "[output] dir" "--output elsewhere/out --shard 2 --of 2" SWEEP=dir.toml SHARDS=2
expect "--name in EXTRA" "--output results/renamed " SWEEP=named.toml SHARDS=2 EXTRA="--name renamed"
expect OUT "--output given --shard" SWEEP=named.toml SHARDS=2 OUT=given
expect status "status elsewhere/out" status SWEEP=dir.toml
# a sweep that cannot be read: the error of ilgm plan, and make stops before running anything
if jobs SWEEP=missing.toml SHARDS=2 >out.log 2>&1; then fail "a missing sweep ran"; fi
grep -q "no output folder for missing.toml" out.log || fail "message: $(cat out.log)"
grep -q "cannot read sweep file 'missing.toml'" out.log || fail "plan's message: $(cat out.log)"

# a real local run of two shards lands in the sweep's folder
jobs -j 2 SWEEP=named.toml SHARDS=2 >run.log 2>&1 || { cat run.log; fail "local run"; }
[[ -f results/named-sweep/index.h5 && -f results/named-sweep/sweep.toml ]] ||
  fail "no index.h5 or sweep.toml in results/named-sweep: $(ls -R)"
[[ $(ls results/named-sweep/runs/*/*.h5 | wc -l) -eq 2 ]] || fail "run files: $(ls -R results/named-sweep/runs)"
echo "makefile_jobs_test: ok"
