// GLSL only: the spacetime of the scene as the kernels integrate it: the right-hand side
// summed over masses (KerrSchildSpacetime::derivatives and NewtonianSpacetime::derivatives
// in src/spacetime/spacetime.cpp, through the shared kerr_schild.h terms), the
// Hamiltonian, the rk4 step (src/geodesic/integrators.h rk4Step), the fixed-step length
// scale (Spacetime::stepScale) and the capture test (Spacetime::capturedBy).
// The probe test (tests/vulkan) holds this file to the CPU's rk4 step to ~1e-12 in fp64.
//
// Before including: the GpuParams `params` and the GpuMass `masses[]` buffers, and
// compat.h, kerr_schild.h and gpu_scene.h.
#ifndef BENDRAY_SHARED_GPU_GEODESIC_H
#define BENDRAY_SHARED_GPU_GEODESIC_H

// Masses in the kernel's precision, loaded once per invocation by loadMasses().
rvec3 gCenter[BR_MAX_MASSES];
rvec3 gE1[BR_MAX_MASSES];
rvec3 gE2[BR_MAX_MASSES];
rvec3 gE3[BR_MAX_MASSES];
real gMass[BR_MAX_MASSES];
real gSpin[BR_MAX_MASSES];  // a = spin * M

rvec3 hiLo3(vec4 hi, vec4 lo) { return rvec3(hi.xyz) + rvec3(lo.xyz); }
rvec4 hiLo4(vec4 hi, vec4 lo) { return rvec4(hi) + rvec4(lo); }

void loadMasses() {
  for (int i = 0; i < params.massCount; ++i) {
    gCenter[i] = hiLo3(masses[i].centerHi, masses[i].centerLo);
    gMass[i] = real(masses[i].centerHi.w) + real(masses[i].centerLo.w);
    gSpin[i] = real(masses[i].spin.x) + real(masses[i].spin.y);
    gE1[i] = hiLo3(masses[i].frameHi[0], masses[i].frameLo[0]);
    gE2[i] = hiLo3(masses[i].frameHi[1], masses[i].frameLo[1]);
    gE3[i] = hiLo3(masses[i].frameHi[2], masses[i].frameLo[2]);
  }
}

rvec3 toLocal(int i, rvec3 v) { return rvec3(dot(gE1[i], v), dot(gE2[i], v), dot(gE3[i], v)); }
rvec3 toWorld(int i, rvec3 v) { return gE1[i] * v.x + gE2[i] * v.y + gE3[i] * v.z; }

// d(x, p)/d(lambda) (spacetime.h state convention: x = (t, x, y, z), p = (p_t, p_i)).
void geodesicRhs(rvec4 x, rvec4 p, out rvec4 dx, out rvec4 dp) {
  const rvec3 pos = x.yzw;
  const rvec3 mom = p.yzw;
  if (params.model == BR_MODEL_NEWTONIAN) {
    rvec3 acc = rvec3(R(0.0));
    for (int i = 0; i < params.massCount; ++i) acc += newtonianAcceleration(pos - gCenter[i], gMass[i]);
    const rvec3 dd = acc - dot(acc, mom) * mom;
    dx = rvec4(R(1.0), mom);
    dp = rvec4(R(0.0), dd);
    return;
  }
  const real pt = p.x;
  rvec3 velocity = mom;
  real dtdl = -pt;
  rvec3 force = rvec3(R(0.0));
  if (params.model == BR_MODEL_KERR_SCHILD) {
    for (int i = 0; i < params.massCount; ++i) {
      if (gSpin[i] == R(0.0)) {
        const KerrSchildTerm t = schwarzschildTerm(pos - gCenter[i], mom, pt, gMass[i]);
        velocity += t.velocity;
        dtdl += t.dtdl;
        force += t.force;
      } else {
        const KerrSchildTerm t = kerrTerm(toLocal(i, pos - gCenter[i]), toLocal(i, mom), pt, gMass[i], gSpin[i]);
        velocity += toWorld(i, t.velocity);
        dtdl += t.dtdl;
        force += toWorld(i, t.force);
      }
    }
  }
  dx = rvec4(dtdl, velocity);
  dp = rvec4(R(0.0), force);
}

