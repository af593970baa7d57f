#!/usr/bin/python3
"""Charts of a bendray profile folder (DIR/profile.json) into DIR/charts/.

  steps_histogram.png   steps per ray (primary ray of each pixel), stacked by fate
  slow_causes.png       causes of the slowest 1% of pixels
  regions_time.png      primary-ray steps inside and outside the influence regions (and,
                        for the Vulkan backend, its scene queries by kind), and the time
                        split (CPU: integration, intersection, the rest; Vulkan: GPU time
                        of the primary rays and of shading)

Run with Debian's /usr/bin/python3 (python3-matplotlib). Exit status 3 when matplotlib
is missing (bendray profile then warns and carries on).
"""
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_profile.py: matplotlib is not installed\n")
    sys.exit(3)


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: plot_profile.py PROFILE_DIR\n")
        return 2
    folder = sys.argv[1]
    with open(os.path.join(folder, "profile.json")) as f:
        p = json.load(f)
    os.makedirs(os.path.join(folder, "charts"), exist_ok=True)

    hist = p["steps_histogram"]
    edges = hist["edges"]
    widths = [b - a for a, b in zip(edges, edges[1:])]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    bottom = [0] * len(widths)
    for fate, counts in hist["counts"].items():
        if sum(counts) == 0:
            continue
        ax.bar(edges[:-1], counts, width=widths, bottom=bottom, align="edge", label=fate)
        bottom = [b + c for b, c in zip(bottom, counts)]
    ax.set_yscale("log")
    ax.set_xlabel("integration steps per pixel [steps]")
    ax.set_ylabel("pixels")
    s = p["steps_per_pixel"]
    ax.set_title(f"steps per ray: mean {s['mean']:.1f}, p99 {s['p99']:.0f}, max {s['max']:.0f}")
    ax.legend(title="fate")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "charts", "steps_histogram.png"), dpi=110)
    plt.close(fig)

    causes = p["slowest_percent"]["causes"]
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    ax.barh(list(causes.keys()), list(causes.values()), color="tab:orange")
    ax.set_xlabel("pixels among the slowest 1% [count]")
    ax.set_title("why the slowest pixels are slow")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "charts", "slow_causes.png"), dpi=110)
    plt.close(fig)

    regions_time(p, folder)
    return 0


def regions_time(p, folder):
    r = p.get("influence_regions", {})
    t = p.get("time_split", {})
    vulkan = p.get("backend") == "vulkan"
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.4, 3.8), gridspec_kw={"width_ratios": [1.2, 1]})
    if r.get("measured"):
        bars = {"steps inside regions": r["steps_inside"], "steps outside": r["steps_outside"]}
    else:
        bars = {"steps (split not measured)": r.get("steps_total", 0)}
    if vulkan:
        bars["march queries"] = r.get("march_queries", 0)
        bars["straight queries"] = r.get("straight_queries", 0)
        bars["shadow/mirror queries"] = r.get("secondary_queries", 0)
    left.barh(list(bars.keys()), list(bars.values()), color=["tab:blue", "tab:gray", "tab:green", "tab:olive",
                                                             "tab:purple"][:len(bars)])
    radii = ", ".join(f"{x:.4g}" for x in r.get("radii", []))
    left.set_xlabel("count over all pixels (steps: primary rays)")
    left.set_title(f"influence regions (R = {radii})" if radii else "no masses: no regions", fontsize=10)
    left.invert_yaxis()
    left.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
    if vulkan and t.get("clocked"):
        # The timed kernel's subgroup clock cycles apportion the GPU time (all rays).
        parts = {"integration": t.get("integration_ms", 0), "scene queries": t.get("intersection_ms", 0),
                 "shading, control, idle lanes": t.get("gpu_ms", 0) * (t.get("other_fraction") or 0)}
        unit = "GPU time [ms], split by the shader clock"
    elif vulkan:
        parts = {"primary rays": t.get("primary_gpu_ms", 0), "shading, shadow, mirror": t.get("shading_and_secondary_gpu_ms", 0)}
        unit = "GPU time [ms]"
    else:
        parts = {"integration": t.get("integration_seconds", 0), "intersection": t.get("intersection_seconds", 0),
                 "shading, shadow, mirror": t.get("other_seconds", 0)}
        unit = "render wall time [s]"
    left_edge = 0.0
    for k, (name, value) in enumerate(parts.items()):
        value = max(value or 0.0, 0.0)
        right.barh([0], [value], height=0.8, left=[left_edge], color=f"C{k}", label=f"{name}: {value:.3g}")
        left_edge += value
    right.set_yticks([])
    right.set_xlabel(unit)
    right.set_title("time split", fontsize=10)
    right.legend(fontsize=8, loc="upper right")
    right.set_ylim(-0.5, 0.5 + 0.35 * len(parts))
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "charts", "regions_time.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
