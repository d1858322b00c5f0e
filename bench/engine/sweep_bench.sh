#!/usr/bin/env bash
# Whole-program benchmarks of the sweep engine with real ILGM learners (bench/README.md,
# "engine: sweeps"). Medians over REPS alternating repetitions (the machine is shared and noisy).
#
#   [RUNS=8] [PRESET=SE1b] [ATTEMPTS=<the preset's MAXBABBLE>] [PARTS="efficiency overhead memory"]
#     [BENCH_DIR=/tmp] bench/engine/sweep_bench.sh [REPS]
#                                    (REPS default 5; needs build/src/app/ilgm, /usr/bin/time)
#
# The sweeps write their results under BENCH_DIR (a fresh directory, removed at the end):
# BENCH_DIR=/dev/shm (tmpfs) shows what of the output's cost is the disk's.
#
# snapshot_every is ATTEMPTS / 10, which is every preset's own at its own MAXBABBLE.
#
# 1. parallel efficiency: RUNS SE1b learners, --threads 1 vs --threads 2: T1 / (2 T2)
# 2. HDF5 overhead: the same RUNS learners with output disabled vs the default output (curves,
#    tests, weight snapshots, postures) vs everything (plus the optional per-attempt table), all
#    with 2 threads: T_out / T_off - 1; and, from `ilgm run`'s own report, the writer's
#    CPU time as a share of the learners' (thread CPU clocks: not moved by the machine's drift,
#    but without what the writer costs the learners through the shared cores and caches), and
#    how long the sweep's end waited for the output after the last learner
# 3. peak memory (max RSS): 8 vs 32 runs, and MAXBABBLE x1 vs x4; `ilgm index` alone over 16,
#    64 and 256 short runs (docs/HDF5.md, "index.h5")
set -euo pipefail
cd "$(dirname "$0")/../.."
# shellcheck source=bench_lib.sh
source bench/engine/bench_lib.sh
ILGM=${ILGM:-build/src/app/ilgm}
REPS=${1:-5}
work=$(mktemp -d "${BENCH_DIR:-/tmp}/ilgm-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT
runs=${RUNS:-8}  # learners in the sweep (replicates of PRESET)
preset=${PRESET:-SE1b}
parts=${PARTS:-efficiency overhead memory}
# The preset's own MAXBABBLE unless ATTEMPTS is given; curve_block, tests, ... as in the preset.
attempts=${ATTEMPTS:-$(preset_attempts "$ILGM" "$preset")}
[[ $attempts =~ ^[0-9]+$ ]] || { echo "sweep_bench: ATTEMPTS must be a number" >&2; exit 2; }
has() { [[ " $parts " == *" $1 "* ]]; }

sweep() { bench_sweep "$1" "$preset" "$2" "$3" "$4" "$5"; }  # sweep FILE REPLICATES ENABLED RECORD MAXBABBLE

elapsed() {  # elapsed SWEEP THREADS -> "wall cpu" seconds of one fresh run (cpu = user + sys)
  local out=$work/out-$RANDOM
  /usr/bin/time -f '%e %U %S' -o "$work/time" "$ILGM" run "$1" --output "$out" --threads "$2" \
    --no-index >/dev/null 2>"$work/log"
  rm -rf "$out"
  awk '{printf "%s %.2f\n", $1, $2 + $3}' "$work/time"
}
writer_share() {  # the writer's CPU as % of the learners', from the last run's own report
  sed -n 's/.*writing the results took .* s of CPU, \([0-9.]*\) % of the learners.*/\1/p' "$work/log"
}
output_tail() {  # ms from the last learner's end to the output's, from the last run's report
  sed -n 's/.*after the last learner, \([0-9.]*\) s to finish.*/\1/p' "$work/log" |
    awk '{printf "%.0f", $1 * 1000}'
}


sweep "$work/off.toml" "$runs" false false "$attempts"
sweep "$work/default.toml" "$runs" true false "$attempts"
sweep "$work/full.toml" "$runs" true true "$attempts"
t1=(); t2=(); tdef=(); tfull=(); c2=(); cdef=(); cfull=(); wdef=(); wfull=(); edef=(); efull=()
run() {  # run VAR SWEEP THREADS: appends wall to VAR and, for 2 threads, cpu to the c-array
  local r; r=$(elapsed "$2" "$3")
  eval "$1+=(${r%% *})"
  case $1 in
    t2) c2+=("${r##* }") ;;
    tdef) cdef+=("${r##* }"); wdef+=("$(writer_share)"); edef+=("$(output_tail)") ;;
    tfull) cfull+=("${r##* }"); wfull+=("$(writer_share)"); efull+=("$(output_tail)") ;;
  esac
}
timed() { has efficiency || has overhead; }
timed || REPS=0  # memory alone: no timed sweeps and no timing report
for r in $(seq "$REPS"); do  # order alternates, so a drifting load favours no variant
  if (( r % 2 )); then
    if has efficiency; then run t1 "$work/off.toml" 1; fi
    run t2 "$work/off.toml" 2
    if has overhead; then run tdef "$work/default.toml" 2; run tfull "$work/full.toml" 2; fi
  else
    if has overhead; then run tfull "$work/full.toml" 2; run tdef "$work/default.toml" 2; fi
    run t2 "$work/off.toml" 2
    if has efficiency; then run t1 "$work/off.toml" 1; fi
  fi
