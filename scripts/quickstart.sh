#!/usr/bin/env bash
# Quick start: installs what is missing, builds Release, runs the embedded default sweep
# (sweeps/default.toml: SE1a, Randomness 0.85 vs 1.0, 4 seeds each), prints where the results
# are with a short table of the summary, and writes the HTML report with figures.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)"
./build/src/app/ilgm run sweeps/default.toml --output results/default
PYTHONPATH=analysis /usr/bin/python3 -m ilgm_analysis report results/default
