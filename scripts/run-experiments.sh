#!/usr/bin/env bash
# Runs the paper's experiments at full length with 10 seeds each (sweeps/paper/*.toml): the five
# experiments (six presets) and the two empirical statements of the paper's Appendix 3
# (negReinforcement and costThreshold over their ranges, on SE1b), into results/paper-<name>/,
# then writes docs/EXPERIMENTS.md's claims table and per-experiment tables with
# scripts/experiments_report.py. About 4 minutes on 2 cores.
#
#   scripts/run-experiments.sh [--threads N] [NAME ...]    e.g. scripts/run-experiments.sh se2 se4
#   names: se1a se1b se2 se3a se3b se4 appendix_negreinforcement appendix_costthreshold
set -euo pipefail
cd "$(dirname "$0")/.."
ILGM=${ILGM:-build/src/app/ilgm}
threads=()
if [[ ${1:-} == --threads ]]; then threads=(--threads "$2"); shift 2; fi
names=("$@")
[[ ${#names[@]} -eq 0 ]] && names=(se1a se1b se2 se3a se3b se4 appendix_negreinforcement
                                   appendix_costthreshold)
for p in "${names[@]}"; do
  sweep=sweeps/paper/$p.toml
  [[ -f $sweep ]] || { echo "run-experiments: no sweep $sweep" >&2; exit 2; }
  out=results/paper-${p//_/-}
  echo "== $p -> $out"
  start=$SECONDS
  "$ILGM" run "$sweep" --output "$out" "${threads[@]}"
  echo "== $p: $((SECONDS - start)) s"
done
/usr/bin/python3 scripts/experiments_report.py results > results/experiments.md
echo "== the report: results/experiments.md (docs/EXPERIMENTS.md quotes it)"
