#!/usr/bin/python3
"""Gyoto against bendray on the Kerr thin disk, at equal accuracy (docs/benchmarks.md,
"Against Gyoto").

Renders the scene of scenes/bench/kerr_disk.toml (one Kerr hole, a thin disk in its
equatorial plane, a pinhole camera) with Gyoto (Vincent, Paumard, Gourgoulhon & Perrin
2011, "GYOTO: a new general relativistic ray-tracing code", CQG 28, 225011) and with
bendray, and compares both with a very tight bendray reference on geometry: the point
where each pixel's ray meets the disk (Gyoto's ImpactCoords quantity, bendray's hit.x/y/z
AOVs) and which pixels hit the disk at all.

Matching the two cameras. bendray works in Cartesian Kerr-Schild coordinates, Gyoto's
KerrBL metric in Boyer-Lindquist ones. With bendray's metric (kernels/shared/kerr_schild.h)
the two are related by (checked here before anything runs: the pull-back of bendray's
metric is the Boyer-Lindquist one to rounding)
    x + i y = (r + i a) sin(theta) e^{i phi_KS},  z = r cos(theta),
    phi_KS = phi_BL + a / (r+ - r-) ln((r - r+) / (r - r-)),
    t_KS = t_BL + (a term in r only: irrelevant for a stationary scene),
in the mass's frame (z along its spin axis; bendray's Frame::fromAxis, Duff et al. 2017,
gives the x and y axes). The camera is put at the Boyer-Lindquist point of bendray's
camera, and bendray's tetrad (docs/conventions.md "Camera": a static observer, forward, up and right
projected and Gram-Schmidt-orthonormalized in the Kerr-Schild metric) is computed here and
handed to Gyoto in Boyer-Lindquist components as a FullySpecified observer, with
ScreenVector1 = -right, ScreenVector2 = -up, ScreenVector3 = forward and a Rectilinear
screen: Gyoto's pixel (i, j), 1-based, then looks along the direction of bendray's pixel
(i - 1, j - 1) (Gyoto's lib/Screen.C: x = -tan(fov/2) (2i - N - 1)/N, y = tan(fov/2)
(2j - N - 1)/N along screen vectors 1 and 2). The script checks this before rendering:
for sample pixels Gyoto's initial photon tangent (Screen::getRayCoord, through Gyoto's
Python module) against the one computed here, and the conserved E, L_z and Carter Q of
bendray's own ray (bendray trace --json) against it.

The disk: bendray's thin disk is the annulus inner <= rho <= outer of Cartesian radius rho
in the equatorial plane, where rho^2 = r^2 + a^2; Gyoto's ThinDisk is bounded in
Boyer-Lindquist r, so it gets InnerRadius = sqrt(inner^2 - a^2), OuterRadius likewise.
Gyoto's disk is optically thick (the first crossing counts, as bendray's opaque disk), and
its RMax (the radius beyond which an outgoing photon is given up) is outer + 5.

Accuracy is counted per pixel against the reference: pixels whose hit/miss differs
("flips"), hit points off by more than half a pixel (as seen from the camera), and the
median and p99 hit-point error; a bendray setting counts as at least as accurate as a Gyoto
run when none of these is larger. Gyoto locates the disk crossing by bisection in
coordinate time to GYOTO_T_TOL = 1e-4 (GyotoDefs.h, ThinDisk::Impact), bendray on the
curve to 1e-3 of its segment tolerance (render.accuracy pixels of footprint), so both have
a floor besides the integrator's; both are timed by their own clocks (Gyoto's "Raytraced
... in" line, bendray:seconds), which leave out loading and writing.

Usage: tools/gyoto_compare.py [--bendray PATH] [--out DIR] [--threads N] [--resolution N]
           [--runs N] [--bendray-configs TOL[/ACC],...] [--reference-tolerance T]
           [--gyoto INTEGRATOR[@TOL],...] [--check-only]
Gyoto's runs take minutes on two cores; run it on an otherwise idle machine. Missing
packages (gyoto-bin, python3-gyoto, python3-astropy; Debian) are installed with apt-get when
run as root, otherwise the script says what to install.
"""
import argparse
import datetime
import importlib
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
import tomllib

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ["gyoto-bin", "python3-gyoto", "python3-astropy"]


