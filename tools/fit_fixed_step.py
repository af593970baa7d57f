#!/usr/bin/python3
"""Fits the fixed-step constants of src/spacetime/model_choice.h from the nine sweeps
scenes/sweeps/fixed_step_SCENE.toml (docs/accuracy.md, "The step relation").

  for s in schwarzschild_checker kerr_disk kerr_shadow shadow_r20 einstein_ring demo \\
           sphere_lens bunny masses; do
    bendray sweep scenes/sweeps/fixed_step_$s.toml -o DIR/$s
  done
  /usr/bin/python3 tools/fit_fixed_step.py DIR [--chart docs/images/accuracy/fixed_step_error_vs_step.png]

Errors are p99s in radians (results.csv's escape_px_p99 and hit_px_p99 times its
pixel_angle). Printed: the table of docs/accuracy.md (C = p99 / step^4 at steps 0.1 and
0.05, fates differing at 0.2 and 0.4), the common log-log slope of rk4 and gl4 over
steps 0.1 and 0.05, and the constants:
  kRk4StepScale, kGl4StepScale  the worst C at step 0.1 (escapes and hit points), rounded up
  kEulerStepScale               the worst p99 / step of euler (at its smallest step), rounded up
  kFixedStepWorstSteps          the worst steps_max x step of rk4 and gl4, rounded up
each next to the header's value. Exit status 1 when a header constant is below the
measured one (the bound would not hold), 2 on missing input.
"""
import argparse
import csv
import math
import os
import re
import sys

SCENES = ["schwarzschild_checker", "kerr_disk", "kerr_shadow", "shadow_r20", "einstein_ring", "demo",
          "sphere_lens", "bunny", "masses"]
# Points below these are floors, not the method's error (docs/accuracy.md): the EXR's
# float escape directions and the hit points' segment tolerance.
ESCAPE_FLOOR = 2e-7
HIT_FLOOR = 7e-6
HEADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src", "spacetime", "model_choice.h")


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return float("nan")


def by_step(rows, method):
    out = {}
    for r in rows:
        if r.get("integrator.method") != method or not r.get("time_median_s"):
            continue
        step = number(r["integrator.step"])
        angle = number(r["pixel_angle"])
        out[step] = {
            "escape": number(r["escape_px_p99"]) * angle,
            "hit": number(r["hit_px_p99"]) * angle,
            "fates": number(r["fate_disagreement"]),
            "steps_max": number(r["steps_max"]),
        }
    return out


def header_constants():
    text = open(HEADER).read()
    values = {}
    for name in ("kRk4StepScale", "kGl4StepScale", "kEulerStepScale", "kFixedStepWorstSteps"):
        m = re.search(r"%s\s*=\s*([0-9.eE+-]+)" % name, text)
        values[name] = float(m.group(1)) if m else float("nan")
    return values


def round_up(x, digits=2):
    if not (x > 0):
        return x
    scale = 10 ** (math.floor(math.log10(x)) - digits + 1)
    return math.ceil(x / scale - 1e-9) * scale


def fmt(x):
    return "-" if not math.isfinite(x) else "%.3g" % x


def pct(x):
    return "-" if not math.isfinite(x) else "%.2f%%" % (100 * x) if x < 0.1 else "%.1f%%" % (100 * x)


