#!/usr/bin/env bash
# Configures and builds the libFuzzer targets with clang (tests/fuzz/clang) into BUILD_DIR.
#
#   tests/fuzz/build.sh BUILD_DIR
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build_dir="${1:?build.sh: BUILD_DIR}"
compiler="$(command -v clang++-14 || true)"
if [[ -z "$compiler" ]]; then
  echo "fuzz/build.sh: error: clang++-14 not found (scripts/packages.txt lists clang-14 and libclang-rt-14-dev)" >&2
  exit 1
fi
launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # Relative paths: a fresh clone elsewhere (CI) hits the same cache entries.
  export CCACHE_BASEDIR="$(cd "$here/../.." && pwd)" CCACHE_NOHASHDIR=1
fi
cmake -S "$here/clang" -B "$build_dir" -G Ninja -DCMAKE_CXX_COMPILER="$compiler" "${launcher[@]}" >/dev/null
cmake --build "$build_dir" -j2
