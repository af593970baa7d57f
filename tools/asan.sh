#!/usr/bin/env bash
# Builds the `asan` preset (RelWithDebInfo, -fsanitize=address,undefined, build/asan) and
# runs ctest under it.
#
#   tools/asan.sh                 the whole suite
#   tools/asan.sh --reduced       the reduced suite CI runs (docs/stability.md): all but
#                                 the Vulkan renders (each compiles the kernels on
#                                 lavapipe), the Vulkan fault tests that render, and the
#                                 slowest CPU renders
#   tools/asan.sh [ctest args]    e.g. -R 'Scene|Toml' or -E Vulkan
#
# Leaks are errors (detect_leaks=1), the first sanitizer report aborts the test
# (abort_on_error, halt_on_error) with a stack trace. new_delete_type_mismatch is off:
# Debian's OpenImageIO 2.4 trips it inside TextureSystem::destroy (docs/stability.md).
# Exit status: ctest's (0 all passed). BENDRAY_ASAN_JOBS (default 2) sets build and test
# parallelism.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
jobs="${BENDRAY_ASAN_JOBS:-2}"

args=()
if [[ "${1:-}" == "--reduced" ]]; then
  shift
  # The Vulkan renders of the scene library and validation scenes, the probe and
  # precision tests; the fault tests that compile the render kernel or loop over
  # processes (the cheap ones, context and buffer errors, stay); the CPU validation
  # renders, the 256x256 shadow render and the stability module's map-sized renders; the
  # widened probe (four renderers' kernels), the Slurm cluster and the install tree; the
  # viewer's window tests (an X server and a window a test; the Release suite runs them).
  args=(-E '^(Scenes/SceneLibraryVulkan|ValidationScenes|Probe\.|KernelProbe\.|GpuPrecision\.|NoNaN\.|KerrAxis\.|Slurm\.|Install\.|ViewerWindow\.)|^VulkanFaults\.(DeviceLost|Hung|RealTimeout|OutOfMemoryForThePixelBuffer)|SchwarzschildShadowRadius|WrongFatesOfLargeFixedSteps')
fi

if [[ ! -f build/asan/CMakeCache.txt ]]; then
  cmake --preset asan >/dev/null
fi
cmake --build build/asan -j "$jobs"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:new_delete_type_mismatch=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
ctest --test-dir build/asan --output-on-failure --parallel "$jobs" --timeout 1800 "${args[@]}" "$@"
