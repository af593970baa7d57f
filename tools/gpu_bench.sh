#!/usr/bin/env bash
# GPU benchmark of the Vulkan renderer (docs/benchmarks.md), run where the GPU is:
#   tools/gpu_bench.sh "BENDRAY_COMMAND" OUTDIR [RUNS]
# e.g. on the GPU machine: tools/gpu_bench.sh "bash .gpu/gpu-run.sh bendray" "$OUT" 5
# For every scene and mode: one warm-up and RUNS timed 1920x1080 frames (GPU time from
# timestamp queries, median), then a 320x180 EXR for the error against the CPU
# reference (bendray compare, run where the CPU reference is).
set -euo pipefail
bendray=$1
out=$2
runs=${3:-5}
scenes=(bench/schwarzschild_sky bench/kerr_disk bench/dragon_gpu paper/fig5_three_holes paper/fig5_three_holes_gr)
printf '| scene | mode | GPU ms (median of %d) | min | max |\n|---|---|---|---|---|\n' "$runs"
for s in "${scenes[@]}"; do
  for mode in adaptive uniform; do
    times=()
    for k in $(seq 0 "$runs"); do
      line=$($bendray render "scenes/$s.toml" --backend vulkan --width "${BENCH_WIDTH:-1920}" --height "${BENCH_HEIGHT:-1080}" \
        --set vulkan.mode=$mode -o /tmp/gpu_bench.png --stats --quiet 2>&1 | grep -o 'GPU [0-9.]* ms' | head -1)
      [ "$k" -gt 0 ] && times+=("$(echo "$line" | awk '{print $2}')")
    done
    sorted=$(printf '%s\n' "${times[@]}" | sort -g)
    med=$(echo "$sorted" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    printf '| %s | %s | %s | %s | %s |\n' "$s" "$mode" "$med" "$(echo "$sorted" | head -1)" "$(echo "$sorted" | tail -1)"
    name=$(basename "$s")_$mode
    [ "$mode" = uniform ] && [ "$s" != bench/kerr_disk ] && continue
    $bendray render "scenes/$s.toml" --backend vulkan --width "${CMP_WIDTH:-320}" --height "${CMP_HEIGHT:-180}" --set vulkan.mode=$mode \
      -o "$out/$name.exr" --quiet >/dev/null
  done
done