def ensure_dependencies():
    missing = shutil.which("gyoto") is None
    for module in ("gyoto.core", "astropy.io.fits", "OpenImageIO"):
        try:
            importlib.import_module(module)
        except ImportError:
            missing = True
    if not missing:
        return
    if os.geteuid() != 0:
        sys.exit(f"gyoto_compare: missing Gyoto or astropy; install them: apt-get install -y {' '.join(PACKAGES)}")
    print(f"installing {' '.join(PACKAGES)} ...", flush=True)
    subprocess.run(["apt-get", "install", "-y"] + PACKAGES, check=True, stdout=subprocess.DEVNULL)
    importlib.invalidate_caches()


# --- the scene --------------------------------------------------------------------------

def isco_radius(mass, spin):
    """Prograde ISCO (Bardeen, Press & Teukolsky 1972, eq. 2.21), as src/spacetime/orbits.h."""
    a = spin
    z1 = 1 + (1 - a * a) ** (1 / 3) * ((1 + a) ** (1 / 3) + (1 - a) ** (1 / 3))
    z2 = math.sqrt(3 * a * a + z1 * z1)
    return mass * (3 + z2 - math.sqrt((3 - z1) * (3 + z1 + 2 * z2)))


def load_scene(path):
    with open(path, "rb") as f:
        s = tomllib.load(f)
    masses = s["spacetime"]["masses"]
    disks = [o for o in s.get("objects", []) if o.get("type") == "disk"]
    if len(masses) != 1 or len(disks) != 1 or disks[0].get("shape", "thin") != "thin" or len(s["objects"]) != 1:
        sys.exit("gyoto_compare: the scene must hold one mass and one thin disk around it")
    m = masses[0]
    mass, spin = float(m.get("mass", 1.0)), float(m.get("spin", 0.0))
    if mass != 1.0:
        sys.exit("gyoto_compare: the comparison assumes mass = 1 (Gyoto's geometrical units)")
    cam = s["camera"]
    return {
        "width": int(s["render"]["width"]), "height": int(s["render"]["height"]),
        "position": np.array(cam["position"], float), "look_at": np.array(cam.get("look_at", [0, 0, 0]), float),
        "up": np.array(cam.get("up", [0, 1, 0]), float), "fov": float(cam["fov"]),
        "center": np.array(m.get("position", [0, 0, 0]), float), "axis": np.array(m.get("axis", [0, 1, 0]), float),
        "mass": mass, "spin": spin,
        # bendray's default inner edge: the ISCO at its Cartesian radius sqrt(r^2 + a^2).
        "inner": float(disks[0].get("inner", math.hypot(isco_radius(mass, spin), spin * mass))),
        "outer": float(disks[0].get("outer", 20.0)),
    }


class Frame:
    """bendray's Frame::fromAxis (Duff et al. 2017, "Building an Orthonormal Basis, Revisited")."""

    def __init__(self, axis):
        e3 = axis / np.linalg.norm(axis)
        sign = math.copysign(1.0, e3[2])
        a = -1.0 / (sign + e3[2])
        b = e3[0] * e3[1] * a
        self.e1 = np.array([1 + sign * e3[0] * e3[0] * a, sign * b, -sign * e3[0]])
        self.e2 = np.array([b, sign + e3[1] * e3[1] * a, -e3[1]])
        self.e3 = e3

    def to_local(self, v):
        return np.array([self.e1 @ v, self.e2 @ v, self.e3 @ v])

    def to_world(self, v):
        return self.e1 * v[0] + self.e2 * v[1] + self.e3 * v[2]


# --- Kerr in both coordinate systems (M = 1) --------------------------------------------

def ks_radius(x, a):
    w = x @ x - a * a
    return math.sqrt(0.5 * w + math.sqrt(0.25 * w * w + a * a * x[2] * x[2]))


