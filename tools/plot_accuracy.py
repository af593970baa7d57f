#!/usr/bin/python3
"""The tolerance relation and auto against the Pareto front (docs/accuracy.md) from the
sweeps scenes/sweeps/auto_SCENE.toml:

  for s in schwarzschild_checker kerr_disk kerr_shadow shadow_r20 einstein_ring demo \\
           sphere_lens bunny masses; do
    bendray sweep scenes/sweeps/auto_$s.toml -o DIR/$s
  done
  /usr/bin/python3 tools/plot_accuracy.py DIR --charts docs/images/accuracy

Prints the common log-log slope of the dopri5 series' p99 escape error in radians
(results.csv's escape_px_p99 x pixel_angle) against integrator.tolerance over 1e-4 ...
1e-8, the worst scene's constant at that slope (kToleranceErrorScale and
kToleranceErrorPower of src/spacetime/model_choice.h), and for each auto row its p99
against its target and the front's time and steps interpolated (log-log) at its error.
Writes error_vs_tolerance.png and auto_vs_front.png into --charts. Exit status 1 when
an auto row misses its target or the header's bound is below a series point, 2 on
missing input, 3 without matplotlib.
"""
import argparse
import csv
import math
import os
import re
import sys

SCENES = ["schwarzschild_checker", "kerr_disk", "kerr_shadow", "shadow_r20", "einstein_ring", "demo",
          "sphere_lens", "bunny", "masses"]
HEADER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src", "spacetime", "model_choice.h")


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return float("nan")


def header_value(name):
    m = re.search(r"%s\s*=\s*([0-9.eE+-]+)" % name, open(HEADER).read())
    return float(m.group(1)) if m else float("nan")


def interpolate(xs, ys, x):
    """Log-log interpolation of y at x over points sorted by x (nan outside)."""
    pts = sorted((a, b) for a, b in zip(xs, ys) if a > 0 and b > 0)
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 <= x <= x1:
            t = (math.log(x) - math.log(x0)) / (math.log(x1) - math.log(x0)) if x1 > x0 else 0.0
            return math.exp(math.log(y0) + t * (math.log(y1) - math.log(y0)))
    return float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="folder holding one sweep output folder per scene (DIR/SCENE/results.csv)")
    parser.add_argument("--charts", help="folder for error_vs_tolerance.png and auto_vs_front.png")
    args = parser.parse_args()

    series, autos = {}, {}
    for scene in SCENES:
        path = os.path.join(args.dir, scene, "results.csv")
        if not os.path.exists(path):
            sys.stderr.write("plot_accuracy.py: missing %s\n" % path)
            return 2
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f) if r.get("time_median_s")]
        auto = [r for r in rows if r.get("spacetime.model") == "auto"]
        series[scene] = sorted(
            [(number(r["integrator.tolerance"]), number(r["escape_px_p99"]) * number(r["pixel_angle"]),
              number(r["escape_px_p99"]), 1000 * number(r["time_median_s"]), number(r["steps_per_pixel"]))
             for r in rows if r not in auto], key=lambda p: p[0])
        autos[scene] = [(number(r["render.accuracy"]), number(r["escape_px_p99"]), number(r["fate_disagreement"]),
                         1000 * number(r["time_median_s"]), number(r["steps_per_pixel"])) for r in auto]

    # Common slope over 1e-4 ... 1e-8 (each scene its own intercept), then the worst constant.
    sxx = sxy = 0.0
    for pts in series.values():
        fit = [(math.log(t), math.log(e)) for t, e, *_ in pts if 1e-8 <= t <= 1e-4 and e > 0]
        if len(fit) < 2:
            continue
        mx = sum(p[0] for p in fit) / len(fit)
        my = sum(p[1] for p in fit) / len(fit)
        sxx += sum((p[0] - mx) ** 2 for p in fit)
        sxy += sum((p[0] - mx) * (p[1] - my) for p in fit)
    power = sxy / sxx if sxx > 0 else float("nan")
    worst, worst_scene = 0.0, ""
    for scene, pts in series.items():
        for t, e, *_ in pts:
            if 1e-8 <= t <= 1e-4 and e / t ** power > worst:
                worst, worst_scene = e / t ** power, scene
    scale_h, power_h = header_value("kToleranceErrorScale"), header_value("kToleranceErrorPower")
    print("tolerance relation: common slope %.3f, worst constant %.4g (%s); model_choice.h: %g tol^%g" %
          (power, worst, worst_scene, scale_h, power_h))
    status = 0
    for scene, pts in series.items():
        for t, e, *_ in pts:
            if 1e-8 <= t <= 1e-4 and e > scale_h * t ** power_h:
                print("  %s at tolerance %g: p99 %.3g rad above the header's bound %.3g" % (scene, t, e, scale_h * t ** power_h))
                status = 1

    print()
    print("| scene | accuracy (px) | auto p99 (px) | fates differ | auto time (ms) | front time (ms) "
          "| auto steps/px | front steps/px |")
    print("|---|---|---|---|---|---|---|---|")
    for scene in SCENES:
        pts = series[scene]
        by_error = sorted(pts, key=lambda p: p[2])
        for accuracy, p99, fates, ms, steps in autos[scene]:
            front_ms = interpolate([p[2] for p in by_error], [p[3] for p in by_error], p99)
            front_steps = interpolate([p[2] for p in by_error], [p[4] for p in by_error], p99)
            print("| %s | %g | %.3g | %.2f%% | %.1f | %.1f | %.1f | %.1f |" %
                  (scene, accuracy, p99, 100 * fates, ms, front_ms, steps, front_steps))
            if not p99 <= accuracy:
                status = 1

    if args.charts:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            sys.stderr.write("plot_accuracy.py: matplotlib is not installed (python3-matplotlib)\n")
            return 3
        os.makedirs(args.charts, exist_ok=True)
        fig, ax = plt.subplots(figsize=(7.5, 5))
        for scene, pts in series.items():
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=scene)
        grid = [1e-10, 1e-4]
        ax.loglog(grid, [scale_h * g ** power_h for g in grid], "k:", label="bound %g tol^%g" % (scale_h, power_h))
        ax.set_xlabel("integrator.tolerance")
        ax.set_ylabel("p99 escape error [rad]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(args.charts, "error_vs_tolerance.png"), dpi=110)

        cols = 3
        fig, axes = plt.subplots(3, cols, figsize=(13, 10))
        for ax, scene in zip(axes.flat, SCENES):
            pts = series[scene]
            ax.loglog([p[3] for p in pts], [p[2] for p in pts], "o-", label="dopri5 series")
            a = autos[scene]
            ax.loglog([r[3] for r in a], [r[1] for r in a], "*", markersize=12, label="auto")
            for accuracy in sorted({r[0] for r in a}):
                ax.axhline(accuracy, color="grey", linestyle=":", linewidth=0.8)
            ax.set_title(scene, fontsize=9)
            ax.set_xlabel("time [ms]", fontsize=8)
            ax.set_ylabel("p99 escape error [px]", fontsize=8)
            ax.grid(True, which="both", alpha=0.3)
        axes.flat[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(args.charts, "auto_vs_front.png"), dpi=100)
    return status


if __name__ == "__main__":
    sys.exit(main())
