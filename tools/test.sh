#!/usr/bin/env bash
# Installs what is missing, builds (Release), and runs the whole ctest suite.
# Usage: tools/test.sh [ctest arguments...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash tools/setup.sh
preset="${BENDRAY_PRESET:-release}"
if [ ! -f "build/$preset/CMakeCache.txt" ]; then
  cmake --preset "$preset" >/dev/null
fi
cmake --build "build/$preset" --parallel "$(nproc)"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
ctest --test-dir "build/$preset" --output-on-failure --parallel "$(nproc)" "$@"