def ks_metric(x, a):
    """bendray's g = eta + f l l (kernels/shared/kerr_schild.h), local frame, M = 1."""
    r = ks_radius(x, a)
    s = r * r + a * a
    f = 2 * r ** 3 / (r ** 4 + a * a * x[2] ** 2)
    l = np.array([1.0, (r * x[0] + a * x[1]) / s, (r * x[1] - a * x[0]) / s, x[2] / r])
    return np.diag([-1.0, 1, 1, 1]) + f * np.outer(l, l)


def bl_metric(r, th, a):
    sig = r * r + a * a * math.cos(th) ** 2
    delta = r * r - 2 * r + a * a
    s2 = math.sin(th) ** 2
    g = np.zeros((4, 4))
    g[0, 0] = -(1 - 2 * r / sig)
    g[0, 3] = g[3, 0] = -2 * a * r * s2 / sig
    g[1, 1] = sig / delta
    g[2, 2] = sig
    g[3, 3] = (r * r + a * a + 2 * a * a * r * s2 / sig) * s2
    return g


def phi_shift(r, a):
    """phi_KS - phi_BL at radius r (outside the horizon): the integral of a / Delta dr."""
    rp, rm = 1 + math.sqrt(1 - a * a), 1 - math.sqrt(1 - a * a)
    return a / (rp - rm) * math.log((r - rp) / (r - rm))


def ks_to_bl(x, a):
    r = ks_radius(x, a)
    th = math.acos(max(-1.0, min(1.0, x[2] / r)))
    c = complex(x[0], x[1]) / (complex(r, a) * math.sin(th))
    return r, th, math.atan2(c.imag, c.real) - phi_shift(r, a)


def bl_to_ks(r, th, ph, a):
    c = complex(r, a) * math.sin(th) * complex(math.cos(ph + phi_shift(r, a)), math.sin(ph + phi_shift(r, a)))
    return np.array([c.real, c.imag, r * math.cos(th)])


def jacobian(r, th, ph, a):
    """d(t, x, y, z)_KS / d(t, r, theta, phi)_BL."""
    delta = r * r - 2 * r + a * a
    pk = ph + phi_shift(r, a)
    x, y, _ = bl_to_ks(r, th, ph, a)
    J = np.zeros((4, 4))
    J[0, 0] = 1
    J[0, 1] = 2 * r / delta
    J[1, 1] = math.cos(pk) * math.sin(th) - a / delta * y
    J[1, 2] = (r * math.cos(pk) - a * math.sin(pk)) * math.cos(th)
    J[1, 3] = -y
    J[2, 1] = math.sin(pk) * math.sin(th) + a / delta * x
    J[2, 2] = (r * math.sin(pk) + a * math.cos(pk)) * math.cos(th)
    J[2, 3] = x
    J[3, 1] = math.cos(th)
    J[3, 2] = -r * math.sin(th)
    return J


def check_transform(a):
    worst = 0.0
    for r, th, ph in [(7.3, 1.1, 0.4), (3.1, 0.3, 2.0), (40.0, 1.5, -2.5), (100.0, 1.39, 1.57)]:
        J = jacobian(r, th, ph, a)
        g = J.T @ ks_metric(bl_to_ks(r, th, ph, a), a) @ J
        worst = max(worst, float(np.abs(g - bl_metric(r, th, a)).max() / np.abs(bl_metric(r, th, a)).max()))
        back = ks_to_bl(bl_to_ks(r, th, ph, a), a)
        worst = max(worst, abs(back[0] - r) / r, abs(back[1] - th), abs(math.remainder(back[2] - ph, 2 * math.pi)))
    if worst > 1e-9:
        sys.exit(f"gyoto_compare: Kerr-Schild <-> Boyer-Lindquist transform check failed ({worst:.3g})")
    return worst


# --- bendray's camera -------------------------------------------------------------------

