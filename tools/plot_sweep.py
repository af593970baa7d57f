#!/usr/bin/python3
"""Charts of a bendray sweep folder (DIR/results.csv, DIR/summary.json) into DIR/charts/.

  error_vs_time.png        mean escape error (pixels) against median render time, one
                           series per method (integrator method, or the Vulkan mode), the
                           Pareto front marked
  error_vs_gpu_time.png    the same against the median GPU time of the Vulkan rows
  error_vs_<knob>.png      the error against each step-budget / tolerance knob the sweep
                           varies (integrator.step, integrator.tolerance, ...), with the
                           fitted orders of summary.json in the legend; against
                           vulkan.uniform_step, each Vulkan row without that knob (adaptive)
                           is a horizontal line, and where the uniform curve crosses it
                           (equal error, log-log interpolation) is marked with both GPU times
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
    "vulkan.uniform_step": "vulkan.uniform_step [scene units of coordinate length]",
}


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def load(folder):
    with open(os.path.join(folder, "results.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("time_median_s")]
    # No pixel escaped in both images: the escape error is undefined, not zero.
    for r in rows:
        if r.get("escape_pixels") == "0":
            r[ERROR] = "nan"
    summary = {}
    path = os.path.join(folder, "summary.json")
    if os.path.exists(path):
        with open(path) as f:
            summary = json.load(f)
    return rows, summary


def method_of(row):
    return row.get("method") or row.get("integrator.method") or "scene default"


def floor_errors(values):
    """Zero errors cannot sit on a log axis: show them at a tenth of the smallest
    (undefined ones, nan, are left out of the plots)."""
    positive = [v for v in values if v > 0]
    low = min(positive) / 10 if positive else 1e-12
    return [v if v > 0 or math.isnan(v) else low for v in values]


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


def error_vs_time(rows, folder, column="time_median_s", name="error_vs_time.png",
                  xlabel="median render time [s]", title="error against time"):
    # Times at different resolutions are not comparable: keep the most common one.
    rows = [r for r in rows if not math.isnan(number(r.get(column)))]
    if not rows:
        return
    widths = [r.get("render.width", "") for r in rows]
    common = max(set(widths), key=widths.count)
    rows = [r for r in rows if r.get("render.width", "") == common]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    errors = floor_errors([number(r[ERROR]) for r in rows])
    points = []
    for method in sorted({method_of(r) for r in rows}):
        xs = [number(r[column]) for r in rows if method_of(r) == method]
        ys = [e for r, e in zip(rows, errors) if method_of(r) == method]
        ax.plot(xs, ys, "o", label=method)
        points += list(zip(xs, ys))
    front = pareto(points)
    ax.plot([p[0] for p in front], [p[1] for p in front], "k--", lw=1, label="Pareto front")
    ax.plot([p[0] for p in front], [p[1] for p in front], "ks", mfc="none", ms=10)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ERROR_LABEL)
    ax.set_title(title + (f" (render.width {common})" if common else ""))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    save(fig, folder, name)


def log_interp(x, xs, ys):
    """y at x on the log-log polyline (xs, ys), xs ascending."""
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x0 <= x <= x1 and x0 > 0 and x1 > 0 and y0 > 0 and y1 > 0:
            if x1 == x0:
                return y0
            t = (math.log(x) - math.log(x0)) / (math.log(x1) - math.log(x0))
            return math.exp(math.log(y0) + t * (math.log(y1) - math.log(y0)))
    return math.nan


def equal_error_step(pts, level):
    """The knob value where the polyline pts (knob, error), knob ascending, first
    reaches `level` from below (log-log interpolation), or nan."""
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if min(y0, y1) <= level <= max(y0, y1) and y0 > 0 and y1 > 0 and y0 != y1:
            t = (math.log(level) - math.log(y0)) / (math.log(y1) - math.log(y0))
            return math.exp(math.log(x0) + t * (math.log(x1) - math.log(x0)))
    return math.nan


def reference_lines(ax, rows, knob, curves):
    """Vulkan rows without `knob` as horizontal lines, with the equal-error point on each
    curve (method -> [(knob, error, gpu ms)]) that reaches their error."""
    others = [r for r in rows if not math.isnan(number(r.get("gpu_ms_median"))) and not r.get(knob)
              and number(r.get(ERROR)) > 0]
    for k, r in enumerate(others):
        level = number(r[ERROR])
        label = method_of(r)
        if r.get("integrator.step") and "rk4" in label:
            label += f" step {r['integrator.step']}"
        if r.get("integrator.tolerance") and "dopri5" in label:
            label += f" tol {r['integrator.tolerance']}"
        color = f"C{(k + 3) % 10}"
        gpu = number(r.get("gpu_ms_median"))
        text = f"{label}: {level:.2g} px, {gpu:.0f} GPU ms"
        for name, uniform in curves.items():
            step = equal_error_step([(p[0], p[1]) for p in uniform], level)
            if math.isnan(step):
                continue
            ms = log_interp(step, [p[0] for p in uniform], [p[2] for p in uniform])
            text += f"\n    = {name.replace('vulkan ', '')} at step {step:.2g} ({ms:.0f} GPU ms)"
            ax.plot([step], [level], "x", color=color, ms=10, mew=2)
            print(f"{knob}: {label} error {level:.4g} px is matched by {name} at step {step:.4g}"
                  + (f" (GPU {ms:.1f} ms uniform vs {gpu:.1f} ms adaptive)" if not math.isnan(ms) else ""))
        ax.axhline(level, ls="--", lw=1, color=color, label=text)


def same_series(series, rows, knob, summary):
    """Whether the fitted series ("key=value, key=value") is that of these rows: every
    setting of the series is theirs, and they have no other setting but the knob."""
    pairs = dict(p.split("=", 1) for p in series.split(", ") if "=" in p)
    keys = [k for k in summary.get("keys", []) if k != knob]
    for r in rows:
        if any(r.get(k, "") != v for k, v in pairs.items()):
            return False
        if any(r.get(k) and k not in pairs for k in keys):
            return False
    return bool(rows)


def error_vs_knobs(rows, summary, folder):
    orders = summary.get("orders", [])
    for knob, label in KNOBS.items():
        used = [r for r in rows if r.get(knob)]
        if len({r[knob] for r in used}) < 2:
            continue
        lines = knob == "vulkan.uniform_step"
        fig, ax = plt.subplots(figsize=(7.2, 6.4) if lines else (6.4, 4.4))
        errors = floor_errors([number(r[ERROR]) for r in used])
        curves = {}
        for method in sorted({method_of(r) for r in used}):
            pts = sorted((number(r[knob]), e, number(r.get("gpu_ms_median")))
                         for r, e in zip(used, errors) if method_of(r) == method and not math.isnan(e))
            curves[method] = pts
            mine = [r for r in used if method_of(r) == method]
            fits = [o for o in orders if o["key"] == knob and same_series(o["series"], mine, knob, summary)]
            name = method + "".join(f" (order {o['order']:.2f})" for o in fits[:1])
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=name)
        if knob == "vulkan.uniform_step":
            reference_lines(ax, rows, knob, curves)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel(ERROR_LABEL)
        ax.set_title("error against " + knob)
        ax.grid(True, which="both", alpha=0.3)
        if lines:  # long labels: below the axes
            ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13))
        else:
            ax.legend(fontsize=8)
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
    error_vs_time(rows, folder, "gpu_ms_median",
                  "error_vs_gpu_time.png", "median GPU time [ms]", "error against GPU time")
    error_vs_knobs(rows, summary, folder)
    time_vs_resolution(rows, folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
