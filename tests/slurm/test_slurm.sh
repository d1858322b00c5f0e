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
# 4. The cluster's MaxArraySize is 4 (slurm.conf.in), so an array holds at most 3 tasks: 7 shards
#    go as 3 arrays (3 + 3 + 1 tasks), every shard runs exactly once, the index job depends on
#    all the arrays and starts after their last task, and the results match one local process.
# 5. ARRAY_LIMIT=1: every array runs one task at a time.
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

# The finished jobs of jobcomp.txt, one line each: ARRAY_JOB TASK STATE START END, ARRAY_JOB "-"
# and TASK the job id for a job that is no array task. START and END are ISO times (compare as text).
finished() {
  awk '{ delete f
         for (i = 1; i <= NF; i++) { n = index($i, "="); f[substr($i, 1, n - 1)] = substr($i, n + 1) }
         if ("ArrayJobId" in f) print f["ArrayJobId"], f["ArrayTaskId"], f["JobState"], f["StartTime"], f["EndTime"]
         else print "-", f["JobId"], f["JobState"], f["StartTime"], f["EndTime"] }' "$state/jobcomp.txt"
}
tasks_of() { finished | awk -v ids=" $* " 'index(ids, " " $1 " ")'; }  # tasks_of ARRAY_JOB...
completed() { local a; for a; do tasks_of "$a" | grep -c ' COMPLETED ' | tr '\n' ' '; done; }  # per array
not_before() { [[ -n $1 && -n $2 && ! $1 < $2 ]]; }                      # not_before TIME1 TIME2
shards_ran() {  # shards_ran DIR: the shard of every task log in DIR/slurm/tasks, sorted
  cat "$1"/slurm/tasks/*.out | sed -n 's/^\[slurm\] .* runs shard \([0-9]*\) of .*/\1/p' | sort -n | tr '\n' ' '
}
links_ok() {  # links_ok DIR N: DIR/slurm/shard-K.out, K = 1..N, each the log of a task that ran shard K
  local k
  for k in $(seq "$2"); do grep -q "runs shard $k of $2 " "$1/slurm/shard-$k.out" || return 1; done
}

depends_on_all() {  # depends_on_all DEPENDENCY ARRAY_JOB...: scontrol's Dependency= names each array
  local dependency=$1 a
  shift
  (( $# > 0 )) || return 1
  for a; do grep -qF "afterany:${a}_*" <<<"$dependency" || return 1; done
}
one_at_a_time() {  # one_at_a_time ARRAY_JOB...: in each, no task started before the previous one ended
  local a
  (( $# > 0 )) || return 1
  for a; do
    tasks_of "$a" | sort -k4 | awk 'NR > 1 && $4 < end { bad = 1 } { end = $5 } END { exit bad }' || return 1
  done
}

# -- 4. 7 shards, more than one array may hold here (MaxArraySize=4: tasks 1..3)
split_extra="$extra --replicates 4"  # 8 runs: every one of the 7 shards has a run
"$ILGM" run "$sweep" --output "$work/local8" --threads 2 $split_extra >"$work/local8.log" 2>&1
check "split: the cluster refuses an array of 4 tasks" bash -c '! sbatch --array=1-4 --output=/dev/null --wrap true >/dev/null 2>&1'
make -s -f Makefile.jobs submit ILGM="$ILGM" SWEEP="$sweep" SHARDS=7 OUT="$work/split" CPUS=1 MEM=500M \
     TIME=00:20:00 EXTRA="$split_extra" >"$work/submit4.log" 2>&1
cat "$work/submit4.log"
index=$(cat "$work/split/slurm/index.jobid")
# asked before the arrays finish (Slurm drops a dependency once it is met)
dependency=$([[ -n $index ]] && scontrol show job "$index" | grep -o 'Dependency=[^ ]*')
wait_for_jobs
mapfile -t arrays < <(cat "$work/split/slurm/array.jobid")
check "split: 3 arrays in array.jobid" test "${#arrays[@]}" -eq 3
check "split: 3 + 3 + 1 tasks, all COMPLETED" test "$(completed "${arrays[@]}")" = "3 3 1 "
check "split: every shard ran exactly once" test "$(shards_ran "$work/split")" = "1 2 3 4 5 6 7 "
check "split: shard-K.out is the log of shard K" links_ok "$work/split" 7
check "split: the index job depends on every array" depends_on_all "$dependency" "${arrays[@]}"
last_end=$(tasks_of "${arrays[@]}" | awk '{ print $5 }' | sort | tail -n 1)
index_start=$(finished | awk -v j="$index" '$1 == "-" && $2 == j { print $4 }')
check "split: the index job started after the last task ended" not_before "$index_start" "$last_end"
check "split: index job built index.h5" test -s "$work/split/index.h5"
check "split: ilgm status reports all done" "$ILGM" status "$work/split"
check "split: results bit-identical to one local process" diff <(hashes "$work/local8") <(hashes "$work/split")

# -- 5. ARRAY_LIMIT=1: tasks long enough (about 2 s) that two tasks of an array started together
# would overlap by whole seconds in jobcomp's times
make -s -f Makefile.jobs submit ILGM="$ILGM" SWEEP="$sweep" SHARDS=7 OUT="$work/limit" CPUS=1 MEM=500M \
     TIME=00:20:00 ARRAY_LIMIT=1 EXTRA="--set MAXBABBLE=6000" >"$work/submit5.log" 2>&1
cat "$work/submit5.log"
wait_for_jobs
mapfile -t arrays < <(cat "$work/limit/slurm/array.jobid")
check "limit: 3 arrays of 3 + 3 + 1 tasks, all COMPLETED" test "$(completed "${arrays[@]}")" = "3 3 1 "
check "limit: Slurm throttles every array to 1 task" \
  test "$(for a in "${arrays[@]}"; do scontrol show job "$a" | grep -o 'ArrayTaskThrottle=[0-9]*' | sort -u; done | tr '\n' ' ')" \
       = "ArrayTaskThrottle=1 ArrayTaskThrottle=1 ArrayTaskThrottle=1 "
check "limit: each array ran one task at a time" one_at_a_time "${arrays[@]}"
check "limit: every shard ran exactly once" test "$(shards_ran "$work/limit")" = "1 2 3 4 5 6 7 "
check "limit: ilgm status reports all done" "$ILGM" status "$work/limit"

echo "slurm: $passed passed, $failed failed"
cleanup  # stop the daemons before their state (pid files) is removed with the work folder
trap - EXIT  # a second cluster.sh stop would make the state folder again (mkdir -p)
[[ $failed -eq 0 ]] && rm -rf "$work"
[[ $failed -eq 0 ]]