class Camera:
    """docs/conventions.md "Camera", in the mass's local frame (the same tetrad as src/spacetime/observer.cpp)."""

    def __init__(self, sc):
        self.sc = sc
        a = sc["spin"]
        self.frame = Frame(sc["axis"])
        self.x = self.frame.to_local(sc["position"] - sc["center"])
        g = ks_metric(self.x, a)
        if g[0, 0] >= 0:
            sys.exit("gyoto_compare: the camera must be outside the ergoregion (a static observer)")
        self.g = g
        dot = lambda p, q: p @ g @ q
        u = np.array([1 / math.sqrt(-g[0, 0]), 0, 0, 0])
        proj = lambda d: np.concatenate([[0.0], d]) + dot(u, np.concatenate([[0.0], d])) * u
        norm = lambda v: v / math.sqrt(dot(v, v))
        f = sc["look_at"] - sc["position"]
        f /= np.linalg.norm(f)
        rgt = np.cross(f, sc["up"])
        rgt /= np.linalg.norm(rgt)
        true_up = np.cross(rgt, f)
        loc = self.frame.to_local
        ef = norm(proj(loc(f)))
        eu = proj(loc(true_up))
        eu = norm(eu - dot(eu, ef) * ef)
        er = proj(loc(rgt))
        er = norm(er - dot(er, ef) * ef - dot(er, eu) * eu)
        self.u, self.forward, self.up, self.right = u, ef, eu, er
        self.tan_half = math.tan(math.radians(sc["fov"]) / 2)
        self.bl = ks_to_bl(self.x, a)
        J = jacobian(*self.bl, a)
        self.to_bl = np.linalg.inv(J)  # KS components -> BL components

    def photon(self, i, j):
        """The arriving photon k = u - n (KS components, local frame) of pixel (i, j), 0-based."""
        w, h = self.sc["width"], self.sc["height"]
        uu = 2 * (i + 0.5) / w - 1
        vv = 1 - 2 * (j + 0.5) / h
        n = np.array([uu * self.tan_half * w / h, vv * self.tan_half, 1.0])
        n /= np.linalg.norm(n)
        return self.u - (n[0] * self.right + n[1] * self.up + n[2] * self.forward)

    def pixel_angle(self):
        return 2 * math.atan(self.tan_half / self.sc["height"])


def conserved(x_local, k, a):
    """E, L_z, Carter Q of the backward-traced momentum p = -k_lowered, as bendray trace reports them."""
    p = -(ks_metric(x_local, a) @ k)
    xs, ps = x_local, p[1:]
    r = ks_radius(xs, a)
    cos_t = xs[2] / r
    sin2 = 1 - cos_t * cos_t
    p_theta = cos_t / math.sqrt(sin2) * (xs[0] * ps[0] + xs[1] * ps[1]) - r * math.sqrt(sin2) * ps[2]
    lz = xs[0] * ps[1] - xs[1] * ps[0]
    e = p[0]
    return e, -lz, p_theta ** 2 + cos_t ** 2 * (lz * lz / sin2 - a * a * e * e)


# --- Gyoto --------------------------------------------------------------------------------

GYOTO_INTEGRATORS = {"rkf78": "runge_kutta_fehlberg78", "dopri5": "runge_kutta_dopri5",
                     "cashkarp54": "runge_kutta_cash_karp54", "Legacy": "Legacy"}


def parse_gyoto_config(text):
    """'rkf78' (Gyoto's default integrator) or 'NAME@TOL' (AbsTol = RelTol = TOL)."""
    name, _, tol = text.partition("@")
    if name not in GYOTO_INTEGRATORS:
        sys.exit(f"gyoto_compare: unknown Gyoto integrator {name!r} (one of {', '.join(GYOTO_INTEGRATORS)})")
    return name, (float(tol) if tol else None)


