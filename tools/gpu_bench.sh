#!/usr/bin/env bash
# GPU benchmark of the Vulkan renderer (docs/benchmarks.md), run where the GPU is:
#   tools/gpu_bench.sh "BENDRAY_COMMAND" OUTDIR [FRAMES]
# e.g. on the GPU machine: tools/gpu_bench.sh "bash .gpu/gpu-run.sh bendray" "$OUT" 5
# For every scene and mode: one process renders FRAMES 1920x1080 frames of the uploaded
# scene (`--frames`; GPU time from timestamp queries, the median frame reported with min
# and max), then a 320x180 EXR for the error against the CPU reference (bendray compare,
# run where the CPU reference is). BENCH_SETS adds `--set` overrides to every render;
# BENCH_SCENES replaces the scene list; BENCH_MODES the modes (default "adaptive uniform");
# CMP=0 skips the 320x180 EXRs.
set -euo pipefail
bendray=$1
out=$2
frames=${3:-5}
read -r -a scenes <<< "${BENCH_SCENES:-bench/schwarzschild_sky bench/kerr_disk bench/dragon_gpu paper/fig5_three_holes paper/fig5_three_holes_gr}"
read -r -a modes <<< "${BENCH_MODES:-adaptive uniform}"
sets=()
for s in ${BENCH_SETS:-}; do sets+=(--set "$s"); done
mkdir -p "$out"
printf '| scene | mode | GPU ms (median of %d) | min | max | steps | step lanes busy | dispatches | read back ms |\n|---|---|---|---|---|---|---|---|---|\n' "$frames"
for s in "${scenes[@]}"; do
  for mode in "${modes[@]}"; do
    log=$($bendray render "scenes/$s.toml" --backend vulkan --width "${BENCH_WIDTH:-1920}" --height "${BENCH_HEIGHT:-1080}" \
      --set vulkan.mode="$mode" "${sets[@]}" --frames "$frames" -o /tmp/gpu_bench.png --stats --quiet 2>&1) || {
      printf '| %s | %s | failed: %s | | | | | | |\n' "$s" "$mode" "$(echo "$log" | tail -n 1)"; continue; }
    med=$(echo "$log" | sed -n 's/.*GPU median \([0-9.]*\) ms.*/\1/p')
    min=$(echo "$log" | sed -n 's/.*min \([0-9.]*\) ms.*/\1/p')
    max=$(echo "$log" | sed -n 's/.*max \([0-9.]*\) ms.*/\1/p')
    steps=$(echo "$log" | sed -n 's/.* \([0-9]*\) steps (\([0-9]*\) rejected).*/\1 (\2 rejected)/p' | head -1)
    disp=$(echo "$log" | sed -n 's/.* in \([0-9]*\) dispatches.*/\1/p' | head -1)
    lanes=$(echo "$log" | sed -n 's/.*step lanes \([0-9]*%\) busy.*/\1/p' | head -1)
    rb=$(echo "$log" | sed -n 's/.*read back in \([0-9.]*\) ms.*/\1/p' | head -1)
    printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n' "$s" "$mode" "$med" "$min" "$max" "$steps" "$lanes" "$disp" "$rb"
    [ "${CMP:-1}" = 0 ] && continue
    [ "$mode" = uniform ] && [ "$s" != bench/kerr_disk ] && continue
    $bendray render "scenes/$s.toml" --backend vulkan --width "${CMP_WIDTH:-320}" --height "${CMP_HEIGHT:-180}" \
      --set vulkan.mode="$mode" "${sets[@]}" -o "$out/$(basename "$s")_$mode.exr" --quiet >/dev/null
  done
done
