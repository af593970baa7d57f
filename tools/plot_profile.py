#!/usr/bin/python3
"""Charts of a bendray profile folder (DIR/profile.json) into DIR/charts/.

  steps_histogram.png   steps per ray (primary ray of each pixel), stacked by fate
  slow_causes.png       causes of the slowest 1% of pixels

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
    return 0


if __name__ == "__main__":
    sys.exit(main())
