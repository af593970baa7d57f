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

--emission: the light of the disk (docs/physics.md "Against Gyoto: redshift and Page-Thorne
flux"). The scene's disk is a page_thorne material (default scenes/bench/kerr_disk_page_thorne.toml)
and Gyoto's astrobj a PageThorneDisk (the same radii, optically thick) asked for the quantities
Redshift and User4; bendray renders the scene once with its own settings (or with the
overrides of --bendray-set; on the CPU, or with --backend vulkan), and per pixel where
both hit the disk, g (bendray's redshift channel against Gyoto's Redshift) and the bolometric
intensity (bendray's red channel divided by color[0] x emission against Gyoto's User4) are
compared as relative differences, against median <= 1e-4 and p99 <= 1e-3 (exit status 1 past
either, for any Gyoto configuration). What the two quantities are, from Gyoto 1.4.4's
lib/PageThorneDisk.C (PageThorneDisk::processHitQuantities, ::bolometricEmission):
  * Redshift = 1 / (-k.u_em), k Gyoto's photon tangent at the hit (ThinDisk::Impact: the
    equatorial crossing found by bisection in coordinate time to GYOTO_T_TOL = 1e-4), u_em the
    4-velocity of ThinDisk::getVelocity, the metric's circular (prograde, Keplerian) orbit.
    Gyoto's photon starts normalised to -k.u_obs = 1 for the observer its Screen is given
    (processHitQuantities: "freqObs ... always 1"); here that observer is FullySpecified with
    FourVelocity = bendray's camera 4-velocity u = d_t / sqrt(-g_tt), the static observer, in
    Boyer-Lindquist components, and the script checks -k.u_obs = 1 on Gyoto's initial photons
    before rendering. So Redshift = (k.u_obs)/(k.u_em) = nu_obs / nu_em, bendray's
    g = (p.u_obs)/(p.u_em) of docs/physics.md "Redshift" with the same two observers. Both
    need the static camera: a scene with camera.observer or camera.velocity is refused.
  * User4 = I_em g^4 (the transmission is 1 up to the first, optically thick, crossing), with
    I_em = ff / (4 pi^2 x^2), x = sqrt(r), M = 1, and
    ff = 3/2 [x - x0 - 3/2 a ln(x/x0) - sum_i 3 (x_i - a)^2 / (x_i (x_i - x_j)(x_i - x_k))
              ln((x - x_i)/(x0 - x_i))] / (x^2 (x^3 - 3x + 2a)),
    x0 = sqrt(r_isco), x_i the roots of x^3 - 3x + 2a = 0: ff is Page & Thorne's f (Page &
    Thorne 1974, ApJ 191, 499, eq. 15n) in units M = 1, and with e^{nu+psi+mu} = r in the
    equatorial plane their eq. 11b is F = Mdot f / (4 pi r), so I_em = F / pi at Mdot = 1,
    isotropic emission (Gyoto's comment: "the cgs value of I is c^6/G^2*Mdot/M^2 * Iem").
    bendray's page_thorne pixel is color x emission x g^4 F / pi with F = f / (4 pi r) in
    units of Mdot c^2 / M^2 at Mdot = 1 (kernels/shared/emission.h pageThorneFlux,
    docs/physics.md "Intensities"): for M = 1 and G = c = 1 that is Gyoto's c^6 Mdot / (G^2 M^2).
    The conventions are the same, so the comparison takes no fitted constant: the red
    channel over color[0] x emission is User4 exactly when both are right. The script checks
    this reading of User4 on Gyoto's own output: User4 = Redshift^4 F(r) / pi at Gyoto's hit
    radius (ImpactCoords), F from page_thorne_flux here, to 1e-12 (else it stops).
  Gyoto's x0 is always the ISCO of the metric's spin (PageThorneDisk::updateSpin), bendray's
  the disk's inner edge, and Gyoto's flux is that of prograde orbits; a scene whose disk starts
  elsewhere or is retrograde is refused. --gyoto-spin-offset D gives Gyoto's metric the spin
  a + D (the camera checks still use a), a Gyoto wrong on purpose: the ctest
  Gyoto.AWrongSpinFailsTheEmissionCheck shows that D = 0.01 fails the limits.

Usage: tools/gyoto_compare.py [--bendray PATH] [--scene FILE] [--out DIR] [--threads N]
           [--resolution N] [--runs N] [--bendray-configs TOL[/ACC],...]
           [--reference-tolerance T] [--gyoto INTEGRATOR[@TOL],...] [--check-only]
       tools/gyoto_compare.py --emission [--scene FILE] [--resolution N] [--gyoto ...]
           [--bendray-set KEY=VALUE ...] [--backend cpu|vulkan] [--gyoto-spin-offset D]
           [--check-only]
Gyoto's runs take minutes on two cores; run it on an otherwise idle machine. Missing
packages (gyoto-bin, python3-gyoto, python3-astropy; Debian) are installed with apt-get when
run as root, otherwise (or with --no-install, as the ctests run it) the script says what to
install and exits with status 1.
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


def ensure_dependencies(install=True):
    missing = shutil.which("gyoto") is None
    for module in ("gyoto.core", "astropy.io.fits", "OpenImageIO"):
        try:
            importlib.import_module(module)
        except ImportError:
            missing = True
    if not missing:
        return
    if not install or os.geteuid() != 0:
        sys.exit(f"gyoto_compare: missing Gyoto or astropy; install them: apt-get install -y {' '.join(PACKAGES)}"
                 " (tools/setup.sh does)")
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
    disk = disks[0]
    material = next((m for m in s.get("materials", []) if m.get("name") == disk.get("material")), {})
    return {
        "width": int(s["render"]["width"]), "height": int(s["render"]["height"]),
        "position": np.array(cam["position"], float), "look_at": np.array(cam.get("look_at", [0, 0, 0]), float),
        "up": np.array(cam.get("up", [0, 1, 0]), float), "fov": float(cam["fov"]),
        "center": np.array(m.get("position", [0, 0, 0]), float), "axis": np.array(m.get("axis", [0, 1, 0]), float),
        "mass": mass, "spin": spin,
        # bendray's default inner edge: the ISCO at its Cartesian radius sqrt(r^2 + a^2).
        "inner": float(disks[0].get("inner", math.hypot(isco_radius(mass, spin), spin * mass))),
        "outer": float(disks[0].get("outer", 20.0)),
        "orbit": disk.get("orbit", "prograde"),
        "observer": cam.get("observer", "static"), "velocity": [float(v) for v in cam.get("velocity", [0, 0, 0])],
        "material": {"type": material.get("type", "diffuse"), "emission": float(material.get("emission", 1.0)),
                     "color": [float(c) for c in material.get("color", [1, 1, 1])]},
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


def gyoto_xml(cam, sc, resolution, threads, integrator="rkf78", tolerance=None, astrobj="ThinDisk",
              quantities="ImpactCoords", spin_offset=0.0):
    """Gyoto's scene for bendray's: the camera, the disk (astrobj ThinDisk, or PageThorneDisk for
    --emission), the quantities asked for; spin_offset (--gyoto-spin-offset) gives Gyoto's metric a
    wrong spin on purpose, leaving the camera where the true spin puts it."""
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
    <Spin> {a + spin_offset:.17g} </Spin>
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
  <Astrobj kind="{astrobj}">
    <InnerRadius> {rin:.17g} </InnerRadius>
    <OuterRadius> {rout:.17g} </OuterRadius>
    <OpticallyThick/>
    <RMax> {sc['outer'] + 5:g} </RMax>
  </Astrobj>
  <MinimumTime> -1e9 </MinimumTime>
  <NThreads> {threads} </NThreads>
  <Quantities> {quantities} </Quantities>
{tol}</Scenery>
"""


def check_gyoto_camera(xml_path, cam, bendray, scene_file, samples):
    """Gyoto's initial photons against the camera computed here, bendray's (E, Lz, Q) against both,
    and the energy -k.u_obs that Gyoto's photon has for the observer handed to it (1: Gyoto's
    Redshift, 1 / (-k.u_em) at the hit, is then nu_obs / nu_em for that observer)."""
    import gyoto.core
    import gyoto.std  # noqa: F401  (registers KerrBL and ThinDisk)
    a = cam.sc["spin"]
    screen = gyoto.core.Factory(xml_path).scenery().screen()
    worst_dir, worst_elq, worst_energy = 0.0, 0.0, 0.0
    u_bl = cam.to_bl @ cam.u
    for i, j in samples:
        coord = np.zeros(8)
        screen.getRayCoord(i + 1, j + 1, coord)
        if abs(coord[1] - cam.bl[0]) > 1e-9 * cam.bl[0] or abs(coord[2] - cam.bl[1]) > 1e-12:
            sys.exit(f"gyoto_compare: Gyoto put the camera at r={coord[1]}, theta={coord[2]}, not {cam.bl}")
        k_gyoto = jacobian(coord[1], coord[2], coord[3], a) @ coord[4:8]  # to KS components
        energy = -(coord[4:8] @ bl_metric(coord[1], coord[2], a) @ u_bl)
        worst_energy = max(worst_energy, abs(energy - 1))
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
    return worst_dir, worst_elq, worst_energy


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


def impact_coords_hdu(hdus):
    """Gyoto's ImpactCoords extension ([j, i, 16]), by its name: a primary HDU of other
    quantities at a 16-pixel resolution has the same shape."""
    for x in hdus:
        if x.header.get("EXTNAME", "").strip() == "Gyoto Impact Coordinates":
            return np.asarray(x.data, float)
    sys.exit("gyoto_compare: Gyoto's output has no ImpactCoords extension")


def read_gyoto(fits_path, cam):
    """Hit mask and world hit points from Gyoto's ImpactCoords ([j, i, 16]: emitter then photon 8-coordinates)."""
    from astropy.io import fits
    with fits.open(fits_path) as h:
        data = impact_coords_hdu(h)
    hit = data[..., 1] < 1e300  # the emitter part is DBL_MAX where the disk was not hit
    pts = np.zeros(data.shape[:2] + (3,))
    a = cam.sc["spin"]
    for j, i in zip(*np.nonzero(hit)):
        r, th, ph = data[j, i, 9:12]
        pts[j, i] = cam.frame.to_world(bl_to_ks(r, th, ph, a)) + cam.sc["center"]
    return hit, pts


# --- bendray ------------------------------------------------------------------------------

def run_bendray(bendray, scene_file, overrides, exr, threads, resolution, backend="cpu"):
    import OpenImageIO as oiio
    cmd = [bendray, "render", scene_file, "-o", exr, "--quiet", "--threads", str(threads),
           "--width", str(resolution), "--height", str(resolution)] + (["--backend", backend] if backend != "cpu" else [])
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
    extra = {n: ch(n) for n in ("R", "G", "B", "redshift", "disk.r") if n in spec.channelnames}
    return {**extra, "fate": ch("fate").astype(int), "hit": np.stack([ch("hit.x"), ch("hit.y"), ch("hit.z")], -1),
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


# --- light from matter (--emission) ---------------------------------------------------------

# The contract (docs/physics.md "Against Gyoto: redshift and Page-Thorne flux"): median and
# p99 relative difference of g and of the bolometric intensity, pixels where both hit the disk.
EMISSION_LIMITS = {"p50": 1e-4, "p99": 1e-3}
EMISSION_QUANTITIES = "Redshift User4 ImpactCoords"


def check_emission_scene(sc):
    """Refuses a scene whose emission Gyoto's PageThorneDisk would not reproduce, naming the key."""
    where = os.path.relpath(sc["file"], ROOT)
    if where.startswith(".."):
        where = sc["file"]
    fail = lambda key, why: sys.exit(f"gyoto_compare: {where}: {key}: {why}")
    if sc["material"]["type"] != "page_thorne":
        fail("materials.type", f"--emission needs the disk's material to be page_thorne (Gyoto's "
             f"PageThorneDisk), found {sc['material']['type']!r}")
    if sc["material"]["color"][0] <= 0 or sc["material"]["emission"] <= 0:
        fail("materials.color", "--emission reads the red channel: color[0] and emission must be > 0")
    if sc["orbit"] != "prograde":
        fail("objects.orbit", "Gyoto's PageThorneDisk takes the flux of prograde orbits of the metric's "
             "spin; --emission compares prograde disks only")
    if sc["observer"] != "static" or any(v != 0 for v in sc["velocity"]):
        fail("camera.observer", "--emission hands Gyoto bendray's static-observer tetrad; the camera must "
             "be static (no camera.observer, camera.velocity zero)")
    isco = math.hypot(isco_radius(sc["mass"], sc["spin"]), sc["spin"] * sc["mass"])
    if abs(sc["inner"] - isco) > 1e-9 * isco:
        fail("objects.inner", f"Gyoto's PageThorneDisk has its zero-torque radius at the ISCO whatever "
             f"its InnerRadius; --emission needs the disk's inner edge there (Cartesian {isco:.17g}, the "
             f"default), found {sc['inner']:.17g}")


def page_thorne_flux(r, a):
    """F = f / (4 pi r) at Boyer-Lindquist r, M = Mdot = 1, prograde, zero torque at the ISCO
    (Page & Thorne 1974, eqs. 11b and 15n): to read Gyoto's User4 with, independently of both."""
    x, x0 = math.sqrt(r), math.sqrt(isco_radius(1.0, a))
    t = math.acos(a) / 3
    xs = [2 * math.cos(t - math.pi / 3), 2 * math.cos(t + math.pi / 3), -2 * math.cos(t)]
    b = x - x0 - 1.5 * a * math.log(x / x0)
    for i in range(3):
        xi, xj, xk = xs[i], xs[(i + 1) % 3], xs[(i + 2) % 3]
        if abs(xi) > 1e-12:
            b -= 3 * (xi - a) ** 2 / (xi * (xi - xj) * (xi - xk)) * math.log((x - xi) / (x0 - xi))
    return 1.5 * b / (x * x * (x ** 3 - 3 * x + 2 * a)) / (4 * math.pi * r)


def check_gyoto_user4(q, a):
    """The largest |User4 / (g^4 F(r) / pi) - 1| over Gyoto's disk pixels, g its Redshift and r its
    hit radius: 0 to rounding when User4 is what the docstring says it is."""
    impact = q["ImpactCoords"]
    worst = 0.0
    for j, i in zip(*np.nonzero(impact[..., 1] < 1e300)):
        expected = q["Redshift"][j, i] ** 4 * page_thorne_flux(impact[j, i, 1], a) / math.pi
        if expected > 0:
            worst = max(worst, abs(q["User4"][j, i] / expected - 1))
    return worst


def read_gyoto_quantities(fits_path):
    """Gyoto's quantities by name (the primary HDU's QUANT_k planes, [j, i]) and its ImpactCoords."""
    from astropy.io import fits
    with fits.open(fits_path) as h:
        head, cube = h[0].header, np.asarray(h[0].data, float)
        if cube.ndim == 2:
            cube = cube[None]
        names = [head[f"QUANT_{k + 1}"].strip() for k in range(cube.shape[0])]
        out = dict(zip(names, cube))
        out["ImpactCoords"] = impact_coords_hdu(h)
    return out


def relative(b, g):
    """|b / g - 1| where g != 0; where g == 0, 0 if b == 0 too, else infinite."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.abs(b / g - 1)
    return np.where(g != 0, r, np.where(b == 0, 0.0, np.inf))


def compare_emission(b, q, sc, gyoto_spin):
    """Per pixel, where both hit the disk: g (bendray's redshift channel against Gyoto's Redshift)
    and the bolometric intensity (bendray's red channel over color[0] x emission against Gyoto's
    User4), as relative differences; and the hit radius (disk.r against Gyoto's r at the hit).
    A diagnostic besides: the intensity against Gyoto's Redshift^4 F(r') / pi with r' the radius
    where Gyoto's photon, followed from its hit along its own tangent, meets the plane."""
    impact = q["ImpactCoords"]
    hit_g = impact[..., 1] < 1e300  # DBL_MAX where the disk was not hit
    hit_b = b["fate"] == 2  # Fate::Hit
    both = hit_b & hit_g
    scale = sc["material"]["color"][0] * sc["material"]["emission"]
    g_b, g_g = b["redshift"][both], q["Redshift"][both]
    i_b, i_g = b["R"][both] / scale, q["User4"][both]
    dg, di = relative(g_b, g_g), relative(i_b, i_g)
    dr = np.abs(b["disk.r"][both] - impact[..., 1][both])
    # How far off the equatorial plane Gyoto's hit lies (r |cos theta| of its photon there): its
    # bisection in coordinate time stops at GYOTO_T_TOL, whatever the integrator's tolerance.
    height = np.abs(impact[..., 9][both] * np.cos(impact[..., 10][both]))
    ph = impact[..., 8:][both]  # t, r, theta, phi and their derivatives
    r_plane = ph[:, 1] - ph[:, 5] * (ph[:, 2] - math.pi / 2) / ph[:, 6]
    i_plane = np.array([gg ** 4 * page_thorne_flux(r, gyoto_spin) / math.pi if r > isco_radius(1.0, gyoto_spin) else 0.0
                        for gg, r in zip(g_g, r_plane)])
    di_plane = relative(i_b, i_plane)
    worst = int(np.argmax(di)) if di.size else None
    jj, ii = np.nonzero(both)
    out = {"hit_bendray": int(hit_b.sum()), "hit_gyoto": int(hit_g.sum()), "both": int(both.sum()),
           "hit_only_one": int((hit_b != hit_g).sum()),
           "g_range": [float(g_g.min()), float(g_g.max())] if g_g.size else None,
           "redshift": stats(dg), "intensity": stats(di), "disk_r_abs": stats(dr),
           "gyoto_hit_height": stats(height), "intensity_gyoto_hit_on_the_plane": stats(di_plane),
           "intensity_over_1e-3": int((di > 1e-3).sum()),
           "intensity_over_1e-3_gyoto_hit_on_the_plane": int((di_plane > 1e-3).sum())}
    if worst is not None:
        out["worst_intensity_pixel"] = {"i": int(ii[worst]), "j": int(jj[worst]), "r": float(impact[jj[worst], ii[worst], 1]),
                                        "bendray": float(i_b[worst]), "gyoto": float(i_g[worst])}
    out["passes"] = bool(both.sum() > 0 and all(out[k][p] <= lim for k in ("redshift", "intensity")
                                                 for p, lim in EMISSION_LIMITS.items()))
    return out


def emission_main(args, sc, cam, res, result):
    """--emission: bendray's page_thorne disk against Gyoto's PageThorneDisk, per pixel."""
    check_emission_scene(sc)
    configs = [parse_gyoto_config(c) for c in args.gyoto.split(",")]
    check_xml = os.path.join(args.out, "gyoto_emission_check.xml")
    with open(check_xml, "w") as f:
        f.write(gyoto_xml(cam, sc, res, args.threads, *configs[0], astrobj="PageThorneDisk",
                          quantities=EMISSION_QUANTITIES))
    samples = [(0, 0), (res - 1, 0), (0, res - 1), (res // 2, res // 2), (res // 3, 2 * res // 3), (res - 1, res // 4)]
    dir_err, elq_err, energy_err = check_gyoto_camera(check_xml, cam, args.bendray, args.scene, samples)
    result["camera_check"] = {"gyoto_photon_vs_here": dir_err, "bendray_ELQ_vs_here": elq_err,
                              "gyoto_photon_energy_for_observer_minus_1": energy_err}
    print(f"camera: BL (r, theta, phi) = {cam.bl}; Gyoto photons vs here {dir_err:.2e}, bendray E/Lz/Q vs "
          f"here {elq_err:.2e}, |-k.u_obs - 1| of Gyoto's photons {energy_err:.2e}", flush=True)
    if dir_err > 1e-9 or elq_err > 1e-7 or energy_err > 1e-9:
        sys.exit("gyoto_compare: the cameras do not match")
    if args.check_only:
        print(json.dumps(result, indent=1))
        return

    exr = os.path.join(args.out, "bendray_emission.exr")
    b = run_bendray(args.bendray, args.scene, args.bendray_set, exr, args.threads, res, args.backend)
    for name in ("R", "redshift", "disk.r"):
        if name not in b:
            sys.exit(f"gyoto_compare: bendray's {exr} has no {name} channel")
    result["bendray"] = {"seconds": b["seconds"], "steps": b["steps"], "settings": args.bendray_set or "the scene's",
                         "backend": args.backend}
    result["gyoto_spin_offset"] = args.gyoto_spin_offset
    result["limits"] = EMISSION_LIMITS
    result["gyoto"] = []
    for integrator, tolerance in configs:
        config = integrator + (f"@{tolerance:g}" if tolerance is not None else "")
        name = "gyoto_emission_" + config.replace("@", "_tol")
        xml, fits_path = os.path.join(args.out, name + ".xml"), os.path.join(args.out, name + ".fits")
        with open(xml, "w") as f:
            f.write(gyoto_xml(cam, sc, res, args.threads, integrator, tolerance, astrobj="PageThorneDisk",
                              quantities=EMISSION_QUANTITIES, spin_offset=args.gyoto_spin_offset))
        t = run_gyoto(xml, fits_path, args.threads, os.path.join(args.out, name + ".used.xml"))
        q = read_gyoto_quantities(fits_path)
        user4 = check_gyoto_user4(q, sc["spin"] + args.gyoto_spin_offset)
        if user4 > 1e-12:
            sys.exit(f"gyoto_compare: Gyoto's User4 is not g^4 F / pi at its own hit radius and Redshift "
                     f"({user4:.3g} relative): this Gyoto's PageThorneDisk differs from 1.4.4's")
        c = compare_emission(b, q, sc, sc["spin"] + args.gyoto_spin_offset)
        result["gyoto"].append({"config": config, "raytrace_seconds": t["raytrace_seconds"],
                                "user4_vs_page_thorne_formula": user4, **c})
    with open(os.path.join(args.out, "emission_results.json"), "w") as f:
        json.dump(result, f, indent=1)
    print(f"written {os.path.join(args.out, 'emission_results.json')}")
    print(f"bendray ({args.backend}) {os.path.relpath(args.scene, ROOT)} at {res}x{res}, "
          f"{' '.join(args.bendray_set) if args.bendray_set else 'the scene' + chr(39) + 's settings'}: {b['seconds']:.2f} s"
          + (f"; Gyoto's spin offset by {args.gyoto_spin_offset:g} on purpose" if args.gyoto_spin_offset else ""))
    print("| Gyoto | pixels on the disk (both, one only) | g range | g rel. diff p50 / p99 / max | "
          "intensity rel. diff p50 / p99 / max | disk r diff p50 / max, M | Gyoto's hit off the plane p50 / max, M |")
    print("|---|---|---|---|---|---|---|")
    ok, notes, failures = True, [], []
    for g in result["gyoto"]:
        f3 = lambda s: f"{s['p50']:.2e} / {s['p99']:.2e} / {s['max']:.2e}" if s["p50"] is not None else "-"
        rng = f"{g['g_range'][0]:.4f}-{g['g_range'][1]:.4f}" if g["g_range"] else "-"
        f2 = lambda s: f"{s['p50']:.2e} / {s['max']:.2e}" if s["p50"] is not None else "-"
        print(f"| {g['config']} | {g['both']}, {g['hit_only_one']} | {rng} | {f3(g['redshift'])} | "
              f"{f3(g['intensity'])} | {f2(g['disk_r_abs'])} | {f2(g['gyoto_hit_height'])} |")
        for key in ("redshift", "intensity"):
            for p, lim in EMISSION_LIMITS.items():
                v = g[key][p]
                if v is None or v > lim:
                    ok = False
                    failures.append(f"gyoto_compare: FAIL: Gyoto {g['config']}: {key} relative difference {p} "
                          f"{'none: no pixel hits the disk in both' if v is None else f'{v:.3g}'} exceeds {lim:g}")
        notes.append(f"Gyoto {g['config']}: intensity off by > 1e-3 in {g['intensity_over_1e-3']} pixels; with Gyoto's hit "
              f"moved to the plane along its photon (a diagnostic) p50 / p99 {g['intensity_gyoto_hit_on_the_plane']['p50']:.2e}"
              f" / {g['intensity_gyoto_hit_on_the_plane']['p99']:.2e}, > 1e-3 in "
              f"{g['intensity_over_1e-3_gyoto_hit_on_the_plane']} pixels" if g["both"] else "")
    for n in notes + failures:
        print(n)
    if not ok:
        sys.exit(1)
    print(f"gyoto_compare: PASS: g and intensity within median {EMISSION_LIMITS['p50']:g}, p99 "
          f"{EMISSION_LIMITS['p99']:g} for every Gyoto configuration")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bendray", default=os.path.join(ROOT, "build/release/bendray"))
    ap.add_argument("--scene", default=None, help="default scenes/bench/kerr_disk.toml")
    ap.add_argument("--out", default=os.path.join(ROOT, "out/gyoto_compare"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--resolution", type=int, default=0, help="square image side (default: the scene's)")
    ap.add_argument("--bendray-configs", default="1e-6,1e-8,1e-10,3e-6/0.001,1e-6/0.001,1e-7/0.001,1e-8/0.001",
                    help="bendray settings: TOL (integrator.tolerance) or TOL/ACC (and render.accuracy)")
    ap.add_argument("--reference-tolerance", type=float, default=1e-12)
    ap.add_argument("--reference-segment-tolerance", type=float, default=1e-6)
    ap.add_argument("--gyoto", default=None,
                    help="Gyoto configurations: integrator (rkf78 = Gyoto's default runge_kutta_fehlberg78, "
                         "dopri5, cashkarp54, Legacy), optionally @TOL for AbsTol = RelTol = TOL (default "
                         "rkf78,rkf78@1e-9,Legacy; with --emission rkf78,rkf78@1e-9)")
    ap.add_argument("--runs", type=int, default=3,
                    help="rounds of timed renders, every configuration once a round, interleaved (medians)")
    ap.add_argument("--check-only", action="store_true", help="set up and check the cameras, render nothing")
    ap.add_argument("--emission", action="store_true",
                    help="compare the redshift and the Page-Thorne intensity per pixel (a page_thorne disk; "
                         "default scene scenes/bench/kerr_disk_page_thorne.toml); exit status 1 past the limits")
    ap.add_argument("--gyoto-spin-offset", type=float, default=0.0,
                    help="give Gyoto's metric this much more spin than bendray's (a wrong Gyoto on purpose, "
                         "to see the --emission check fail); the camera checks use the true spin")
    ap.add_argument("--bendray-set", action="append", default=[], metavar="KEY=VALUE",
                    help="--emission: a scene override for bendray's render (repeatable; default the scene's settings)")
    ap.add_argument("--backend", default="cpu", choices=["cpu", "vulkan"],
                    help="--emission: bendray's renderer (bendray render --backend)")
    ap.add_argument("--no-install", action="store_true", help="exit with status 1 if Gyoto is missing, "
                    "instead of installing it")
    args = ap.parse_args()
    if args.gyoto is None:
        args.gyoto = "rkf78,rkf78@1e-9" if args.emission else "rkf78,rkf78@1e-9,Legacy"
    if args.scene is None:
        args.scene = os.path.join(ROOT, "scenes/bench/kerr_disk_page_thorne.toml" if args.emission
                                  else "scenes/bench/kerr_disk.toml")

    ensure_dependencies(install=not args.no_install)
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
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    if commit.returncode == 0:
        result["commit"] = commit.stdout.strip()
    if args.emission:
        emission_main(args, sc, cam, res, result)
        return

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
    dir_err, elq_err, _ = check_gyoto_camera(gyoto[0]["xml"], cam, args.bendray, args.scene, samples)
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
