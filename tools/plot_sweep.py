#!/usr/bin/python3
"""Charts of a bendray sweep folder (DIR/results.csv, DIR/summary.json) into DIR/charts/.

  error_vs_time.png        mean escape error (pixels) against median render time, one
                           series per integrator method, the Pareto front marked
  error_vs_<knob>.png      the error against each step-budget / tolerance knob the sweep
                           varies (integrator.step, integrator.tolerance, ...), with the
                           fitted orders of summary.json in the legend
  time_vs_resolution.png   render time against pixel count, when render.width varies

Run with Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy). Exit status 3
when matplotlib is missing (bendray sweep then warns and carries on).
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_sweep.py: matplotlib is not installed\n")
    sys.exit(3)

ERROR = "escape_px_mean"
ERROR_LABEL = "mean escape-direction error [pixels]"
KNOBS = {
    "integrator.step": "integrator.step [fraction of distance to the nearest mass]",
    "integrator.tolerance": "integrator.tolerance [relative local error]",
    "integrator.max_steps": "integrator.max_steps [steps per ray]",
    "integrator.segment_tolerance": "integrator.segment_tolerance [scene units]",
    "render.accuracy": "render.accuracy [pixels]",
}


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def load(folder):
    with open(os.path.join(folder, "results.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("time_median_s")]
    summary = {}
    path = os.path.join(folder, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            summary = json.load(f)
    return rows, summary


def method_of(row):
    return row.get("integrator.method") or "scene default"


def floor_errors(values):
    """Zero errors cannot sit on a log axis: show them at a tenth of the smallest."""
    positive = [v for v in values if v > 0]
    low = min(positive) / 10 if positive else 1e-12
    return [v if v > 0 else low for v in values]


def pareto(points):
    """Points (time, error) not beaten in both by any other: the speed/accuracy front."""
    front, best = [], math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def save(fig, folder, name):
    fig.tight_layout()
    out = os.path.join(folder, "charts", name)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print(out)


def error_vs_time(rows, folder):
    # Times at different resolutions are not comparable: keep the most common one.
    widths = [r.get("render.width", "") for r in rows]
    common = max(set(widths), key=widths.count)
    rows = [r for r in rows if r.get("render.width", "") == common]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    errors = floor_errors([number(r[ERROR]) for r in rows])
    points = []
    for method in sorted({method_of(r) for r in rows}):
        xs = [number(r["time_median_s"]) for r in rows if method_of(r) == method]
        ys = [e for r, e in zip(rows, errors) if method_of(r) == method]
        ax.plot(xs, ys, "o", label=method)
        points += list(zip(xs, ys))
    front = pareto(points)
    ax.plot([p[0] for p in front], [p[1] for p in front], "k--", lw=1, label="Pareto front")
    ax.plot([p[0] for p in front], [p[1] for p in front], "ks", mfc="none", ms=10)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("median render time [s]")
    ax.set_ylabel(ERROR_LABEL)
    ax.set_title("error against time" + (f" (render.width {common})" if common else ""))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    save(fig, folder, "error_vs_time.png")


def error_vs_knobs(rows, summary, folder):
    orders = summary.get("orders", [])
    for knob, label in KNOBS.items():
        used = [r for r in rows if r.get(knob)]
        if len({r[knob] for r in used}) < 2:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        errors = floor_errors([number(r[ERROR]) for r in used])
        for method in sorted({method_of(r) for r in used}):
            pts = sorted((number(r[knob]), e) for r, e in zip(used, errors) if method_of(r) == method)
            fits = [o for o in orders if o["key"] == knob and ("integrator.method=" + method) in o["series"]]
            name = method + "".join(f" (order {o['order']:.2f})" for o in fits[:1])
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=name)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel(ERROR_LABEL)
        ax.set_title("error against " + knob)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        save(fig, folder, "error_vs_" + knob.replace(".", "_") + ".png")


def time_vs_resolution(rows, folder):
    used = [r for r in rows if r.get("render.width") and r.get("render.height")]
    if len({r["render.width"] for r in used}) < 2:
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for method in sorted({method_of(r) for r in used}):
        pts = sorted((number(r["render.width"]) * number(r["render.height"]), number(r["time_median_s"]))
                     for r in used if method_of(r) == method)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=method)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pixels [width x height]")
    ax.set_ylabel("median render time [s]")
    ax.set_title("time against resolution")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    save(fig, folder, "time_vs_resolution.png")


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: plot_sweep.py SWEEP_DIR\n")
        return 2
    folder = sys.argv[1]
    rows, summary = load(folder)
    os.makedirs(os.path.join(folder, "charts"), exist_ok=True)
    if not rows:
        sys.stderr.write("plot_sweep.py: no rendered configuration in results.csv\n")
        return 0
    error_vs_time(rows, folder)
    error_vs_knobs(rows, summary, folder)
    time_vs_resolution(rows, folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
