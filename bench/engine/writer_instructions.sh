#!/usr/bin/env bash
# What the writer thread costs, counted in instructions by callgrind: repeatable to about 1 % (how
# often the writer wakes depends on timing), where this VM's timings drift by more than the
# changes being measured (bench/README.md, "engine: writer instructions"). Instructions are not
# time (system calls, page faults and cache misses are not in them), so this compares builds of
# the writer; the time it takes is ilgm run's report.
#
#   [PRESET=SE1a] [ATTEMPTS=false] bench/engine/writer_instructions.sh [ILGM ...]
#
# For each ILGM (default build/src/app/ilgm): two sweeps of PRESET (its own MAXBABBLE,
# snapshot_every = MAXBABBLE / 10, record_attempts = ATTEMPTS) with 4 and 16 runs, 2 threads,
# --no-index, under valgrind --tool=callgrind --separate-threads=yes. Prints the writer thread's
# instructions per run file, (I16 - I4) / 12, and per sweep, I4 - 4 x per run file.
set -euo pipefail
cd "$(dirname "$0")/../.."
# shellcheck source=bench_lib.sh
source bench/engine/bench_lib.sh
command -v valgrind >/dev/null || { echo "writer_instructions.sh: needs valgrind" >&2; exit 2; }
preset=${PRESET:-SE1a}
table=${ATTEMPTS:-false}
[[ $# -gt 0 ]] || set -- build/src/app/ilgm
work=$(mktemp -d /tmp/ilgm-writer-ir.XXXXXX)
trap 'rm -rf "$work"' EXIT

writer_instructions() {  # writer_instructions ILGM RUNS -> the writer thread's instruction count
  local ilgm=$1 runs=$2 attempts
  attempts=$(preset_attempts "$ilgm" "$preset")
  bench_sweep "$work/sweep.toml" "$preset" "$runs" true "$table" "$attempts"
  rm -rf "$work/out" "$work/cg"
  mkdir -p "$work/cg"
  valgrind --tool=callgrind --separate-threads=yes --callgrind-out-file="$work/cg/cg.%p" \
    "$ilgm" run "$work/sweep.toml" --output "$work/out" --threads 2 --no-index >/dev/null 2>&1
  # The writer is the thread whose profile holds writer_loop.
  local f
  for f in "$work"/cg/cg.*-*; do
    # (grep -c reads all of it: with -q, callgrind_annotate's SIGPIPE would fail the pipe.)
    if callgrind_annotate --inclusive=yes "$f" 2>/dev/null | grep -c 'writer_loop' >/dev/null; then
      awk '/^summary:/ {print $2; exit}' "$f"
      return
    fi
  done
  echo "writer_instructions.sh: no writer thread found in the profiles of $ilgm" >&2
  exit 1
}

for ilgm in "$@"; do
  i4=$(writer_instructions "$ilgm" 4)
  i16=$(writer_instructions "$ilgm" 16)
  per_run=$(( (i16 - i4) / 12 ))
  printf '%s (%s, record_attempts = %s): %.2f M instructions per run file, %.2f M per sweep\n' \
    "$ilgm" "$preset" "$table" "$(echo "$per_run / 1000000" | bc -l)" \
    "$(echo "($i4 - 4 * $per_run) / 1000000" | bc -l)"
done