// H = 1/2 g^{mu nu} p_mu p_nu (newtonian: 1/2 (|d|^2 - 1)).
real hamiltonian(rvec4 x, rvec4 p) {
  const rvec3 mom = p.yzw;
  if (params.model == BR_MODEL_NEWTONIAN) return R(0.5) * (dot(mom, mom) - R(1.0));
  real h = -p.x * p.x + dot(mom, mom);
  if (params.model == BR_MODEL_KERR_SCHILD) {
    for (int i = 0; i < params.massCount; ++i) {
      if (gSpin[i] == R(0.0))
        h -= schwarzschildTerm(x.yzw - gCenter[i], mom, p.x, gMass[i]).fLp2;
      else
        h -= kerrTerm(toLocal(i, x.yzw - gCenter[i]), toLocal(i, mom), p.x, gMass[i], gSpin[i]).fLp2;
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

// The radius a mass's own metric uses (Spacetime::massRadius).
real massRadius(int i, rvec3 pos) {
  const rvec3 d = pos - gCenter[i];
  if (gSpin[i] == R(0.0) || params.model == BR_MODEL_NEWTONIAN) return length(d);
  return kerrSchildRadius(toLocal(i, d), gSpin[i]);
}

// Spacetime::stepScale: distance to the nearest mass, shrunk near a horizon to 4 (r - r+).
real stepScale(rvec3 pos) {
  real best = R(1e30);
  for (int i = 0; i < params.massCount; ++i) {
    real d = length(pos - gCenter[i]);
    const real capture = real(masses[i].spin.z) + real(masses[i].spin.w);
    // No horizon shell in the newtonian model (Spacetime::stepScale).
    if (capture > R(0.0) && params.model != BR_MODEL_NEWTONIAN) {
      const real rPlus = real(masses[i].radii.w);
      if (d < R(2.0) * capture) {
        const real r = massRadius(i, pos);
        d = min(d, R(4.0) * max(r - rPlus, R(1e-9) * gMass[i]));
      }
    }
    best = min(best, d);
  }
  return best;
}

// Spacetime::capturedBy: the mass that captured a ray stepping from prev to pos, or -1
// (inside the capture radius moving inward, or the several-hole common horizon where
// sum f >= 1).
int capturedBy(rvec3 pos, rvec3 prev) {
  int holes = 0;
  for (int i = 0; i < params.massCount; ++i) {
    const real capture = real(masses[i].spin.z) + real(masses[i].spin.w);
    if (capture <= R(0.0)) continue;
    holes += 1;
    const rvec3 d = pos - gCenter[i];
    // |x|^2 <= r^2 + a^2 on the Kerr-Schild spheroids: reject only beyond r_c^2 + a^2.
    if (dot(d, d) > capture * capture + gSpin[i] * gSpin[i]) continue;
    const real r1 = massRadius(i, pos);
    if (r1 < capture && r1 <= massRadius(i, prev)) return i;
  }
  if (holes < 2 || params.model == BR_MODEL_NEWTONIAN) return -1;
  real bound = R(0.0);
  for (int i = 0; i < params.massCount; ++i) {
    const real capture = real(masses[i].spin.z) + real(masses[i].spin.w);
    if (capture > R(0.0))
      bound += R(2.0) * gMass[i] / max(length(pos - gCenter[i]) - abs(gSpin[i]), R(1e-12) * gMass[i]);
  }
  if (bound < R(1.0)) return -1;
  real sum = R(0.0);
  int nearest = -1;
  real best = R(1e30);
  for (int i = 0; i < params.massCount; ++i) {
    const real capture = real(masses[i].spin.z) + real(masses[i].spin.w);
    if (capture <= R(0.0)) continue;
    sum += kerrSchildF(toLocal(i, pos - gCenter[i]), gMass[i], gSpin[i]);
    const real dist = length(pos - gCenter[i]);
    if (dist < best) {
      best = dist;
      nearest = i;
    }
  }
  return sum >= R(1.0) ? nearest : -1;
}

#endif  // BENDRAY_SHARED_GPU_GEODESIC_H