done
if timed; then
echo "$runs x $preset (MAXBABBLE=$attempts), medians of $REPS:"
m2=$(med "${t2[@]}")
if has efficiency; then m1=$(med "${t1[@]}"); echo "  1 thread, output off:     ${m1} s   (all: ${t1[*]})"; fi
echo "  2 threads, output off:    ${m2} s   (all: ${t2[*]}; cpu ${c2[*]})"
if has overhead; then
  md=$(med "${tdef[@]}"); mf=$(med "${tfull[@]}")
  echo "  2 threads, default output: ${md} s  (all: ${tdef[*]}; cpu ${cdef[*]})"
  echo "  2 threads, + attempt table: ${mf} s (all: ${tfull[*]}; cpu ${cfull[*]})"
fi
# Ratios per repetition, paired (the runs of one repetition are seconds apart, so they share
# the machine's load), then their median: robust to load that drifts between repetitions.
ratio() { echo "$1" | bc -l; }
eff=(); odef=(); ofull=(); cpu_def=(); cpu_full=()
for i in "${!t2[@]}"; do
  if has efficiency; then eff+=("$(ratio "${t1[$i]} / (2 * ${t2[$i]})")"); fi
  has overhead || continue
  odef+=("$(ratio "(${tdef[$i]} / ${t2[$i]} - 1) * 100")")
  ofull+=("$(ratio "(${tfull[$i]} / ${t2[$i]} - 1) * 100")")
  cpu_def+=("$(ratio "(${cdef[$i]} / ${c2[$i]} - 1) * 100")")
  cpu_full+=("$(ratio "(${cfull[$i]} / ${c2[$i]} - 1) * 100")")
done
if has efficiency; then
  printf '  parallel efficiency T1/(2 T2):   median of paired %.3f (of medians %.3f)\n' \
    "$(med "${eff[@]}")" "$(ratio "$m1 / (2 * $m2)")"
fi
if has overhead; then
printf '  overhead, default output:        median of paired %+.2f %% (of medians %+.2f %%); CPU time %+.2f %%\n' \
  "$(med "${odef[@]}")" "$(ratio "($md / $m2 - 1) * 100")" "$(med "${cpu_def[@]}")"
printf '  overhead, with attempt table:    median of paired %+.2f %% (of medians %+.2f %%); CPU time %+.2f %%\n' \
  "$(med "${ofull[@]}")" "$(ratio "($mf / $m2 - 1) * 100")" "$(med "${cpu_full[@]}")"
echo "  writer thread CPU / learners' CPU (ilgm's own report; receiving the records included):"
echo "    default output: median $(med "${wdef[@]}") % (all: ${wdef[*]})"
echo "    + attempt table: median $(med "${wfull[@]}") % (all: ${wfull[*]})"
echo "  after the last learner, the output's end (ilgm's own report), ms:"
echo "    default output: median $(med "${edef[@]}") (all: ${edef[*]})"
echo "    + attempt table: median $(med "${efull[@]}") (all: ${efull[*]})"
fi
fi  # timed
has memory || exit 0

rss() {  # rss SWEEP -> max RSS in MiB of the run loop (2 threads, full output, no index)
  local out=$work/rss-$RANDOM
  /usr/bin/time -f %M "$ILGM" run "$1" --output "$out" --threads 2 --no-index 2>&1 >/dev/null | tail -n 1 | awk '{printf "%.1f", $1/1024}'
  rm -rf "$out"
}
sweep "$work/m8.toml" 8 true true "$attempts"
sweep "$work/m32.toml" 32 true true "$attempts"
sweep "$work/m8x4.toml" 8 true true "$(( attempts * 4 ))"
echo "peak memory of the run loop (max RSS, 2 threads, full output, --no-index):"
echo "  8 runs x $attempts attempts:  $(rss "$work/m8.toml") MiB"
echo "  32 runs x $attempts attempts: $(rss "$work/m32.toml") MiB"
echo "  8 runs x $(( attempts * 4 )) attempts: $(rss "$work/m8x4.toml") MiB"

index_rss() {  # index_rss N -> max RSS in MiB of `ilgm index` over N short runs of PRESET
  local dir=$work/ix-$1
  cat > "$work/ix.toml" <<TOML
name = "ix"
base = "$preset"
master_seed = 1
[set]
MAXBABBLE = 200
snapshot_every = 100
curve_block = 50
test_attempts = 5
[seeds]
replicates = $1
TOML
  "$ILGM" run "$work/ix.toml" --output "$dir" --threads 2 --no-index >/dev/null 2>&1
  /usr/bin/time -f %M "$ILGM" index "$dir" 2>&1 >/dev/null | tail -n 1 | awk '{printf "%.1f", $1/1024}'
  rm -rf "$dir"
}
echo "peak memory of ilgm index alone (short runs: MAXBABBLE 200):"
for n in 16 64 256; do echo "  $n runs: $(index_rss "$n") MiB"; done
