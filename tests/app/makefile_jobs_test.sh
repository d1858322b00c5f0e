#!/usr/bin/env bash
# Makefile.jobs takes its output folder from the sweep ([output] dir, else results/<name>) unless
# OUT is given; a local run of two shards writes there. `submit` (against a fake sbatch and
# scontrol) cuts the shards into arrays of at most MAX_ARRAY_SIZE-1 tasks with their shard
# offsets, throttles each with ARRAY_LIMIT, makes the index job depend on all of them, and stops
# on a bad value naming the variable; the batch script runs shard offset+task.
# Usage: makefile_jobs_test.sh ILGM SOURCE_DIR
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

# -- submit, against a fake sbatch (records the --array or --dependency of each call with the
# ILGM_SHARD_OFFSET it was given, answers a job id like --parsable; FAKE_SBATCH_FAIL=N makes the
# N-th call fail) and a fake scontrol (MaxArraySize = FAKE_MAX_ARRAY_SIZE)
mkdir bin
cat >bin/sbatch <<'SH'
#!/bin/sh
d=$(dirname "$0")
n=$(( $(cat "$d/sbatch.count" 2>/dev/null || echo 0) + 1 )); echo "$n" >"$d/sbatch.count"
if [ "$n" = "${FAKE_SBATCH_FAIL:-}" ]; then echo "sbatch: error: QOSMaxSubmitJobPerUserLimit" >&2; exit 1; fi
for a; do
  case $a in --array=*|--dependency=*) echo "$a offset=${ILGM_SHARD_OFFSET:-}" >>"$d/sbatch.calls" ;; esac
done
echo "$((100 + n));test-cluster"
SH
cat >bin/scontrol <<'SH'
#!/bin/sh
[ "$*" = "show config" ] || exit 1
printf 'Configuration data as of 2024-01-01T00:00:00\nMaxArraySize            = %s\nMaxJobCount             = 10000\n' \
  "${FAKE_MAX_ARRAY_SIZE:-4}"
SH
chmod +x bin/sbatch bin/scontrol
submit() {  # submit make-arguments...: make submit into sub/; its log in submit.log
  rm -rf sub bin/sbatch.count bin/sbatch.calls
  jobs submit SWEEP=named.toml OUT=sub SBATCH="$work/bin/sbatch" SCONTROL="$work/bin/scontrol" "$@" >submit.log 2>&1
}
calls() { cat bin/sbatch.calls 2>/dev/null || true; }
expect_calls() {  # expect_calls WHAT EXPECTED-CALLS make-arguments...
  local what=$1 expected=$2
  shift 2
  submit "$@" || fail "$what: submit failed: $(cat submit.log)"
  [[ $(calls) == "$expected" ]] || fail "$what: sbatch calls
$(calls)
expected
$expected"
}
expect_calls "SHARDS=10 MAX_ARRAY_SIZE=4: arrays of 3, 3, 3, 1 tasks" "--array=1-3 offset=0
--array=1-3 offset=3
--array=1-3 offset=6
--array=1-1 offset=9
--dependency=afterany:101:102:103:104 offset=" SHARDS=10 MAX_ARRAY_SIZE=4
[[ $(cat sub/slurm/array.jobid) == $'101\n102\n103\n104' ]] || fail "array.jobid: $(cat sub/slurm/array.jobid)"
[[ $(cat sub/slurm/index.jobid) == 105 ]] || fail "index.jobid: $(cat sub/slurm/index.jobid)"
grep -q "submitted array job 104: shards 10-10 of 10 (task T runs shard 9+T)" submit.log || fail "log: $(cat submit.log)"
expect_calls "MAX_ARRAY_SIZE-1 shards: one array" "--array=1-3 offset=0
--dependency=afterany:101 offset=" SHARDS=3 MAX_ARRAY_SIZE=4
expect_calls "MAX_ARRAY_SIZE shards: two arrays" "--array=1-3 offset=0
--array=1-1 offset=3
--dependency=afterany:101:102 offset=" SHARDS=4 MAX_ARRAY_SIZE=4
expect_calls "Slurm's default MaxArraySize 1001" "--array=1-1000 offset=0
--array=1-500 offset=1000
--dependency=afterany:101:102 offset=" SHARDS=1500 MAX_ARRAY_SIZE=1001
expect_calls "ARRAY_LIMIT throttles every array" "--array=1-3%2 offset=0
--array=1-2%2 offset=3
--dependency=afterany:101:102 offset=" SHARDS=5 MAX_ARRAY_SIZE=4 ARRAY_LIMIT=2
expect_calls "MaxArraySize from scontrol" "--array=1-3 offset=0
--array=1-3 offset=3
--array=1-1 offset=6
--dependency=afterany:101:102:103 offset=" SHARDS=7
# an sbatch that fails stops the submission: no index job, the arrays already queued are named
if FAKE_SBATCH_FAIL=2 submit SHARDS=10 MAX_ARRAY_SIZE=4; then fail "a failed sbatch was not reported"; fi
[[ $(calls) == "--array=1-3 offset=0" ]] || fail "failed sbatch: calls $(calls)"
grep -q "sbatch failed for the array of shards 4-6 of 10; array jobs already submitted: 101" submit.log ||
  fail "failed sbatch: $(cat submit.log)"
