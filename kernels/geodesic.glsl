// GLSL only (the render and probe kernels): the spacetime of the scene as the kernels
// integrate it, over the mass buffer: the right-hand side summed over masses
// (KerrSchildSpacetime::derivatives and NewtonianSpacetime::derivatives in
// src/spacetime/spacetime.cpp, through the shared kerr_schild.h terms), the Hamiltonian,
// the rk4 step (src/geodesic/integrators.h rk4Step) and the dopri5 step (shared/dopri5.h),
// the fixed-step length scale (Spacetime::stepScale) and the capture test
// (Spacetime::capturedBy) with the rules of shared/mass_rules.h. The probe test
// (tests/vulkan/probe_test.cpp) holds this file to the CPU's spacetime at 1e-12 in fp64.
//
// Before including: the GpuParams `params` and the GpuMass `masses[]` buffers, and
// compat.h, kerr_schild.h and gpu_scene.h.
#ifndef BENDRAY_KERNELS_GEODESIC_GLSL
#define BENDRAY_KERNELS_GEODESIC_GLSL

#include "shared/dopri5.h"
#include "shared/mass_rules.h"

// Mass parameters in the kernel's precision, read from the mass buffer where they are
// used (the same address in every invocation: a broadcast load from cache). Copying them
// into per-invocation arrays would put those arrays in local memory.
#ifdef BR_FP32
rvec3 massCenter(int i) { return masses[i].centerHi; }
real massM(int i) { return masses[i].massHi; }
real massA(int i) { return masses[i].spinHi; }
rvec3 massAxis(int i, int k) { return masses[i].frameHi[k].xyz; }
#else
rvec3 massCenter(int i) { return rvec3(masses[i].centerHi) + rvec3(masses[i].centerLo); }
real massM(int i) { return real(masses[i].massHi) + real(masses[i].massLo); }
real massA(int i) { return real(masses[i].spinHi) + real(masses[i].spinLo); }
rvec3 massAxis(int i, int k) { return rvec3(masses[i].frameHi[k].xyz) + rvec3(masses[i].frameLo[k].xyz); }
#endif

rvec4 hiLo4(vec4 hi, vec4 lo) { return rvec4(hi) + rvec4(lo); }

rvec3 toLocal(int i, rvec3 v) { return rvec3(dot(massAxis(i, 0), v), dot(massAxis(i, 1), v), dot(massAxis(i, 2), v)); }
rvec3 toWorld(int i, rvec3 v) { return massAxis(i, 0) * v.x + massAxis(i, 1) * v.y + massAxis(i, 2) * v.z; }

// d(x, p)/d(lambda) (spacetime.h state convention: x = (t, x, y, z), p = (p_t, p_i)),
// and H = 1/2 g^{mu nu} p_mu p_nu from the same terms (newtonian: 1/2 (|d|^2 - 1)).
void geodesicRhsH(rvec4 x, rvec4 p, out rvec4 dx, out rvec4 dp, out real ham) {
  const rvec3 pos = x.yzw;
  const rvec3 mom = p.yzw;
  if (sceneModel() == BR_MODEL_NEWTONIAN) {
    rvec3 acc = rvec3(R(0.0));
    for (int i = 0; i < sceneMassCount(); ++i) acc += newtonianAcceleration(pos - massCenter(i), massM(i));
    const rvec3 dd = acc - dot(acc, mom) * mom;
    dx = rvec4(R(1.0), mom);
    dp = rvec4(R(0.0), dd);
    ham = R(0.5) * (dot(mom, mom) - R(1.0));
    return;
  }
  const real pt = p.x;
  rvec3 velocity = mom;
  real dtdl = -pt;
  rvec3 force = rvec3(R(0.0));
  real h = -pt * pt + dot(mom, mom);
  if (sceneModel() == BR_MODEL_KERR_SCHILD) {
    for (int i = 0; i < sceneMassCount(); ++i) {
      if (massA(i) == R(0.0)) {
        const KerrSchildTerm t = schwarzschildTerm(pos - massCenter(i), mom, pt, massM(i));
        velocity += t.velocity;
        dtdl += t.dtdl;
        force += t.force;
        h -= t.fLp2;
      } else {
        const KerrSchildTerm t = kerrTerm(toLocal(i, pos - massCenter(i)), toLocal(i, mom), pt, massM(i), massA(i));
        velocity += toWorld(i, t.velocity);
        dtdl += t.dtdl;
        force += toWorld(i, t.force);
        h -= t.fLp2;
      }
    }
  }
  dx = rvec4(dtdl, velocity);
  dp = rvec4(R(0.0), force);
  ham = R(0.5) * h;
}

