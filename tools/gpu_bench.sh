#!/usr/bin/env bash
# The Vulkan renderer's benchmark at HEAD (docs/vulkan.md, docs/benchmarks.md): runs the
# Vulkan test suite (test_vulkan) on the device while the host's cores render each
# benchmark scene at the timed size on the CPU (the references), then renders each scene
# on the device (adaptive with rays that resume, adaptive as one invocation per ray, and
# uniform), compares each device image with the reference, and prints one table: frame time without and with the read-back, the
# megakernel's time, the uniform march's time over the adaptive one, and the error
# (pixels of another fate, escape and hit p99 in pixels) at the timed size.
#
# Usage: tools/gpu_bench.sh [--bundle DIR] [--size WxH] [--frames N] [--out DIR]
#                           [--references DIR] [--no-tests] [--scenes "NAME..."]
#                           [--set KEY=VALUE]...
#   --bundle DIR      run every program through DIR/gpu-run.sh: a bundle of
#                     build/release/bendray, build/release/test_vulkan and
#                     build/release/bendray_image_io.so with their shared libraries and the
#                     Vulkan loader, for a machine without them; without it the programs of
#                     build/release run directly
#   --size WxH        the timed and compared size (default 1920x1080)
#   --frames N        frames per device render; the median is reported (default 5)
#   --out DIR         images, logs and table.md go there (default $OUT/gpu_bench if $OUT
#                     is set, else out/gpu_bench)
#   --references DIR  CPU references rendered before (NAME.exr at the same size) are
#                     taken from DIR instead of rendered here
#   --no-tests        leave out test_vulkan
#   --scenes "..."    a subset of the scene names below
#   --set KEY=VALUE   a scene override for every render, the reference's too (repeatable:
#                     spacetime.model=flat for straight rays, integrator.method=rk4, ...)
# A scene whose mesh or sky is missing (assets/ is not in the repository) is listed as
# skipped. Where assets/ is missing and the bundle has one (DIR/assets), it is used.
# Exit status: 0 when the tests passed and every scene rendered; 1 otherwise (the table is
# printed either way); 2 on bad arguments.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

bundle="" size="1920x1080" frames=5 out="" references="" tests=1 only=""
sets=()
usage() { sed -n '2,29p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --bundle) bundle="${2:?}"; shift 2 ;;
    --size) size="${2:?}"; shift 2 ;;
    --frames) frames="${2:?}"; shift 2 ;;
    --out) out="${2:?}"; shift 2 ;;
    --references) references="${2:?}"; shift 2 ;;
    --no-tests) tests=0; shift ;;
    --scenes) only="${2:?}"; shift 2 ;;
    --set) sets+=(--set "${2:?}"); shift 2 ;;
    -h|--help) usage ;;
    *) echo "gpu_bench.sh: unknown argument '$1'" >&2; usage ;;
  esac
done
if ! [[ "$size" =~ ^([1-9][0-9]*)x([1-9][0-9]*)$ ]]; then
  echo "gpu_bench.sh: --size '$size' is not WIDTHxHEIGHT" >&2; exit 2
fi
width="${BASH_REMATCH[1]}" height="${BASH_REMATCH[2]}"
if ! [[ "$frames" =~ ^[1-9][0-9]*$ ]]; then
  echo "gpu_bench.sh: --frames '$frames' is not a positive whole number" >&2; exit 2
fi
[ -n "$out" ] || out="${OUT:+$OUT/gpu_bench}"
[ -n "$out" ] || out="out/gpu_bench"
mkdir -p "$out/logs" "$out/images"
out="$(cd "$out" && pwd)"

# name|scene file|uniform march too (no: its fixed steps from 1000 M spend the step budget)|
# what it stands for
scenes=(
  "schwarzschild_sky|scenes/bench/schwarzschild_sky.toml|yes|Schwarzschild + HDR sky"
  "kerr_disk|scenes/bench/kerr_disk.toml|yes|Kerr + thin disk"
  "dragon_gpu|scenes/bench/dragon_gpu.toml|yes|Kerr + the dragon mesh"
  "three_holes_newtonian|scenes/paper/fig5_three_holes.toml|yes|three holes, newtonian"
  "three_holes_gr|scenes/paper/fig5_three_holes_gr.toml|yes|three holes, GR"
  "kerr_near_extremal|scenes/bench/kerr_near_extremal.toml|no|Kerr a = 0.998 edge-on, 1 degree"
)

