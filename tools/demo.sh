#!/usr/bin/env bash
# Installs what is missing, builds Release, renders the default scene and prints the
# path of the image.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash tools/setup.sh
if [ ! -f build/release/CMakeCache.txt ]; then
  cmake --preset release >/dev/null
fi
cmake --build build/release --parallel "$(nproc)" --target bendray >/dev/null
mkdir -p out
scene="${1:-scenes/demo.toml}"
out="out/$(basename "${scene%.toml}").png"
build/release/bendray render "$scene" -o "$out" ${BENDRAY_DEMO_ARGS:-}
echo "$root/$out"
