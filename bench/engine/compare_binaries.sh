#!/usr/bin/env bash
# Two builds of ilgm against each other on the same sweep, in one series, so that the machine's
# drift hits both alike (bench/README.md, "engine: two builds compared").
#
#   [RUNS=32] [PRESET=SE1a] [TABLE=true] bench/engine/compare_binaries.sh OLD_ILGM NEW_ILGM [REPS]
#   (REPS default 15)
#
# Each repetition runs, in rotating order, RUNS learners of PRESET (its own MAXBABBLE,
# snapshot_every = MAXBABBLE / 10) with output disabled (NEW) and with the default output (OLD,
# NEW; with the per-attempt table as well if TABLE=true), 2 threads, --no-index. Prints the
# medians of the paired overheads T_out / T_off - 1 of each binary, in wall and CPU time
# (user + sys), and of T_new / T_old.
set -euo pipefail
# shellcheck source=bench_lib.sh
source "$(dirname "$0")/bench_lib.sh"
old=${1:?usage: compare_binaries.sh OLD_ILGM NEW_ILGM [REPS]}
new=${2:?usage: compare_binaries.sh OLD_ILGM NEW_ILGM [REPS]}
reps=${3:-15}
runs=${RUNS:-32}
preset=${PRESET:-SE1a}
work=$(mktemp -d /tmp/ilgm-compare.XXXXXX)
trap 'rm -rf "$work"' EXIT
attempts=$(preset_attempts "$new" "$preset")
table=${TABLE:-false}
[[ $table == true || $table == false ]] || { echo "compare_binaries: TABLE must be true or false" >&2; exit 2; }
for enabled in true false; do
  bench_sweep "$work/$enabled.toml" "$preset" "$runs" "$enabled" "$table" "$attempts"
done
one() {  # one ILGM SWEEP -> "wall cpu"
  rm -rf "$work/out"
  /usr/bin/time -f '%e %U %S' -o "$work/time" "$1" run "$2" --output "$work/out" --threads 2 \
    --no-index >/dev/null 2>"$work/log"
  awk '{printf "%s %.3f\n", $1, $2 + $3}' "$work/time"
}
pct() { echo "($1 / $2 - 1) * 100" | bc -l; }
ow=(); oc=(); nw=(); nc=(); ratio=()
for i in $(seq "$reps"); do
  case $(( i % 3 )) in
    0) f=$(one "$new" "$work/false.toml"); a=$(one "$old" "$work/true.toml"); b=$(one "$new" "$work/true.toml") ;;
    1) a=$(one "$old" "$work/true.toml"); b=$(one "$new" "$work/true.toml"); f=$(one "$new" "$work/false.toml") ;;
    2) b=$(one "$new" "$work/true.toml"); f=$(one "$new" "$work/false.toml"); a=$(one "$old" "$work/true.toml") ;;
  esac
  echo "  off ${f}   old ${a}   new ${b}   (wall s, cpu s)"
  ow+=("$(pct "${a%% *}" "${f%% *}")"); oc+=("$(pct "${a##* }" "${f##* }")")
  nw+=("$(pct "${b%% *}" "${f%% *}")"); nc+=("$(pct "${b##* }" "${f##* }")")
  ratio+=("$(echo "${b%% *} / ${a%% *}" | bc -l)")
done
printf '%s x %s, %s repetitions, medians of the paired ratios:\n' "$runs" "$preset" "$reps"
what="default output"
[[ $table == true ]] && what="default output + attempt table"
printf '  old: %s %+.2f %% wall, %+.2f %% CPU\n' "$what" "$(med "${ow[@]}")" "$(med "${oc[@]}")"
printf '  new: %s %+.2f %% wall, %+.2f %% CPU\n' "$what" "$(med "${nw[@]}")" "$(med "${nc[@]}")"
printf '  new / old (%s, wall): %.4f\n' "$what" "$(med "${ratio[@]}")"
