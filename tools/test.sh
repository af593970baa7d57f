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
# With lavapipe installed a Vulkan device must be found: otherwise the Vulkan tests would
# skip and the fast path would go untested while the suite passes.
if dpkg-query -W -f='${Status}' mesa-vulkan-drivers 2>/dev/null | grep -q "install ok installed" &&
  ! "build/$preset/bendray" info 2>&1 | grep -q "^Vulkan device"; then
  echo "tools/test.sh: mesa-vulkan-drivers (lavapipe) is installed but bendray info lists no" \
    "Vulkan device:" >&2
  "build/$preset/bendray" info >&2 || true
  exit 1
fi
ctest --test-dir "build/$preset" --output-on-failure --parallel "$(nproc)" "$@"