[[ $(cat sub/slurm/array.jobid) == 101 ]] || fail "failed sbatch: array.jobid $(cat sub/slurm/array.jobid)"
# bad values stop make before any sbatch, naming the variable and the value
refused() {  # refused MESSAGE make-arguments...
  local message=$1
  shift
  if submit "$@"; then fail "submit $* was accepted"; fi
  grep -qF -- "$message" submit.log || fail "submit $*: no '$message' in: $(cat submit.log)"
  [[ ! -e bin/sbatch.count ]] || fail "submit $*: sbatch was called"
}
refused "SHARDS=abc is not a whole number >= 1" SHARDS=abc
refused "SHARDS=0 is not a whole number >= 1" SHARDS=0
refused "SHARDS=010 is not a whole number >= 1" SHARDS=010
refused "SHARDS=-3 is not a whole number >= 1" SHARDS=-3
refused "SHARDS= is not a whole number >= 1" SHARDS=
refused "ARRAY_LIMIT=ten is not a whole number >= 1" SHARDS=10 ARRAY_LIMIT=ten
refused "ARRAY_LIMIT=0 is not a whole number >= 1" SHARDS=10 ARRAY_LIMIT=0
refused "MAX_ARRAY_SIZE=1k is not a whole number >= 1" SHARDS=10 MAX_ARRAY_SIZE=1k
refused "MAX_ARRAY_SIZE=0: Slurm's MaxArraySize=0 disables job arrays" SHARDS=10 MAX_ARRAY_SIZE=0
refused "MAX_ARRAY_SIZE=1 allows only the array index 0" SHARDS=10 MAX_ARRAY_SIZE=1
FAKE_MAX_ARRAY_SIZE=x refused "MAX_ARRAY_SIZE=x (the MaxArraySize of '$work/bin/scontrol show config') is not" SHARDS=10
refused "MAX_ARRAY_SIZE is not given and 'false show config' printed no MaxArraySize" SHARDS=10 SCONTROL=false
# ... and SHARDS for a local run too
if jobs -n SWEEP=named.toml SHARDS=two >bad.log 2>&1; then fail "local SHARDS=two was accepted"; fi
grep -q "SHARDS=two is not a whole number >= 1" bad.log || fail "local SHARDS=two: $(cat bad.log)"

# the batch script: task T of the array with offset O runs shard O+T and links shard-K.out to its log
cat >bin/ilgm <<'SH'
#!/bin/sh
echo "ilgm $*"
SH
chmod +x bin/ilgm
task() {  # task OFFSET TASK: array.sbatch as Slurm runs task TASK of array job 103
  mkdir -p o/slurm/tasks && : >"o/slurm/tasks/103_$2.out"
  env ILGM_BIN="$work/bin/ilgm" ILGM_SWEEP=s.toml ILGM_OUT=o ILGM_SHARDS=10 ILGM_SHARD_OFFSET="$1" \
      ILGM_EXTRA="--set X=1" SLURM_JOB_ID=110 SLURM_ARRAY_JOB_ID=103 SLURM_ARRAY_TASK_ID="$2" \
      SLURM_CPUS_PER_TASK=3 bash "$src/sweeps/slurm/array.sbatch"
}
out=$(task 6 2) || fail "array.sbatch offset 6 task 2: $out"
grep -qx -- "ilgm run s.toml --output o --shard 8 --of 10 --threads 3 --no-index --set X=1" <<<"$out" ||
  fail "array.sbatch offset 6 task 2: $out"
[[ $(readlink o/slurm/shard-8.out) == tasks/103_2.out ]] || fail "shard-8.out: $(ls -l o/slurm)"
out=$(task "" 3) || fail "array.sbatch without offset: $out"
grep -q -- "--shard 3 --of 10" <<<"$out" || fail "array.sbatch without offset: $out"
if out=$(task 6x 1 2>&1); then fail "array.sbatch took ILGM_SHARD_OFFSET=6x: $out"; fi
grep -q "ILGM_SHARD_OFFSET=6x is not a whole number" <<<"$out" || fail "array.sbatch offset 6x: $out"

# a real local run of two shards lands in the sweep's folder
jobs -j 2 SWEEP=named.toml SHARDS=2 >run.log 2>&1 || { cat run.log; fail "local run"; }
[[ -f results/named-sweep/index.h5 && -f results/named-sweep/sweep.toml ]] ||
  fail "no index.h5 or sweep.toml in results/named-sweep: $(ls -R)"
[[ $(ls results/named-sweep/runs/*/*.h5 | wc -l) -eq 2 ]] || fail "run files: $(ls -R results/named-sweep/runs)"
echo "makefile_jobs_test: ok"
