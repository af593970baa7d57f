#!/usr/bin/env bash
# Builds the `asan` preset (RelWithDebInfo, -fsanitize=address,undefined, build/asan) and
# runs ctest under it.
#
#   tools/asan.sh                 the whole suite
#   tools/asan.sh --reduced       the reduced suite CI can afford (see docs/stability.md):
#                                 everything but the Vulkan device tests and the slow
#                                 image-size renders
#   tools/asan.sh [ctest args]    e.g. -R 'Scene|Toml' or -E Vulkan
#
# Leaks are errors (detect_leaks=1), the first sanitizer report aborts the test
# (abort_on_error, halt_on_error) with a stack trace. Exit status: ctest's (0 all passed).
# BENDRAY_ASAN_JOBS (default 2) sets build and test parallelism.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
jobs="${BENDRAY_ASAN_JOBS:-2}"

args=()
if [[ "${1:-}" == "--reduced" ]]; then
  shift
  # Vulkan (lavapipe, slow under ASan and outside our code), the 256x256 shadow render,
  # the example-scene sweeps and the stability module's maps-sized renders.
  args=(-E '^(Vulkan|Gpu|Influence|Probe)|SchwarzschildShadowRadius|Sweep\.|NoNaN\.|WrongFatesOfLargeFixedSteps')
fi

if [[ ! -f build/asan/CMakeCache.txt ]]; then
  cmake --preset asan >/dev/null
fi
cmake --build build/asan -j "$jobs"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
ctest --test-dir build/asan --output-on-failure --parallel "$jobs" --timeout 1800 "${args[@]}" "$@"