def gyoto_xml(cam, sc, resolution, threads, integrator="rkf78", tolerance=None):
    a = sc["spin"]
    r, th, ph = cam.bl
    vec = lambda v: " ".join(f"{c:.17g}" for c in cam.to_bl @ v)
    rin = math.sqrt(sc["inner"] ** 2 - a * a)
    rout = math.sqrt(sc["outer"] ** 2 - a * a)
    tol = f"  <Integrator>{GYOTO_INTEGRATORS[integrator]}</Integrator>\n"
    if tolerance is not None:
        tol += f"  <AbsTol> {tolerance:g} </AbsTol>\n  <RelTol> {tolerance:g} </RelTol>\n"
    return f"""<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- written by tools/gyoto_compare.py: bendray's {os.path.basename(sc['file'])} for Gyoto -->
<Scenery>
  <Metric kind="KerrBL">
    <Spin> {a:.17g} </Spin>
  </Metric>
  <Screen>
    <Position> 1000 {r:.17g} {th:.17g} {ph:.17g} </Position>
    <Time unit="geometrical_time"> 1000 </Time>
    <FieldOfView> {math.radians(sc['fov']):.17g} </FieldOfView>
    <Resolution> {resolution} </Resolution>
    <AngleKind>Rectilinear</AngleKind>
    <ObserverKind>FullySpecified</ObserverKind>
    <FourVelocity> {vec(cam.u)} </FourVelocity>
    <ScreenVector1> {vec(-cam.right)} </ScreenVector1>
    <ScreenVector2> {vec(-cam.up)} </ScreenVector2>
    <ScreenVector3> {vec(cam.forward)} </ScreenVector3>
  </Screen>
  <Astrobj kind="ThinDisk">
    <InnerRadius> {rin:.17g} </InnerRadius>
    <OuterRadius> {rout:.17g} </OuterRadius>
    <OpticallyThick/>
    <RMax> {sc['outer'] + 5:g} </RMax>
  </Astrobj>
  <MinimumTime> -1e9 </MinimumTime>
  <NThreads> {threads} </NThreads>
  <Quantities> ImpactCoords </Quantities>
{tol}</Scenery>
"""


def check_gyoto_camera(xml_path, cam, bendray, scene_file, samples):
    """Gyoto's initial photons against the camera computed here, and bendray's (E, Lz, Q) against both."""
    import gyoto.core
    import gyoto.std  # noqa: F401  (registers KerrBL and ThinDisk)
    a = cam.sc["spin"]
    screen = gyoto.core.Factory(xml_path).scenery().screen()
    worst_dir, worst_elq = 0.0, 0.0
    for i, j in samples:
        coord = np.zeros(8)
        screen.getRayCoord(i + 1, j + 1, coord)
        if abs(coord[1] - cam.bl[0]) > 1e-9 * cam.bl[0] or abs(coord[2] - cam.bl[1]) > 1e-12:
            sys.exit(f"gyoto_compare: Gyoto put the camera at r={coord[1]}, theta={coord[2]}, not {cam.bl}")
        k_gyoto = jacobian(coord[1], coord[2], coord[3], a) @ coord[4:8]  # to KS components
        k_here = cam.photon(i, j)
        worst_dir = max(worst_dir, float(np.abs(k_gyoto - k_here).max() / np.abs(k_here).max()))
        w, h = cam.sc["width"], cam.sc["height"]
        out = subprocess.run([bendray, "trace", scene_file, "--pixel", f"{i},{j}", "--json", "--set",
                              f"render.width={w}", "--set", f"render.height={h}"],
                             check=True, capture_output=True, text=True).stdout
        t = json.loads(out)
        e, lz, q = conserved(cam.x, k_here, a)
        worst_elq = max(worst_elq, abs(t["E"] - e) / abs(e), abs(t["Lz"] - lz) / max(1.0, abs(lz)),
                        abs(t["Q"] - q) / max(1.0, abs(q)))
    return worst_dir, worst_elq


def run_gyoto(xml_path, fits_path, threads, written_xml=None):
    if os.path.exists(fits_path):
        os.remove(fits_path)
    t0 = time.monotonic()
    cmd = ["gyoto", f"-T{threads}"] + ([f"-X{written_xml}"] if written_xml else []) + [xml_path, fits_path]
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        sys.exit(f"gyoto_compare: gyoto failed:\n{p.stdout}\n{p.stderr}")
    m = re.search(r"Raytraced\s+(\d+)\s+photons in\s+([0-9.eE+-]+)s", p.stdout + p.stderr)
    return {"wall_seconds": wall, "raytrace_seconds": float(m.group(2)) if m else None,
            "photons": int(m.group(1)) if m else None}


