#!/usr/bin/env bash
# Slurm job-array tests against a real single-node Slurm cluster on localhost
# (tests/slurm/cluster.sh). Needs root, slurm-wlm and munge (scripts/install-deps.sh --with-slurm)
# and a built ilgm (ILGM=path, default build/src/app/ilgm).
#
# 1. A small real sweep submitted with `make -f Makefile.jobs submit` as an array of 3 shards
#    plus the dependent index job gives run files bit-identical (dataset content hashes) to the
#    same sweep run locally in one process.
# 2. A forced failure in one shard is reported as FAILED by Slurm and as failed by
#    `ilgm status`; resubmitting the array completes the sweep without rerunning finished runs.
# 3. The same sweep run locally with `make -f Makefile.jobs -j 2 SHARDS=3` matches too.
# Prints "N passed, N failed" and exits non-zero on any failure.
set -uo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
ILGM=$(realpath "${ILGM:-build/src/app/ilgm}")
# The forced failure below needs ILGM_INJECT_FAULT, compiled in only with -DILGM_TEST_HOOKS=ON
# (scripts/test.sh configures build/ so).
if ! "$ILGM" --version | grep -q "test hooks"; then
  echo "test_slurm: $ILGM was built without -DILGM_TEST_HOOKS=ON (no ILGM_INJECT_FAULT)" >&2
  exit 1
fi
work=$(mktemp -d /tmp/ilgm-slurm-test.XXXXXX)
state=$work/cluster
passed=0 failed=0
timeout_s=${ILGM_SLURM_TIMEOUT:-900}

check() {  # check NAME COMMAND...
  local name=$1; shift
  if "$@"; then echo "PASS $name"; passed=$((passed + 1)); else echo "FAIL $name"; failed=$((failed + 1)); fi
}
cleanup() { tests/slurm/cluster.sh stop "$state" >/dev/null 2>&1 || true; }
trap cleanup EXIT

[[ -x $ILGM ]] || { echo "test_slurm: $ILGM is not built" >&2; exit 1; }
tests/slurm/cluster.sh start "$state" || { echo "test_slurm: the Slurm test cluster did not come up" >&2; exit 1; }
export SLURM_CONF=$state/slurm.conf

sweep=tests/slurm/small.toml
extra="--set MAXBABBLE=240"

wait_for_jobs() {  # wait until none of our jobs is pending or running
  local start=$SECONDS
  while squeue -h -o %i 2>/dev/null | grep -q .; do
    if (( SECONDS - start > timeout_s )); then
      echo "test_slurm: jobs still queued after ${timeout_s}s:" >&2; squeue >&2; return 1
    fi
    sleep 1
  done
}

hashes() {  # hashes DIR -> sorted "hash dataset" lines of every run file, keyed by file name
  (cd "$1/runs" && for f in */*.h5; do "$ILGM" hash "$f"; done) | sort
}

# -- reference: the whole sweep locally in one process
"$ILGM" run "$sweep" --output "$work/local" --threads 2 $extra >"$work/local.log" 2>&1
check "local reference sweep completes" test "$(ls "$work/local/runs/"*/*.h5 2>/dev/null | wc -l)" -gt 0

# -- 1. job array of 3 shards + dependent index job
make -s -f Makefile.jobs submit ILGM="$ILGM" SWEEP="$sweep" SHARDS=3 OUT="$work/slurm" CPUS=1 MEM=500M \
     TIME=00:20:00 EXTRA="$extra" >"$work/submit.log" 2>&1
cat "$work/submit.log"
wait_for_jobs
check "array: every task ran" test "$(ls "$work/slurm/slurm/"shard-*.out 2>/dev/null | wc -l)" -eq 3
check "array: index job built index.h5" test -s "$work/slurm/index.h5"
check "array: results bit-identical to one local process" diff <(hashes "$work/local") <(hashes "$work/slurm")
check "array: ilgm status reports all done" "$ILGM" status "$work/slurm"

# -- 2. forced failure in one shard (runs of shard 2 fail at run time), then resubmission
ILGM_INJECT_FAULT=shard:2 make -s -f Makefile.jobs submit ILGM="$ILGM" SWEEP="$sweep" SHARDS=3 \
     OUT="$work/fault" CPUS=1 MEM=500M TIME=00:20:00 EXTRA="$extra" >"$work/submit2.log" 2>&1
wait_for_jobs
array=$(cat "$work/fault/slurm/array.jobid")
check "fault: Slurm reports the shard task FAILED" \
  grep -q "JobState=FAILED" <(scontrol show job "${array}_2" 2>/dev/null; grep "ArrayJobId=$array ArrayTaskId=2 " "$state/jobcomp.txt" 2>/dev/null)
check "fault: ilgm status reports failed runs and exits non-zero" bash -c "! '$ILGM' status '$work/fault' > '$work/status.txt'"
check "fault: status names the reason" grep -q "injected fault" "$work/status.txt"
# the files of the shards that finished must not be rewritten by the resubmission
before=$(cd "$work/fault/runs" && stat -c '%n %i %Y' */*.h5 | sort)
make -s -f Makefile.jobs submit ILGM="$ILGM" SWEEP="$sweep" SHARDS=3 OUT="$work/fault" CPUS=1 MEM=500M \
     TIME=00:20:00 EXTRA="$extra" >"$work/submit3.log" 2>&1
wait_for_jobs
after=$(cd "$work/fault/runs" && stat -c '%n %i %Y' */*.h5 | sort)
check "resubmit: completes the sweep" "$ILGM" status "$work/fault"
check "resubmit: finished runs were not rerun" bash -c "comm -23 <(echo \"$before\") <(echo \"$after\") | grep -q . && exit 1 || exit 0"
check "resubmit: results bit-identical to one local process" diff <(hashes "$work/local") <(hashes "$work/fault")

# -- 3. local shards with make -j 2
make -s -f Makefile.jobs -j 2 ILGM="$ILGM" SWEEP="$sweep" SHARDS=3 OUT="$work/make" EXTRA="$extra" >"$work/make.log" 2>&1
check "make -j 2 SHARDS=3: index built" test -s "$work/make/index.h5"
check "make -j 2 SHARDS=3: results bit-identical to one local process" diff <(hashes "$work/local") <(hashes "$work/make")

echo "slurm: $passed passed, $failed failed"
cleanup  # stop the daemons before their state (pid files) is removed with the work folder
[[ $failed -eq 0 ]] && rm -rf "$work"
[[ $failed -eq 0 ]]
