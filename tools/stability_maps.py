#!/usr/bin/python3
"""Stability maps of bendray's integrators (docs/stability.md).

  tools/stability_maps.py [--bendray PATH] [--out DIR] [--size WxH] [--only NAME,...]
                          [--threads N]

For every regime below (a scene that stresses one way an integration can break) it
renders the scene with several integrator settings and with a tight reference (dopri5,
tolerance 1e-11) through `bendray render ... -o x.exr`, reads the AOVs back and writes

  DIR/<regime>.png      one row per setting: colour, log10 constraint (|H|/p_t^2),
                        fate compared with the reference (agree / differs / budget /
                        numerical failure)
  DIR/summary.json      per regime and setting: pixels whose fate differs from the
                        reference, budget hits (fate 3), failures (fate 4), the largest
                        constraint of escaped and hit pixels, "silent" pixels (escaped
                        or hit, but with the wrong fate or a constraint above 1e-6),
                        non-finite AOV values, escape-direction error
                        against the reference, mean steps and render seconds
  DIR/summary.md        the same as a Markdown table

Run with Debian's /usr/bin/python3 (python3-openimageio, python3-matplotlib). Exit
status 0 on success, 1 when a render failed, 2 on bad arguments, 3 when a module is
missing. Default size 95x53: odd, so the central pixel's ray lies exactly on the axis of
a camera looking down a spin axis.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

try:
    import numpy as np
    import OpenImageIO as oiio
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
except ImportError as e:  # pragma: no cover
    sys.stderr.write(f"stability_maps.py: {e} (apt-get install python3-openimageio python3-matplotlib)\n")
    sys.exit(3)

CHECKER = """
[background]
type = "checker"
color = [0.05, 0.05, 0.08]
color2 = [0.6, 0.6, 0.7]
size = 10
"""

MATERIALS = """
[[materials]]
name = "white"
type = "diffuse"
color = [0.8, 0.8, 0.8]

[[materials]]
name = "hot"
type = "emissive"
color = [1.0, 0.6, 0.2]
emission = 2