def read_gyoto(fits_path, cam):
    """Hit mask and world hit points from Gyoto's ImpactCoords ([j, i, 16]: emitter then photon 8-coordinates)."""
    from astropy.io import fits
    with fits.open(fits_path) as h:
        data = next(x.data for x in h if x.data is not None and x.data.ndim == 3 and x.data.shape[-1] == 16)
    data = np.asarray(data, float)
    hit = data[..., 1] < 1e300  # the emitter part is DBL_MAX where the disk was not hit
    pts = np.zeros(data.shape[:2] + (3,))
    a = cam.sc["spin"]
    for j, i in zip(*np.nonzero(hit)):
        r, th, ph = data[j, i, 9:12]
        pts[j, i] = cam.frame.to_world(bl_to_ks(r, th, ph, a)) + cam.sc["center"]
    return hit, pts


# --- bendray ------------------------------------------------------------------------------

def run_bendray(bendray, scene_file, overrides, exr, threads, resolution):
    import OpenImageIO as oiio
    cmd = [bendray, "render", scene_file, "-o", exr, "--quiet", "--threads", str(threads),
           "--width", str(resolution), "--height", str(resolution)]
    for o in overrides:
        cmd += ["--set", o]
    t0 = time.monotonic()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    inp = oiio.ImageInput.open(exr)
    spec = inp.spec()
    pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
    inp.close()
    ch = lambda name: np.asarray(pixels[..., spec.channelindex(name)], float)
    meta = {x.name: x.value for x in spec.extra_attribs if x.name.startswith("bendray:")}
    return {"fate": ch("fate").astype(int), "hit": np.stack([ch("hit.x"), ch("hit.y"), ch("hit.z")], -1),
            "seconds": float(meta["bendray:seconds"]), "steps": int(meta["bendray:steps"]), "wall_seconds": wall}


# --- comparison ---------------------------------------------------------------------------

GROSS_PX = 0.5  # a hit point further than this from the reference's counts as a wrong pixel


def stats(v):
    if v.size == 0:
        return {"mean": None, "p50": None, "p99": None, "max": None}
    s = np.sort(v)
    rank = lambda p: s[min(s.size - 1, max(0, math.ceil(p / 100 * s.size) - 1))]  # nearest rank
    return {"mean": float(s.mean()), "p50": float(rank(50)), "p99": float(rank(99)), "max": float(s[-1])}


def compare(ref_hit, ref_pts, hit, pts, cam):
    """Against the reference: pixels whose hit/miss differs ("flips"), and over pixels that hit
    in both the hit point's error, as a distance (M) and as the angle it subtends at the camera
    (pixels, as bendray compare's hit-point error); "gross": hit points off by > GROSS_PX."""
    both = ref_hit & hit
    d = np.linalg.norm(pts[both] - ref_pts[both], axis=-1)
    c = cam.sc["position"]
    va, vb = pts[both] - c, ref_pts[both] - c
    ang = np.arctan2(np.linalg.norm(np.cross(va, vb), axis=-1), np.sum(va * vb, axis=-1)) / cam.pixel_angle()
    flips = int((ref_hit != hit).sum())
    gross = int((ang > GROSS_PX).sum())
    return {"hit_pixels": int(hit.sum()), "flips": flips, "gross": gross, "wrong_pixels": flips + gross,
            "distance_M": stats(d), "angle_px": stats(ang)}


def as_accurate(b, g):
    """bendray's render b at least as accurate as Gyoto's g: median and p99 hit-point errors and
    wrong pixels (hit/miss flipped, or hit point off by more than GROSS_PX) all no larger."""
    return (b["angle_px"]["p50"] <= g["angle_px"]["p50"] and b["angle_px"]["p99"] <= g["angle_px"]["p99"]
            and b["wrong_pixels"] <= g["wrong_pixels"])


