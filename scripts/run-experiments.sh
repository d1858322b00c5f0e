#!/usr/bin/env bash
# Runs the paper's five experiments (six presets) at full length, 5 seeds each
# (sweeps/paper/*.toml), into results/paper-<preset>/, and makes each one's report.
# These are the numbers of docs/EXPERIMENTS.md.
#
#   scripts/run-experiments.sh [--threads N] [PRESET ...]     e.g. scripts/run-experiments.sh se2 se4
set -euo pipefail
cd "$(dirname "$0")/.."
ILGM=${ILGM:-build/src/app/ilgm}
threads=()
if [[ ${1:-} == --threads ]]; then threads=(--threads "$2"); shift 2; fi
presets=("$@")
[[ ${#presets[@]} -eq 0 ]] && presets=(se1a se1b se2 se3a se3b se4)
for p in "${presets[@]}"; do
  sweep=sweeps/paper/$p.toml
  [[ -f $sweep ]] || { echo "run-experiments: no sweep $sweep" >&2; exit 2; }
  echo "== $p"
  start=$SECONDS
  "$ILGM" run "$sweep" --output "results/paper-$p" "${threads[@]}"
  echo "== $p: $((SECONDS - start)) s"
  if [[ -d analysis/ilgm_analysis ]]; then
    PYTHONPATH=analysis /usr/bin/python3 -m ilgm_analysis report "results/paper-$p"
  fi
done