void geodesicRhs(rvec4 x, rvec4 p, out rvec4 dx, out rvec4 dp) {
  real ham;
  geodesicRhsH(x, p, dx, dp, ham);
}

// H = 1/2 g^{mu nu} p_mu p_nu (newtonian: 1/2 (|d|^2 - 1)).
real hamiltonian(rvec4 x, rvec4 p) {
  const rvec3 mom = p.yzw;
  if (sceneModel() == BR_MODEL_NEWTONIAN) return R(0.5) * (dot(mom, mom) - R(1.0));
  real h = -p.x * p.x + dot(mom, mom);
  if (sceneModel() == BR_MODEL_KERR_SCHILD) {
    for (int i = 0; i < sceneMassCount(); ++i) {
      if (massA(i) == R(0.0))
        h -= schwarzschildTerm(x.yzw - massCenter(i), mom, p.x, massM(i)).fLp2;
      else
        h -= kerrTerm(toLocal(i, x.yzw - massCenter(i)), toLocal(i, mom), p.x, massM(i), massA(i)).fLp2;
    }
  }
  return R(0.5) * h;
}

// Classical rk4 (integrators.h rk4Step): k1 is the derivative at (x, p).
void rk4Step(inout rvec4 x, inout rvec4 p, rvec4 k1x, rvec4 k1p, real h) {
  rvec4 k2x, k2p, k3x, k3p, k4x, k4p;
  geodesicRhs(x + (R(0.5) * h) * k1x, p + (R(0.5) * h) * k1p, k2x, k2p);
  geodesicRhs(x + (R(0.5) * h) * k2x, p + (R(0.5) * h) * k2p, k3x, k3p);
  geodesicRhs(x + h * k3x, p + h * k3p, k4x, k4p);
  x = x + (h / R(6.0)) * (k1x + R(2.0) * k2x + R(2.0) * k3x + k4x);
  p = p + (h / R(6.0)) * (k1p + R(2.0) * k2p + R(2.0) * k3p + k4p);
}

// Dormand-Prince 5(4) (integrators.h dopri5Step; shared/dopri5.h, Dormand & Prince 1980,
// Hairer, Norsett & Wanner, "Solving ODEs I", sec. II.5-6): y5 replaces (x, p), k7 = f(y5)
// and H(y5) come back for the next step (FSAL), (ex, ep) = y5 - y4 is the embedded error
// estimate. The stages combine x and p alike, each with the shared functions.
void dopri5Step(inout rvec4 x, inout rvec4 p, inout rvec4 kx, inout rvec4 kp, real h, out rvec4 ex, out rvec4 ep,
                out real ham) {
  const rvec4 k1x = kx, k1p = kp;
  rvec4 k2x, k2p, k3x, k3p, k4x, k4p, k5x, k5p, k6x, k6p, k7x, k7p;
  geodesicRhs(dopri5Stage2(x, h, k1x), dopri5Stage2(p, h, k1p), k2x, k2p);
  geodesicRhs(dopri5Stage3(x, h, k1x, k2x), dopri5Stage3(p, h, k1p, k2p), k3x, k3p);
  geodesicRhs(dopri5Stage4(x, h, k1x, k2x, k3x), dopri5Stage4(p, h, k1p, k2p, k3p), k4x, k4p);
  geodesicRhs(dopri5Stage5(x, h, k1x, k2x, k3x, k4x), dopri5Stage5(p, h, k1p, k2p, k3p, k4p), k5x, k5p);
  geodesicRhs(dopri5Stage6(x, h, k1x, k2x, k3x, k4x, k5x), dopri5Stage6(p, h, k1p, k2p, k3p, k4p, k5p), k6x, k6p);
  x = dopri5Solution(x, h, k1x, k3x, k4x, k5x, k6x);
  p = dopri5Solution(p, h, k1p, k3p, k4p, k5p, k6p);
  geodesicRhsH(x, p, k7x, k7p, ham);
  ex = dopri5Error(h, k1x, k3x, k4x, k5x, k6x, k7x);
  ep = dopri5Error(h, k1p, k3p, k4p, k5p, k6p, k7p);
  kx = k7x;
  kp = k7p;
}

