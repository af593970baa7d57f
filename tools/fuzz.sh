#!/usr/bin/env bash
# Fuzzes the scene loader (bendray::parseScene) with libFuzzer + ASan + UBSan.
#
#   tools/fuzz.sh [SECONDS]      build build/fuzz/fuzz_scene_loader and run it for SECONDS
#                                (default 60) on tests/fuzz/corpus/
#   tools/fuzz.sh --build-only   only build
#   FUZZ_JOBS=2 tools/fuzz.sh 600   run two fuzzing processes (never more than the cores)
#
# New inputs are written to build/fuzz/corpus (the committed corpus is only read);
# crashes, leaks and timeouts to build/fuzz/artifacts/. Exit status: 0 when the run found
# nothing, 1 when libFuzzer reported a finding (the input is in build/fuzz/artifacts/),
# 2 on bad arguments. Needs clang and its runtime (Debian: apt-get install clang
# libclang-rt-14-dev). The TOML parser (toml++) is compiled header-only into the target
# so its code is instrumented for coverage too.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

seconds=60
build_only=0
case "${1:-}" in
  "") ;;
  --build-only) build_only=1 ;;
  *[!0-9]*) echo "usage: tools/fuzz.sh [SECONDS | --build-only]" >&2; exit 2 ;;
  *) seconds="$1" ;;
esac

CXX="${CXX_FUZZ:-clang++}"
if ! command -v "$CXX" >/dev/null; then
  echo "fuzz.sh: $CXX not found (apt-get install clang libclang-rt-14-dev)" >&2
  exit 2
fi

# toml++'s internal assertions are compiled out of the library bendray links (Debian builds
# it with NDEBUG); one of them (parser.inl parse_key, on a table header "[" followed by a
# newline) fails on input the release library rejects with a proper syntax error, which
# would stop every run at once. FUZZ_TOML_ASSERTS=1 keeps them.
#
# toml++ 3.3.0 (Debian 12) also reaches __builtin_unreachable in
# is_non_ascii_horizontal_whitespace for code points U+00A1..U+0499 where it tests for
# whitespace (between tokens, in quoted keys, after a line-ending backslash), e.g.
# `position = [\xcf\x9a 0, 0, -30]` (upstream marzer/tomlplusplus#190, #295). That is
# undefined behaviour inside the library; UBSan's check for it would stop every run on
# the first non-ASCII byte the mutator inserts, so it is off unless FUZZ_STRICT=1.
toml_assert=()
if [[ "${FUZZ_TOML_ASSERTS:-0}" != 1 ]]; then
  toml_assert=("-DTOML_ASSERT(expr)=static_assert(true)")
fi
if [[ "${FUZZ_STRICT:-0}" != 1 ]]; then
  toml_assert+=(-fno-sanitize=unreachable)
fi

out=build/fuzz
mkdir -p "$out/obj" "$out/corpus" "$out/artifacts"
flags=(-std=c++20 -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined
       -fno-sanitize-recover=undefined
       -Isrc -Ikernels -DBENDRAY_VERSION=\"fuzz\" -DGLM_FORCE_XYZW_ONLY -DGLM_ENABLE_EXPERIMENTAL
       -DTOML_HEADER_ONLY=1 -DTOML_SHARED_LIB=0 "${toml_assert[@]}")
sources=(tests/fuzz/fuzz_scene_loader.cpp src/scene/*.cpp src/loader/*.cpp src/core/error.cpp)

# Rebuild an object only when its source (or any header under src/) is newer.
objects=()
newest_header=$(find src -name '*.h' -printf '%T@\n' | sort -n | tail -1)
# A changed FUZZ_TOML_ASSERTS means new flags: rebuild everything.
stamp="$out/obj/flags"
if [[ "$(cat "$stamp" 2>/dev/null)" != "${flags[*]}" ]]; then rm -f "$out"/obj/*.o; fi
echo "${flags[*]}" > "$stamp"
for s in "${sources[@]}"; do
  o="$out/obj/$(echo "$s" | tr '/' '_').o"
  objects+=("$o")
  if [[ ! -f "$o" || "$s" -nt "$o" ]] ||
     awk -v h="$newest_header" -v o="$(stat -c %Y "$o")" 'BEGIN { exit !(h > o) }'; then
    echo "fuzz.sh: compiling $s"
    "$CXX" "${flags[@]}" -c "$s" -o "$o" &
    # at most two compilers at once (shared machines)
    while (( $(jobs -rp | wc -l) >= 2 )); do wait -n; done
  fi
done
wait
"$CXX" "${flags[@]}" "${objects[@]}" -o "$out/fuzz_scene_loader" -lassimp -lfmt
echo "fuzz.sh: built $out/fuzz_scene_loader"
(( build_only )) && exit 0

jobs_n="${FUZZ_JOBS:-1}"
args=(-max_len=4096 -timeout=10 -rss_limit_mb=2048 -max_total_time="$seconds"
      -artifact_prefix="$out/artifacts/" -print_final_stats=1
      -dict=tests/fuzz/scene.dict)
if (( jobs_n > 1 )); then
  args+=(-fork="$jobs_n" -ignore_crashes=0)
fi
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Paths in scenes are relative to "fuzz.toml", i.e. to the repository root.
if "$out/fuzz_scene_loader" "${args[@]}" "$out/corpus" tests/fuzz/corpus; then
  echo "fuzz.sh: no findings in ${seconds}s"
else
  echo "fuzz.sh: finding(s) in $out/artifacts/" >&2
  exit 1
fi