[[lights]]
type = "point"
position = [10, 15, -20]
intensity = 600
"""


def camera(position, look_at, up=(0, 1, 0), fov=50):
    return (f"[camera]\nposition = {list(position)}\nlook_at = {list(look_at)}\n"
            f"up = {list(up)}\nfov = {fov}\n")


def masses(model, *items):
    s = f'[spacetime]\nmodel = "{model}"\n'
    for pos, m, spin, axis in items:
        s += (f"[[spacetime.masses]]\nposition = {list(pos)}\nmass = {m}\nspin = {spin}\n"
              f"axis = {list(axis)}\n")
    return s


# The settings compared in every regime: the default fixed step (0.05) and a large one,
# a loose and the default dopri5 tolerance.
SETTINGS = [
    ("euler step 0.05", ["integrator.method=euler", "integrator.step=0.05"]),
    ("rk4 step 0.05", ["integrator.method=rk4", "integrator.step=0.05"]),
    ("rk4 step 0.5", ["integrator.method=rk4", "integrator.step=0.5"]),
    ("gl4 step 0.5", ["integrator.method=gl4", "integrator.step=0.5"]),
    ("dopri5 tol 1e-5", ["integrator.method=dopri5", "integrator.tolerance=1e-5"]),
    ("dopri5 tol 1e-8", ["integrator.method=dopri5", "integrator.tolerance=1e-8"]),
]
REFERENCE = ["integrator.method=dopri5", "integrator.tolerance=1e-11", "integrator.max_steps=200000"]

Y = (0, 1, 0)
REGIMES = {
    "photon_sphere": (
        "Schwarzschild M = 1 from r = 15: the photon ring at b = 3\u221a3 M fills the view",
        masses("schwarzschild", ((0, 0, 0), 1, 0, Y)) + camera((0, 0, -15), (0, 0, 0), fov=50)),
    "newtonian": (
        "the seed paper's Newtonian model: a mass 1 and a white hole of mass -0.5 at 6 M",
        masses("newtonian", ((0, 0, 0), 1, 0, Y), ((6, 0, 0), -0.5, 0, Y))
        + camera((0, 0, -15), (1.5, 0, 0), fov=50)),
    "kerr_pole_on": (
        "Kerr a = 0.999 seen from 20 M straight down its spin axis (the central ray is on it)",
        masses("kerr", ((0, 0, 0), 1, 0.999, Y)) + camera((0, 20, 0), (0, 0, 0), up=(0, 0, 1), fov=40)),
    "kerr_near_axis": (
        "Kerr a = 0.999, camera 1e-6 rad off the axis at 8 M: rays grazing the poles",
        masses("kerr", ((0, 0, 0), 1, 0.999, Y)) + camera((8e-6, 8, 0), (0, -4, 0), up=(0, 0, 1), fov=90)),
    "kerr_edge_on": (
        "Kerr a = 0.999 edge-on from 15 M (the thin shell between r+ and the capture threshold)",
        masses("kerr", ((0, 0, 0), 1, 0.999, Y)) + camera((0, 0, -15), (0, 0, 0), fov=40)),
    "near_horizon": (
        "static camera at r = 2.2 M of a Schwarzschild hole, looking along the orbit",
        masses("schwarzschild", ((0, 0, 0), 1, 0, Y)) + camera((0, 0, -2.2), (5, 0, -2.2), fov=90)),
    "ergoregion_zamo": (
        "ZAMO camera at r = 1.8 M in the equatorial ergoregion of a = 0.9 (r+ = 1.44 M)",
        masses("kerr", ((0, 0, 0), 1, 0.9, Y)) + camera((0, 0, -math.sqrt(1.8**2 + 0.81)),
                                                       (5, 0, -math.sqrt(1.8**2 + 0.81)), fov=90)),
    "close_masses": (
        "three Schwarzschild masses 6 M apart (superposed Kerr-Schild terms)",
        masses("schwarzschild", ((-3, 0, 0), 1, 0, Y), ((3, 0, 0), 1, 0, Y), ((0, 5.2, 0), 1, 0, Y))
        + camera((0, 1.7, -25), (0, 1.7, 0), fov=45)),
    "skim_geometry": (
        "a plane 2.5 M below a hole, a sphere at 3.5 M and a thin disk: chords skimming surfaces",
        masses("schwarzschild", ((0, 0, 0), 1, 0, Y)) + camera((0, 1, -20), (0, 0, 0), fov=40)
        + MATERIALS
        + '[[objects]]\ntype = "plane"\npoint = [0, -2.5, 0]\nnormal = [0, 1, 0]\nmaterial = "white"\n'
        + '[[objects]]\ntype = "sphere"\ncenter = [3.5, 0.3, 0]\nradius = 0.6\nmaterial = "white"\n'
        + '[[objects]]\ntype = "disk"\naround = 0\ninner = 3.05\nouter = 8\nmaterial = "hot"\n'),
}

FATE_COLORS = ListedColormap(["#303030", "#e41a1c", "#00c8c8", "#ff00ff"])  # agree, differs, budget, failure


def read_exr(path):
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise RuntimeError(f"cannot open {path}: {oiio.geterror()}")
    spec = inp.spec()
    pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
    inp.close()
    pixels = np.asarray(pixels).reshape(spec.height, spec.width, spec.nchannels)
    return {name: pixels[:, :, k] for k, name in enumerate(spec.channelnames)}


def render(bendray, scene, overrides, out, threads, width, height):
    cmd = [bendray, "render", scene, "-o", out, "-q", "--width", str(width), "--height", str(height)]
    if threads:
        cmd += ["--threads", str(threads)]
    for o in overrides:
        cmd += ["--set", o]
    t0 = time.monotonic()
    res = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.monotonic() - t0
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {res.returncode}: {res.stderr.strip()}")
    return read_exr(out), seconds


def compare(run, ref):
    fate = np.rint(run["fate"]).astype(int)
    rfate = np.rint(ref["fate"]).astype(int)
    differs = fate != rfate
    cls = np.zeros(fate.shape, dtype=int)
    cls[differs] = 1
    cls[fate == 3] = 2
    cls[fate == 4] = 3
    c = run["constraint"]
    # Pixels that show a plausible colour (escaped or hit) although their fate differs
    # from the reference or their constraint drifted past 1e-6: silent errors.
    plausible = (fate == 0) | (fate == 2)
    silent = plausible & (differs | (c > 1e-6))
    both_escaped = (fate == 0) & (rfate == 0)
    e = np.stack([run["escape.x"], run["escape.y"], run["escape.z"]], axis=-1)
    re = np.stack([ref["escape.x"], ref["escape.y"], ref["escape.z"]], axis=-1)
    e, re = e.astype(np.float64), re.astype(np.float64)
    # atan2(|a x b|, a.b): arccos of a float32 dot product cannot resolve angles < 3e-4.
    full = np.arctan2(np.linalg.norm(np.cross(e, re), axis=-1), np.sum(e * re, axis=-1))
    ang = full[both_escaped] if both_escaped.any() else np.zeros(1)
    nonfinite = sum(int((~np.isfinite(v)).sum()) for v in run.values())
    return cls, {
        "pixels": int(fate.size),
        "fate_differs": int(differs.sum()),
        "budget": int((fate == 3).sum()),
        "failure": int((fate == 4).sum()),
        "nonfinite_aov_values": nonfinite,
        "silent": int(silent.sum()),
        "silent_fate": int((plausible & differs).sum()),
        "max_constraint_plausible": float(c[plausible].max()) if plausible.any() else 0.0,
        "escape_error_median_rad": float(np.median(ang)),
        "escape_error_max_rad": float(ang.max()),
        "mean_steps": float(run["steps"].mean()),
    }


def colour(run):
    rgb = np.stack([run["R"], run["G"], run["B"]], axis=-1)
    return np.clip(rgb, 0, 1) ** (1 / 2.2)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bendray", default="build/release/bendray")
    ap.add_argument("--out", default="stability-maps")
    ap.add_argument("--size", default="95x53")
    ap.add_argument("--only", default="")
    ap.add_argument("--threads", type=int, default=0)
    args = ap.parse_args()
    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        ap.error(f"--size: expected WxH, found {args.size}")
    names = [n for n in args.only.split(",") if n] or list(REGIMES)
    for n in names:
        if n not in REGIMES:
            ap.error(f"--only: unknown regime {n}; one of {', '.join(REGIMES)}")
    os.makedirs(args.out, exist_ok=True)
    summary = {}
    with tempfile.TemporaryDirectory(prefix="bendray-stability-") as tmp:
        for name in names:
            desc, body = REGIMES[name]
            scene = os.path.join(tmp, f"{name}.toml")
            with open(scene, "w") as f:
                f.write(f"# stability regime {name}: {desc}\n[integrator]\nmax_steps = 20000\n")
                f.write(body)
                f.write(CHECKER)
            try:
                ref, ref_s = render(args.bendray, scene, REFERENCE, os.path.join(tmp, "ref.exr"),
                                    args.threads, width, height)
                rows = []
                entry = {"description": desc, "reference_seconds": round(ref_s, 2), "settings": {}}
                for label, overrides in SETTINGS:
                    run, secs = render(args.bendray, scene, overrides, os.path.join(tmp, "run.exr"),
                                       args.threads, width, height)
                    cls, stats = compare(run, ref)
                    stats["seconds"] = round(secs, 2)
                    entry["settings"][label] = stats
                    rows.append((label, run, cls))
                    print(f"{name:16s} {label:16s} differs {stats['fate_differs']:5d} budget {stats['budget']:5d} "
                          f"fail {stats['failure']:5d} silent {stats['silent']:5d} maxC {stats['max_constraint_plausible']:.1e} "
                          f"esc.med {stats['escape_error_median_rad']:.1e} {secs:.1f}s", flush=True)
            except RuntimeError as e:
                sys.stderr.write(f"stability_maps.py: {e}\n")
                return 1
            summary[name] = entry
            fig, axes = plt.subplots(len(rows), 3, figsize=(7.2, 1.25 * len(rows) + 0.5), squeeze=False)
            for r, (label, run, cls) in enumerate(rows):
                logc = np.log10(np.maximum(run["constraint"], 1e-17))
                axes[r][0].imshow(colour(run), interpolation="nearest")
                im = axes[r][1].imshow(logc, vmin=-16, vmax=0, cmap="viridis", interpolation="nearest")
                axes[r][2].imshow(cls, vmin=0, vmax=3, cmap=FATE_COLORS, interpolation="nearest")
                axes[r][0].set_ylabel(label, fontsize=7)
                for a in axes[r]:
                    a.set_xticks([])
                    a.set_yticks([])
            axes[0][0].set_title("colour", fontsize=8)
            axes[0][1].set_title("log10 |H|/p_t\u00b2", fontsize=8)
            axes[0][2].set_title("fate vs dopri5 1e-11", fontsize=8)
            fig.colorbar(im, ax=[a[1] for a in axes], fraction=0.05, pad=0.02).ax.tick_params(labelsize=6)
            fig.suptitle(f"{name}: {desc}\n(dark: agrees, red: differs, cyan: budget, magenta: failure)",
                         fontsize=7)
            fig.savefig(os.path.join(args.out, f"{name}.png"), dpi=80)
            plt.close(fig)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write("| regime | setting | fate differs | budget (3) | failure (4) | max constraint (fates 0, 2) "
                "| silent (fate 0/2, wrong fate or constraint > 1e-6) | escape error median / max (rad) | mean steps | s |\n"
                "|---|---|---|---|---|---|---|---|---|---|\n")
        for name, entry in summary.items():
            for label, s in entry["settings"].items():
                f.write(f"| {name} | {label} | {s['fate_differs']} / {s['pixels']} | {s['budget']} | {s['failure']} "
                        f"| {s['max_constraint_plausible']:.1e} | {s['silent']} ({s['silent_fate']} wrong fate) "
                        f"| {s['escape_error_median_rad']:.1e} / "
                        f"{s['escape_error_max_rad']:.1e} | {s['mean_steps']:.0f} | {s['seconds']} |\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
