#!/usr/bin/env bash
# Runs the diagnosis sweeps of docs/EXPERIMENTS.md (sweeps/diagnosis/*.toml) into
# results/diagnosis-<name>/: the palm rules on every preset, SE3's learning mechanisms and length,
# SE2's palm variants, SE4's object distance, via_inside and initial_weights. About 13 minutes on 2 cores.
#
#   scripts/run-diagnosis.sh [--threads N] [NAME ...]    e.g. scripts/run-diagnosis.sh se3_length
set -euo pipefail
cd "$(dirname "$0")/.."
ILGM=${ILGM:-build/src/app/ilgm}
threads=()
if [[ ${1:-} == --threads ]]; then threads=(--threads "$2"); shift 2; fi
names=("$@")
if [[ ${#names[@]} -eq 0 ]]; then
  for f in sweeps/diagnosis/*.toml; do names+=("$(basename "$f" .toml)"); done
fi
for n in "${names[@]}"; do
  sweep=sweeps/diagnosis/$n.toml
  [[ -f $sweep ]] || { echo "run-diagnosis: no sweep $sweep" >&2; exit 2; }
  out=results/diagnosis-${n//_/-}
  echo "== $n -> $out"
  start=$SECONDS
  "$ILGM" run "$sweep" --output "$out" "${threads[@]}"
  echo "== $n: $((SECONDS - start)) s"
done