if [ -n "$bundle" ]; then
  [ -f "$bundle/gpu-run.sh" ] || { echo "gpu_bench.sh: no $bundle/gpu-run.sh" >&2; exit 2; }
  bundle="$(cd "$bundle" && pwd)"
  if [ ! -e assets ] && [ -d "$bundle/assets" ]; then ln -s "$bundle/assets" assets; fi
  # bendray as one executable path, for the tests that run it (BENDRAY_BINARY).
  printf '#!/bin/sh\nexec bash "%s/gpu-run.sh" bendray "$@"\n' "$bundle" > "$out/bendray"
  chmod +x "$out/bendray"
  bendray() { bash "$bundle/gpu-run.sh" bendray "$@"; }
  test_vulkan() { bash "$bundle/gpu-run.sh" test_vulkan "$@"; }
  binary="$out/bendray"
else
  for exe in bendray test_vulkan; do
    [ -x "build/release/$exe" ] || { echo "gpu_bench.sh: build/release/$exe is not built" >&2; exit 2; }
  done
  bendray() { "$root/build/release/bendray" "$@"; }
  test_vulkan() { "$root/build/release/test_vulkan" "$@"; }
  binary="$root/build/release/bendray"
fi
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
status=0

bendray info > "$out/logs/info.txt" 2>&1
device="$(grep -m1 '^Vulkan device' "$out/logs/info.txt" | sed 's/^Vulkan device [0-9]*: //')"
if [ -z "$device" ]; then
  echo "gpu_bench.sh: bendray info lists no Vulkan device:" >&2
  cat "$out/logs/info.txt" >&2
  exit 1
fi
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
[ -z "$(git status --porcelain --untracked-files=no 2>/dev/null)" ] || commit="$commit+"

# Files a scene reads (path = "..."), relative to it: the first missing one, if any.
missing_asset() {
  local scene="$1" dir p
  dir="$(dirname "$scene")"
  while read -r p; do
    [ -e "$dir/$p" ] || { echo "$p"; return; }
  done < <(sed -n 's/^[[:space:]]*path[[:space:]]*=[[:space:]]*"\([^"]*\)".*/\1/p' "$scene")
}

# The CPU references of the scenes to time, rendered on the host's cores while test_vulkan
# runs on the device (the tests' results do not depend on time, the frames timed after
# are rendered on a quiet machine): reference NAME is images/NAME.cpu.exr, its exit status
# in logs/NAME.cpu.status.
render_references() {
  local entry name scene
  renice -n 10 -p "$BASHPID" > /dev/null 2>&1  # before any render starts: they inherit it
  for entry in "${scenes[@]}"; do
    IFS='|' read -r name scene _ _ <<< "$entry"
    if [ -n "$only" ] && [[ " $only " != *" $name "* ]]; then continue; fi
    [ -z "$(missing_asset "$scene")" ] || continue
    if [ -n "$references" ] && [ -f "$references/$name.exr" ]; then continue; fi
    bendray render "$scene" --backend cpu --width "$width" --height "$height" --quiet \
      "${sets[@]}" -o "$out/images/$name.cpu.exr" > "$out/logs/$name.cpu.txt" 2>&1
    echo $? > "$out/logs/$name.cpu.status"
  done
}
rm -f "$out"/logs/*.cpu.status
echo "CPU references at ${width}x${height} in the background ..." >&2
render_references & references_pid=$!
# Interrupted or timed out: the references' renders end with the script.
trap 'kill "$references_pid" 2> /dev/null; pkill -P "$references_pid" 2> /dev/null' EXIT

tests_line="left out (--no-tests)"
if [ "$tests" = 1 ]; then
  echo "test_vulkan on $device, beside them ..." >&2
  if BENDRAY_SOURCE_DIR="$root" BENDRAY_BINARY="$binary" test_vulkan --gtest_brief=1 \
      > "$out/logs/test_vulkan.txt" 2>&1; then
    tests_line="passed"
  else
    status=1
    tests_line="FAILED"
  fi
  summary="$(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$out/logs/test_vulkan.txt" | tr '\n' ' ')"
  tests_line="$tests_line: ${summary:-no summary (see logs/test_vulkan.txt)}"
fi
wait "$references_pid"

# From `bendray render --stats` on stderr: the median frame's GPU ms and the read-back ms.
gpu_ms() {
  local log="$1" ms
  ms="$(sed -n 's/.* frames: GPU median \([0-9.]*\) ms.*/\1/p' "$log" | tail -1)"
  [ -n "$ms" ] || ms="$(sed -n 's/.*, GPU \([0-9.]*\) ms in .*/\1/p' "$log" | tail -1)"
  echo "${ms:-nan}"
}
readback_ms() { sed -n 's/^pixels read back in \([0-9.]*\) ms.*/\1/p' "$1" | tail -1; }