// The radius a mass's own metric uses (Spacetime::massRadius).
real massRadius(int i, rvec3 pos) {
  const rvec3 d = pos - massCenter(i);
  if (massA(i) == R(0.0) || sceneModel() == BR_MODEL_NEWTONIAN) return length(d);
  return kerrSchildRadius(toLocal(i, d), massA(i));
}

// The outer horizon r+ of mass i: the mass buffer's float in fp32, computed in fp64 as
// the CPU does (Spacetime::stepScale, horizonRadius) otherwise.
#ifdef BR_FP32
real horizonOf(int i) { return real(masses[i].horizonRadius); }
#else
real horizonOf(int i) { return kerrHorizonRadius(massM(i), massA(i) / massM(i)); }
#endif

// Spacetime::stepScale: distance to the nearest mass, shrunk near a horizon to 4 (r - r+).
real stepScale(rvec3 pos) {
  real best = R(1e30);
  for (int i = 0; i < sceneMassCount(); ++i) {
    real d = length(pos - massCenter(i));
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    // No horizon shell in the newtonian model (Spacetime::stepScale, shared/mass_rules.h).
    if (capture > R(0.0) && sceneModel() != BR_MODEL_NEWTONIAN && inHorizonShell(d, capture))
      d = horizonShellScale(d, massRadius(i, pos), horizonOf(i), massM(i));
    best = min(best, d);
  }
  return best;
}

// Spacetime::capturedBy: the mass that captured a ray stepping from prev to pos, or -1
// (inside the capture radius moving inward, or the several-hole common horizon where
// sum f >= 1).
int capturedBy(rvec3 pos, rvec3 prev) {
  int holes = 0;
  for (int i = 0; i < sceneMassCount(); ++i) {
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    if (capture <= R(0.0)) continue;
    holes += 1;
    // The cheap reject first (shared/mass_rules.h).
    if (beyondCaptureSpheroid(pos - massCenter(i), capture, massA(i))) continue;
    const real r1 = massRadius(i, pos);
    if (insideCaptureRadius(r1, capture) && capturedStep(r1, massRadius(i, prev), capture)) return i;
  }
  if (holes < 2 || sceneModel() == BR_MODEL_NEWTONIAN) return -1;
  real bound = R(0.0);
  for (int i = 0; i < sceneMassCount(); ++i) {
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    if (capture > R(0.0))
      bound += commonHorizonBound(length(pos - massCenter(i)), massM(i), massA(i));
  }
  if (bound < R(1.0)) return -1;
  real sum = R(0.0);
  int nearest = -1;
  real best = R(1e30);
  for (int i = 0; i < sceneMassCount(); ++i) {
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    if (capture <= R(0.0)) continue;
    sum += kerrSchildF(toLocal(i, pos - massCenter(i)), massM(i), massA(i));
    const real dist = length(pos - massCenter(i));
    if (dist < best) {
      best = dist;
      nearest = i;
    }
  }
  return sum >= R(1.0) ? nearest : -1;
}

#endif  // BENDRAY_KERNELS_GEODESIC_GLSL
