#!/usr/bin/env bash
# The gallery's Vulkan images, rendered where the GPU is (docs/gallery.md):
#   tools/gpu_gallery.sh "BENDRAY_COMMAND" OUTDIR [WIDTH HEIGHT]
# e.g. on the GPU machine: tools/gpu_gallery.sh "bash .gpu/gpu-run.sh bendray" "$OUT/gallery"
# Writes OUTDIR/NAME.vulkan.exr for every scene under scenes/ (not scenes/sweeps/) and
# OUTDIR/info.txt (`bendray info`); then, where the CPU reference is:
#   VULKAN_EXR_DIR=OUTDIR tools/render_gallery.sh [WIDTH HEIGHT]
set -uo pipefail
cd "$(dirname "$0")/.."
bendray=$1
out=$2
width=${3:-320}
height=${4:-180}
mkdir -p "$out"
$bendray info > "$out/info.txt" 2>&1
while read -r scene; do
  rel=${scene#scenes/}
  name=$(echo "${rel%.toml}" | tr '/' '_')
  if ! timeout 120 $bendray render "$scene" --backend vulkan --width "$width" --height "$height" --quiet \
       -o "$out/$name.vulkan.exr" >/dev/null 2>"$out/$name.log" </dev/null; then
    echo "$rel: failed: $(tail -n 1 "$out/$name.log")"
  fi
done < <(find scenes -name '*.toml' -not -path 'scenes/sweeps/*' | sort)
ls "$out"/*.vulkan.exr 2>/dev/null | wc -l
