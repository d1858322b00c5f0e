#!/usr/bin/env bash
# Quick start: installs what is missing, builds Release, runs the embedded default sweep
# (sweeps/default.toml) and prints where the results are.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)"
if ./build/src/app/ilgm --help 2>/dev/null | grep -q '^  run '; then
  ./build/src/app/ilgm run sweeps/default.toml
else
  echo "quickstart: the sweep engine is not built yet; showing the configuration keys instead"
  ./build/src/app/ilgm presets | head -40
fi
