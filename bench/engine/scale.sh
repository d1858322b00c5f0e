#!/usr/bin/env bash
# scale.sh — how the phases of a sweep grow with its number of runs (bench/README.md,
# "engine: scale").
#
#   bench/engine/scale.sh [--ilgm PATH] [--threads T] [--out DIR] [--plan-only] [N ...]
#
# For each N (default 1000 10000 100000 1000000): a sweep of N tiny runs (SE1a at MAXBABBLE 20,
# one curve block, one test of 10 trials: the per-run costs of the engine, not of learning) is
# planned, run, asked for its status and indexed, each phase once, with its wall time, CPU time
# (user + system) and peak resident memory from GNU time. N of 10^6 or more, and every N with
# --plan-only, is planned only; a plan the engine refuses is reported as such. Prints one table row per (N, phase), then a fitted
# growth per phase: the slope of time and of peak memory against N over the sizes measured
# (least squares), in microseconds and kilobytes per run.
set -euo pipefail
cd "$(dirname "$0")/../.."
ilgm=build/src/app/ilgm
threads=$(nproc)
out=$(mktemp -d /tmp/ilgm-scale.XXXXXX)
sizes=()
plan_only=0
while [[ $# -gt 0 ]]; do
  case $1 in
    --ilgm) ilgm=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --plan-only) plan_only=1; shift ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) [[ $1 =~ ^[0-9]+$ ]] || { echo "scale.sh: not a run count: '$1'" >&2; exit 2; }
       sizes+=("$1"); shift ;;
  esac
done
[[ ${#sizes[@]} -gt 0 ]] || sizes=(1000 10000 100000 1000000)
[[ -x $ilgm ]] || { echo "scale.sh: $ilgm is not built (cmake --build build)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "scale.sh: needs GNU time (apt-get install time)" >&2; exit 2; }
mkdir -p "$out"
results=$out/phases.tsv
: > "$results"

# phase N NAME CMD...: runs CMD under GNU time and appends "N NAME wall cpu peak_kb status".
phase() {
  local n=$1 name=$2; shift 2
  local t=$out/time.$n.$name status=0
  /usr/bin/time -o "$t" -f '%e %U %S %M' "$@" > "$out/$name.$n.out" 2>&1 || status=$?
  read -r wall user sys peak < <(tail -n 1 "$t")
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$n" "$name" "$wall" \
    "$(awk -v u="$user" -v s="$sys" 'BEGIN {printf "%.2f", u + s}')" "$peak" "$status" >> "$results"
}

for n in "${sizes[@]}"; do
  sweep=$out/scale$n.toml
  cat > "$sweep" <<TOML
name = "scale$n"
base = "SE1a"
master_seed = 1
[set]
MAXBABBLE = 20
snapshot_every = 20
curve_block = 20
test_attempts = 10
[seeds]
replicates = $n
[output]
dir = "$out/results$n"
TOML
  phase "$n" plan "$ilgm" plan "$sweep"
  if [[ $(awk -v n="$n" '$1 == n && $2 == "plan" {print $6}' "$results") != 0 ]]; then
    echo "scale.sh: N=$n: plan refused: $(grep -m1 'error' "$out/plan.$n.out" || true)" >&2
    continue
  fi
  [[ $plan_only == 1 || $n -ge 1000000 ]] && continue
  phase "$n" run "$ilgm" run "$sweep" --threads "$threads" --no-index
  phase "$n" status "$ilgm" status "$out/results$n"
  phase "$n" index "$ilgm" index "$out/results$n"
  rm -rf -- "$out/results$n"
done

echo "runs    phase    wall_s    cpu_s   peak_MB  exit"
awk -F'\t' '{printf "%-7s %-8s %6.2f %8.2f %9.1f  %s\n", $1, $2, $3, $4, $5 / 1024, $6}' "$results"
echo
echo "growth (least squares over the sizes measured, exit status 0 only):"
awk -F'\t' '$6 == 0 {
    k = $2; n[k]++; sx[k] += $1; sy[k] += $3; sm[k] += $5; sxx[k] += $1 * $1;
    sxy[k] += $1 * $3; sxm[k] += $1 * $5 }
  END { for (k in n) { d = n[k] * sxx[k] - sx[k] * sx[k];
    if (n[k] < 2 || d == 0) { printf "  %-8s one size only\n", k; continue }
    bt = (n[k] * sxy[k] - sx[k] * sy[k]) / d; bm = (n[k] * sxm[k] - sx[k] * sm[k]) / d;
    printf "  %-8s %8.1f us per run  %7.2f KB per run\n", k, bt * 1e6, bm } }' "$results"
echo "(raw table: $results)"