def common_slope(series):
    """One slope for several scenes (each its own intercept): centred per scene, pooled."""
    sxx = sxy = 0.0
    for points in series:
        pts = [(math.log(s), math.log(e)) for s, e in points if e > 0]
        if len(pts) < 2:
            continue
        mx = sum(p[0] for p in pts) / len(pts)
        my = sum(p[1] for p in pts) / len(pts)
        sxx += sum((p[0] - mx) ** 2 for p in pts)
        sxy += sum((p[0] - mx) * (p[1] - my) for p in pts)
    return sxy / sxx if sxx > 0 else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="folder holding one sweep output folder per scene (DIR/SCENE/results.csv)")
    parser.add_argument("--chart", help="write the error-against-step chart here")
    args = parser.parse_args()

    data = {}
    for scene in SCENES:
        path = os.path.join(args.dir, scene, "results.csv")
        if not os.path.exists(path):
            sys.stderr.write("fit_fixed_step.py: missing %s\n" % path)
            return 2
        rows = rows_of(path)
        data[scene] = {m: by_step(rows, m) for m in ("rk4", "gl4", "euler")}

    print("| scene | rk4 C escape (0.1 / 0.05) | rk4 C hit (0.1) | rk4 fates differ (0.2 / 0.4) "
          "| gl4 C escape (0.1 / 0.05) | gl4 C hit (0.1) | gl4 fates differ (0.2 / 0.4) |")
    print("|---|---|---|---|---|---|---|")
    worst = {"rk4": 0.0, "gl4": 0.0}
    worst_hit = {"rk4": 0.0, "gl4": 0.0}
    fits = {"rk4": [], "gl4": []}
    for scene in SCENES:
        cells = [scene]
        for method in ("rk4", "gl4"):
            d = data[scene][method]
            c = {s: d[s]["escape"] / s ** 4 for s in (0.1, 0.05) if s in d}
            hit = d[0.1]["hit"] / 0.1 ** 4 if 0.1 in d and math.isfinite(d[0.1]["hit"]) else float("nan")
            worst[method] = max(worst[method], c.get(0.1, 0.0))
            if math.isfinite(hit):
                worst_hit[method] = max(worst_hit[method], hit)
            fits[method].append([(s, d[s]["escape"]) for s in (0.1, 0.05) if s in d and d[s]["escape"] > ESCAPE_FLOOR])
            hits = [(s, d[s]["hit"]) for s in (0.1, 0.05) if s in d and d[s]["hit"] > HIT_FLOOR]
            if len(hits) == 2:
                fits[method].append(hits)
            cells += ["%s / %s" % (fmt(c.get(0.1, float("nan"))), fmt(c.get(0.05, float("nan")))), fmt(hit),
                      "%s / %s" % (pct(d.get(0.2, {}).get("fates", float("nan"))),
                                   pct(d.get(0.4, {}).get("fates", float("nan"))))]
        print("| " + " | ".join(cells) + " |")

    euler_worst = 0.0
    steps_worst = 0.0
    for scene in SCENES:
        for s, v in data[scene]["euler"].items():
            if math.isfinite(v["escape"]):
                euler_worst = max(euler_worst, v["escape"] / s)
        for method in ("rk4", "gl4"):
            for s, v in data[scene][method].items():
                if math.isfinite(v["steps_max"]):
                    steps_worst = max(steps_worst, v["steps_max"] * s)

    measured = {
        "kRk4StepScale": max(worst["rk4"], worst_hit["rk4"]),
        "kGl4StepScale": max(worst["gl4"], worst_hit["gl4"]),
        "kEulerStepScale": euler_worst,
        "kFixedStepWorstSteps": steps_worst,
    }
    print()
    print("common log-log slope over steps 0.1 and 0.05: rk4 %.2f, gl4 %.2f" %
          (common_slope(fits["rk4"]), common_slope(fits["gl4"])))
    header = header_constants()
    status = 0
    for name, value in measured.items():
        ok = header[name] >= value
        status = status or (0 if ok else 1)
        print("%-22s measured %-8s -> %-6s model_choice.h %-6g %s" %
              (name, fmt(value), "%g" % round_up(value), header[name], "ok" if ok else "BELOW THE MEASUREMENT"))

    if args.chart:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            sys.stderr.write("fit_fixed_step.py: matplotlib is not installed (python3-matplotlib)\n")
            return 3
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharey=True)
        for ax, method in zip(axes, ("rk4", "gl4", "euler")):
            for scene in SCENES:
                d = data[scene][method]
                steps = sorted(d)
                line, = ax.loglog(steps, [d[s]["escape"] for s in steps], "o-", label=scene)
                hit = [(s, d[s]["hit"]) for s in steps if math.isfinite(d[s]["hit"]) and d[s]["hit"] > 0]
                if hit:
                    ax.loglog([h[0] for h in hit], [h[1] for h in hit], "--", color=line.get_color())
            grid = [min(min(data[s][method]) for s in SCENES), max(max(data[s][method]) for s in SCENES)]
            scale, power = {"rk4": (header["kRk4StepScale"], 4), "gl4": (header["kGl4StepScale"], 4),
                            "euler": (header["kEulerStepScale"], 1)}[method]
            ax.loglog(grid, [scale * g ** power for g in grid], "k:", label="auto's bound %g step^%d" % (scale, power))
            ax.set_title(method)
            ax.set_xlabel("integrator.step")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].set_ylabel("p99 error [rad] (escape solid, hit point dashed)")
        axes[2].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.chart, dpi=110)
    return status


if __name__ == "__main__":
    sys.exit(main())
