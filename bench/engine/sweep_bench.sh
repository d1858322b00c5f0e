#!/usr/bin/env bash
# Whole-program benchmarks of the sweep engine with real ILGM learners (bench/README.md,
# "engine: sweeps"). Medians over REPS alternating repetitions (the machine is shared and noisy).
#
#   bench/engine/sweep_bench.sh [REPS]     (default 5; needs build/src/app/ilgm, /usr/bin/time)
#
# 1. parallel efficiency: 8 SE1b learners, --threads 1 vs --threads 2: T1 / (2 T2)
# 2. HDF5 overhead: the same 8 learners with full output (weights, per-attempt table, postures)
#    vs output disabled, both with 2 threads: T_full / T_off - 1
# 3. peak memory (max RSS): 8 vs 32 runs, and MAXBABBLE x1 vs x4
set -euo pipefail
cd "$(dirname "$0")/../.."
ILGM=${ILGM:-build/src/app/ilgm}
REPS=${1:-5}
work=$(mktemp -d /tmp/ilgm-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
attempts=${ATTEMPTS:-3000}

sweep() {  # sweep FILE REPLICATES ENABLED RECORD MAXBABBLE
  cat > "$1" <<TOML
name = "bench"
base = "SE1b"
master_seed = 1
[set]
MAXBABBLE = $5
snapshot_every = $(( $5 / 4 ))
curve_block = $(( $5 / 10 ))
test_attempts = 100
record_attempts = $4
[seeds]
replicates = $2
[output]
enabled = $3
TOML
}

elapsed() {  # elapsed SWEEP THREADS -> wall seconds of one fresh run
  local out=$work/out-$RANDOM
  local t0 t1
  t0=$(date +%s.%N)
  "$ILGM" run "$1" --output "$out" --threads "$2" --no-index >/dev/null 2>&1
  t1=$(date +%s.%N)
  rm -rf "$out"
  echo "$t1 - $t0" | bc -l
}

median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

sweep "$work/off.toml" 8 false false "$attempts"
sweep "$work/full.toml" 8 true true "$attempts"
t1=(); t2=(); tfull=()
for r in $(seq "$REPS"); do
  t1+=("$(elapsed "$work/off.toml" 1)")
  t2+=("$(elapsed "$work/off.toml" 2)")
  tfull+=("$(elapsed "$work/full.toml" 2)")
done
m1=$(printf '%s\n' "${t1[@]}" | median)
m2=$(printf '%s\n' "${t2[@]}" | median)
mf=$(printf '%s\n' "${tfull[@]}" | median)
echo "8 x SE1b (MAXBABBLE=$attempts), medians of $REPS:"
echo "  1 thread, output off:  ${m1} s   (all: ${t1[*]})"
echo "  2 threads, output off: ${m2} s   (all: ${t2[*]})"
echo "  2 threads, full output: ${mf} s  (all: ${tfull[*]})"
printf '  parallel efficiency T1/(2 T2) = %.3f\n' "$(echo "$m1 / (2 * $m2)" | bc -l)"
printf '  HDF5 overhead T_full/T_off - 1 = %+.2f %%\n' "$(echo "($mf / $m2 - 1) * 100" | bc -l)"
# per-repetition ratios, paired (robust to drifting load)
for i in "${!t1[@]}"; do printf '%.3f ' "$(echo "${t1[$i]} / (2 * ${t2[$i]})" | bc -l)"; done | sed 's/^/  paired efficiencies: /'; echo
for i in "${!t2[@]}"; do printf '%+.2f%% ' "$(echo "(${tfull[$i]} / ${t2[$i]} - 1) * 100" | bc -l)"; done | sed 's/^/  paired overheads: /'; echo

rss() {  # rss SWEEP -> max RSS in MiB of one run with 2 threads and full output
  local out=$work/rss-$RANDOM
  /usr/bin/time -f %M "$ILGM" run "$1" --output "$out" --threads 2 2>&1 >/dev/null | tail -n 1 | awk '{printf "%.1f", $1/1024}'
  rm -rf "$out"
}
sweep "$work/m8.toml" 8 true true "$attempts"
sweep "$work/m32.toml" 32 true true "$attempts"
sweep "$work/m8x4.toml" 8 true true "$(( attempts * 4 ))"
echo "peak memory (max RSS, 2 threads, full output):"
echo "  8 runs x $attempts attempts:  $(rss "$work/m8.toml") MiB"
echo "  32 runs x $attempts attempts: $(rss "$work/m32.toml") MiB"
echo "  8 runs x $(( attempts * 4 )) attempts: $(rss "$work/m8x4.toml") MiB"