# From `bendray compare`: pixels of another fate, escape p99 and hit p99 (px).
compare_fields() {
  awk '
    /^fates: / { fates = $2 }
    /^escape direction error over/ { section = "escape" }
    /^hit point error over/ { section = "hit" }
    /^  mean .* p99 / {
      for (i = 1; i <= NF; ++i) if ($i == "p99") value = $(i + 1)
      if (section == "escape") escape = value
      if (section == "hit") hit = value
      section = ""
    }
    END { printf "%s %s %s\n", fates == "" ? "?" : fates, escape == "" ? "-" : escape, hit == "" ? "-" : hit }'
}

render_vulkan() {  # name, scene, tag, then extra arguments; prints the log's path
  local name="$1" scene="$2" tag="$3"
  shift 3
  local log="$out/logs/$name.$tag.txt"
  if ! bendray render "$scene" --backend vulkan --width "$width" --height "$height" \
      --frames "$frames" --stats --quiet "${sets[@]}" "$@" -o "$out/images/$name.$tag.exr" > "$log" 2>&1; then
    echo "FAILED" >> "$log"
    return 1
  fi
}

rows=()
for entry in "${scenes[@]}"; do
  IFS='|' read -r name scene with_uniform what <<< "$entry"
  if [ -n "$only" ] && [[ " $only " != *" $name "* ]]; then continue; fi
  missing="$(missing_asset "$scene")"
  if [ -n "$missing" ]; then
    rows+=("| $name | skipped: missing $missing |||||||||")
    continue
  fi
  reference="$out/images/$name.cpu.exr"
  if [ -n "$references" ] && [ -f "$references/$name.exr" ]; then
    cp "$references/$name.exr" "$reference"
  elif [ "$(cat "$out/logs/$name.cpu.status" 2>/dev/null)" != 0 ]; then
    rows+=("| $name | the CPU reference failed (logs/$name.cpu.txt) |||||||||")
    status=1
    continue
  fi
  echo "$name: Vulkan, $frames frames each: resumable, megakernel, uniform ..." >&2
  failed=""
  render_vulkan "$name" "$scene" adaptive || failed="adaptive"
  BENDRAY_VK_PASSES=0 render_vulkan "$name" "$scene" megakernel || failed="$failed megakernel"
  if [ "$with_uniform" = yes ]; then
    render_vulkan "$name" "$scene" uniform --set vulkan.mode=uniform || failed="$failed uniform"
  fi
  if [ -n "$failed" ]; then
    rows+=("| $name | failed:$failed (logs/$name.*.txt) |||||||||")
    status=1
    continue
  fi
  adaptive="$(gpu_ms "$out/logs/$name.adaptive.txt")"
  readback="$(readback_ms "$out/logs/$name.adaptive.txt")"
  mega="$(gpu_ms "$out/logs/$name.megakernel.txt")"
  read -r fates escape hit < <(bendray compare "$reference" "$out/images/$name.adaptive.exr" \
    2> /dev/null | tee "$out/logs/$name.compare.txt" | compare_fields)
  uniform="-" ratio="-" ufates="-" uescape="-"
  if [ "$with_uniform" = yes ]; then
    uniform="$(gpu_ms "$out/logs/$name.uniform.txt")"
    read -r ufates uescape _ < <(bendray compare "$reference" "$out/images/$name.uniform.exr" \
      2> /dev/null | tee "$out/logs/$name.compare_uniform.txt" | compare_fields)
    ratio="$(awk -v u="$uniform" -v a="$adaptive" 'BEGIN { if (a > 0) printf "%.1fx", u / a; else print "-" }')"
  fi
  with="$(awk -v a="$adaptive" -v r="${readback:-0}" 'BEGIN { printf "%.3f", a + r }')"
  cut="$(grep -c 'were cut short' "$out/logs/$name.adaptive.txt")"
  note="$what"
  [ "$cut" = 0 ] || note="$note; PIXELS CUT SHORT (logs/$name.adaptive.txt)"
  grep -q 'were cut short' "$out/logs/$name.megakernel.txt" &&
    note="$note; the megakernel's pixels were cut short by the device"
  rows+=("| $name | $adaptive | $with | $mega | $uniform | $ratio | $fates | $escape | $hit | $ufates / $uescape | $note |")
done

{
  echo "bendray $commit on $device, ${width}x${height}, median of $frames frames; test_vulkan $tests_line"
  echo
  echo "| scene | GPU ms | with read-back ms | megakernel ms | uniform ms | uniform / adaptive | fate px off | escape p99 px | hit p99 px | uniform: fate px off / escape p99 px | |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
} | tee "$out/table.md"
for row in "${rows[@]}"; do
  [[ "$row" == *"failed"* ]] && status=1
done
exit "$status"
