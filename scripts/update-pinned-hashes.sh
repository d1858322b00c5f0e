#!/usr/bin/env bash
# Regenerates the pinned content hashes that tests/app/pinned_hashes_test.cpp compares against:
# for every sweep tests/app/pinned/NAME.toml, runs it with the built program and writes
# tests/app/pinned/NAME.txt, one `ilgm hash` line per dataset and attribute set of each run file,
# with the file name replaced by the run key.
#
# Run it only after a deliberate change of what a run computes or stores (the model, a default,
# the run identity, the file layout), and commit the new files with that change: the diff of
# the .txt files then shows which tables the change touched. Any other change of these hashes
# is a bug the test has caught.
#
#   scripts/update-pinned-hashes.sh [BUILD_DIR]     (default build/)
set -euo pipefail
export LC_ALL=C  # runs/*/*.h5 in byte order (key order), the order the test reads them in
cd "$(dirname "$0")/.."
build=${1:-build}
ilgm="$build/src/app/ilgm"
[[ -x $ilgm ]] || { echo "no program at $ilgm: build it first (ninja -C $build ilgm)" >&2; exit 2; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

for sweep in tests/app/pinned/*.toml; do
  name=$(basename "$sweep" .toml)
  out="$scratch/$name"
  "$ilgm" run "$sweep" --output "$out" --threads 2 --no-index >"$scratch/$name.log" 2>&1 ||
    { cat "$scratch/$name.log" >&2; exit 1; }
  {
    echo "# Content hashes of the runs of tests/app/pinned/$name.toml (ilgm hash, the file name"
    echo "# replaced by the run key). Regenerate with scripts/update-pinned-hashes.sh, only"
    echo "# after a deliberate change of what a run computes or stores."
    for file in "$out"/runs/*/*.h5; do
      key=$(basename "$file" .h5)
      "$ilgm" hash "$file" | sed "s|  .*:|  $key:|"
    done
  } >"tests/app/pinned/$name.txt"
  echo "wrote tests/app/pinned/$name.txt ($(grep -vc '^#' "tests/app/pinned/$name.txt") hashes)"
done
