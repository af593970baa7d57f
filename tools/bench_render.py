#!/usr/bin/python3
"""Whole-render benchmarks of the CPU reference renderer (docs/benchmarks.md).

Renders each case N times (default 5), reads the render time, integration steps and
segment queries from the EXR metadata (bendray:seconds, excluding scene loading and BVH
builds), and prints a Markdown table of medians with the machine and the date.

Usage: tools/bench_render.py [--runs N] [--bendray PATH] [--case NAME ...]
"""
import argparse
import datetime
import os
import platform
import statistics
import subprocess
import sys
import tempfile

import OpenImageIO as oiio

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name: (scene, overrides)
CASES = {
    "kerr_disk_512": ("scenes/bench/kerr_disk.toml", []),
    "kerr_disk_512_tol1e-6": ("scenes/bench/kerr_disk.toml", ["integrator.tolerance=1e-6"]),
    "dragon_kerr_640x360": ("scenes/meshes/dragon_kerr.toml", []),
    "dragon_flat_640x360": ("scenes/meshes/dragon_kerr.toml", ["spacetime.model=flat"]),
    "demo_480x270": ("scenes/demo.toml", []),
}


def render(bendray, scene, overrides, out):
    cmd = [bendray, "render", os.path.join(ROOT, scene), "-o", out, "--quiet"]
    for o in overrides:
        cmd += ["--set", o]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    spec = oiio.ImageInput.open(out).spec()
    meta = {a.name: a.value for a in spec.extra_attribs if a.name.startswith("bendray:")}
    return (float(meta["bendray:seconds"]), int(meta["bendray:steps"]), int(meta["bendray:segment_queries"]),
            spec.width * spec.height)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--bendray", default=os.path.join(ROOT, "build/release/bendray"))
    ap.add_argument("--case", action="append", choices=sorted(CASES))
    args = ap.parse_args()
    cases = args.case or list(CASES)
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"Machine: {cpu}, {os.cpu_count()} threads. Date: {datetime.date.today()}. "
          f"Command: tools/bench_render.py --runs {args.runs}\n")
    print("| case | pixels | render s (median) | min s | steps | steps/s | segment queries | queries/s |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in cases:
            scene, overrides = CASES[name]
            out = os.path.join(tmp, name + ".exr")
            runs = [render(args.bendray, scene, overrides, out) for _ in range(args.runs)]
            secs = [r[0] for r in runs]
            med = statistics.median(secs)
            steps, queries, pixels = runs[0][1], runs[0][2], runs[0][3]
            print(f"| {name} | {pixels} | {med:.3f} | {min(secs):.3f} | {steps} | {steps / med / 1e6:.2f} M | "
                  f"{queries} | {queries / med / 1e6:.2f} M |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