def parse_bendray_config(text):
    """'TOL' (integrator.tolerance) or 'TOL/ACC' (and render.accuracy, pixels)."""
    tol, _, acc = text.partition("/")
    overrides = [f"integrator.tolerance={float(tol)}"] + ([f"render.accuracy={float(acc)}"] if acc else [])
    return {"name": text, "tolerance": float(tol), "accuracy": float(acc) if acc else None, "overrides": overrides}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bendray", default=os.path.join(ROOT, "build/release/bendray"))
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes/bench/kerr_disk.toml"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out/gyoto_compare"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--resolution", type=int, default=0, help="square image side (default: the scene's)")
    ap.add_argument("--bendray-configs", default="1e-6,1e-8,1e-10,3e-6/0.001,1e-6/0.001,1e-7/0.001,1e-8/0.001",
                    help="bendray settings: TOL (integrator.tolerance) or TOL/ACC (and render.accuracy)")
    ap.add_argument("--reference-tolerance", type=float, default=1e-12)
    ap.add_argument("--reference-segment-tolerance", type=float, default=1e-6)
    ap.add_argument("--gyoto", default="rkf78,rkf78@1e-9,Legacy",
                    help="Gyoto configurations: integrator (rkf78 = Gyoto's default runge_kutta_fehlberg78, "
                         "dopri5, cashkarp54, Legacy), optionally @TOL for AbsTol = RelTol = TOL")
    ap.add_argument("--runs", type=int, default=3,
                    help="rounds of timed renders, every configuration once a round, interleaved (medians)")
    ap.add_argument("--check-only", action="store_true", help="set up and check the cameras, render nothing")
    args = ap.parse_args()

    ensure_dependencies()
    sc = load_scene(args.scene)
    sc["file"] = args.scene
    res = args.resolution or sc["width"]
    if sc["width"] != sc["height"]:
        sys.exit("gyoto_compare: Gyoto's screen is square; the scene must be too")
    sc["width"] = sc["height"] = res
    os.makedirs(args.out, exist_ok=True)
    transform_error = check_transform(sc["spin"])
    cam = Camera(sc)
    result = {"date": str(datetime.date.today()), "machine": platform.processor() or platform.machine(),
              "threads": args.threads, "resolution": res, "scene": os.path.relpath(args.scene, ROOT),
              "camera_bl": cam.bl, "transform_check": transform_error, "gross_px": GROSS_PX,
              "gyoto_version": subprocess.run(["gyoto", "--version"], capture_output=True,
                                              text=True).stdout.strip().splitlines()[0]}
    try:
        with open("/proc/cpuinfo") as f:
            result["machine"] = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass

    gyoto = []
    for config in args.gyoto.split(","):
        integrator, tolerance = parse_gyoto_config(config)
        name = "gyoto_" + config.replace("@", "_tol")
        xml = os.path.join(args.out, name + ".xml")
        with open(xml, "w") as f:
            f.write(gyoto_xml(cam, sc, res, args.threads, integrator, tolerance))
        gyoto.append({"name": name, "config": config, "xml": xml, "fits": os.path.join(args.out, name + ".fits"),
                      "times": [], "walls": []})
    bendray = [dict(parse_bendray_config(c), times=[], walls=[]) for c in args.bendray_configs.split(",")]
    for b in bendray:
        b["exr"] = os.path.join(args.out, "bendray_" + b["name"].replace("/", "_acc") + ".exr")

    samples = [(0, 0), (res - 1, 0), (0, res - 1), (res // 2, res // 2), (res // 3, 2 * res // 3), (res - 1, res // 4)]
    dir_err, elq_err = check_gyoto_camera(gyoto[0]["xml"], cam, args.bendray, args.scene, samples)
    result["camera_check"] = {"gyoto_photon_vs_here": dir_err, "bendray_ELQ_vs_here": elq_err}
    print(f"camera: BL (r, theta, phi) = {cam.bl}; Gyoto photons vs here {dir_err:.2e}, "
          f"bendray E/Lz/Q vs here {elq_err:.2e}", flush=True)
    if dir_err > 1e-9 or elq_err > 1e-7:
        sys.exit("gyoto_compare: the cameras do not match")
    if args.check_only:
        print(json.dumps(result, indent=1))
        return

    print(f"bendray reference: tolerance {args.reference_tolerance:g}, segment tolerance "
          f"{args.reference_segment_tolerance:g} ...", flush=True)
    ref = run_bendray(args.bendray, args.scene, [f"integrator.tolerance={args.reference_tolerance}",
                                                  f"integrator.segment_tolerance={args.reference_segment_tolerance}"],
                      os.path.join(args.out, "bendray_reference.exr"), args.threads, res)
    ref_hit = ref["fate"] == 2
    result["reference"] = {"tolerance": args.reference_tolerance, "segment_tolerance": args.reference_segment_tolerance,
                           "seconds": ref["seconds"], "steps": ref["steps"], "hit_pixels": int(ref_hit.sum())}

    # Timed rounds, every configuration once a round (the machine's load drifts; interleaving
    # lets every configuration see the same drift), accuracy from the last round's output.
    for k in range(args.runs):
        for g in gyoto:
            t = run_gyoto(g["xml"], g["fits"], args.threads, os.path.join(args.out, g["name"] + ".used.xml") if k == 0 else None)
            g["times"].append(t["raytrace_seconds"])
            g["walls"].append(t["wall_seconds"])
            g["photons"] = t["photons"]
            print(f"round {k + 1}: gyoto {g['config']}: {t['raytrace_seconds']:.2f} s", flush=True)
        for b in bendray:
            out = run_bendray(args.bendray, args.scene, b["overrides"], b["exr"], args.threads, res)
            b["times"].append(out["seconds"])
            b["walls"].append(out["wall_seconds"])
            b["steps"] = out["steps"]
            b["last"] = out
            print(f"round {k + 1}: bendray {b['name']}: {out['seconds']:.2f} s", flush=True)

    median = lambda xs: sorted(xs)[len(xs) // 2]
    result["gyoto"] = []
    for g in gyoto:
        hit, pts = read_gyoto(g["fits"], cam)
        result["gyoto"].append({"name": g["name"], "config": g["config"], "raytrace_seconds": median(g["times"]),
                                "raytrace_seconds_all": g["times"], "wall_seconds": median(g["walls"]),
                                "photons": g["photons"], **compare(ref_hit, ref["hit"], hit, pts, cam)})
    result["bendray"] = []
    for b in bendray:
        last = b.pop("last")
        result["bendray"].append({"name": b["name"], "tolerance": b["tolerance"], "accuracy": b["accuracy"],
                                  "seconds": median(b["times"]), "seconds_all": b["times"],
                                  "wall_seconds": median(b["walls"]), "steps": b["steps"],
                                  **compare(ref_hit, ref["hit"], last["fate"] == 2, last["hit"], cam)})
    # Equal accuracy: the fastest bendray setting at least as accurate as each Gyoto run.
    for g in result["gyoto"]:
        ok = [b for b in result["bendray"] if as_accurate(b, g)]
        if ok:
            best = min(ok, key=lambda b: b["seconds"])
            g["equal_accuracy"] = {"bendray": best["name"], "bendray_seconds": best["seconds"],
                                   "speedup": g["raytrace_seconds"] / best["seconds"],
                                   "speedup_min": min(g["raytrace_seconds_all"]) / min(best["seconds_all"])}
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(result, f, indent=1)
    print(f"\nwritten {os.path.join(args.out, 'results.json')}")
    print("| renderer, settings | seconds (median, min) | hit pixels | flips | off > 0.5 px | hit-point error p50 / p99 / max, px |")
    print("|---|---|---|---|---|---|")
    row = lambda name, sec, e: (f"| {name} | {sec[0]:.2f}, {sec[1]:.2f} | {e['hit_pixels']} | {e['flips']} | {e['gross']} | "
                                f"{e['angle_px']['p50']:.2e} / {e['angle_px']['p99']:.2e} / {e['angle_px']['max']:.2e} |")
    for g in result["gyoto"]:
        print(row(f"Gyoto {g['config']}", (g["raytrace_seconds"], min(g["raytrace_seconds_all"])), g))
    for b in result["bendray"]:
        print(row(f"bendray {b['name']}", (b["seconds"], min(b["seconds_all"])), b))
    for g in result["gyoto"]:
        if "equal_accuracy" in g:
            q = g["equal_accuracy"]
            print(f"Gyoto {g['config']}: bendray {q['bendray']} is at least as accurate and "
                  f"{q['speedup']:.1f}x faster (Gyoto's ray-tracing time against bendray:seconds; medians; "
                  f"{q['speedup_min']:.1f}x from the fastest runs)")
        else:
            print(f"Gyoto {g['config']}: no bendray setting tried is as accurate")


if __name__ == "__main__":
    main()
