#!/usr/bin/env bash
# Installs every Debian package ilgm needs to build, test and analyse results, and the npm
# libraries of the interactive report (analysis/web, `npm ci`).
# Idempotent: when everything is present it only checks (no apt-get update) and exits quickly.
# Usage (as root): scripts/install-deps.sh [--with-slurm]
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git time bc
  libeigen3-dev libfcl-dev libccd-dev libhdf5-dev hdf5-tools
  libtomlplusplus-dev nlohmann-json3-dev
  libcli11-dev libssl-dev libboost-math-dev   # command lines, SHA-256 (libcrypto), Student t
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  clang libomp-dev libclang-rt-14-dev   # ThreadSanitizer build: clang with libomp and Archer
  python3 python3-numpy python3-h5py python3-xarray python3-h5netcdf python3-pandas python3-matplotlib python3-scipy
  python3-pytest python3-nbconvert python3-nbformat python3-ipykernel jupyter-notebook
  jupyter-nbconvert   # the `jupyter nbconvert` command (python3-nbconvert has only the module)
  python3-venv python3-pip python3-setuptools python3-wheel   # pip install -e analysis, offline
)
if [[ "${1:-}" == "--with-slurm" ]]; then
  packages+=(slurm-wlm munge)
fi
# The interactive report: Chromium for its browser test (analysis/tests/test_interactive.py);
# Node.js and npm to install its libraries (analysis/web). Debian's node and npm, unless a node
# with npm is there already: NodeSource's nodejs ships npm and conflicts with Debian's npm.
packages+=(chromium)
if ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  if [[ $(id -u) -ne 0 ]]; then
    echo "install-deps: missing packages: ${missing[*]}" >&2
    echo "install-deps: run this script as root (or: sudo $0 $*)" >&2
    exit 1
  fi
  echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "install-deps: done"
fi

# The npm libraries pinned by analysis/web/package-lock.json (plotly.js, three.js, esbuild,
# playwright-core), and the page bundle built from them. A copy of the lock file in
# node_modules/ records what was installed, so an unchanged lock costs no npm run.
web="$(cd "$(dirname "$0")/.." && pwd)/analysis/web"
stamp="$web/node_modules/.ilgm-installed-lock.json"
if cmp -s "$web/package-lock.json" "$stamp"; then
  echo "install-deps: npm libraries of analysis/web present"
else
  echo "install-deps: npm ci in analysis/web"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error && npm run --silent build)
  cp "$web/package-lock.json" "$stamp"
fi
