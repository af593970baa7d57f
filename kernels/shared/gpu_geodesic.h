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
  if (params.model == BR_MODEL_NEWTONIAN) {
    rvec3 acc = rvec3(R(0.0));
    for (int i = 0; i < params.massCount; ++i) acc += newtonianAcceleration(pos - massCenter(i), massM(i));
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
  if (params.model == BR_MODEL_KERR_SCHILD) {
    for (int i = 0; i < params.massCount; ++i) {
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
  if (params.model == BR_MODEL_NEWTONIAN) return R(0.5) * (dot(mom, mom) - R(1.0));
  real h = -p.x * p.x + dot(mom, mom);
  if (params.model == BR_MODEL_KERR_SCHILD) {
    for (int i = 0; i < params.massCount; ++i) {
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

// Dormand-Prince 5(4) (integrators.h dopri5Step, Hairer, Norsett & Wanner, "Solving
// ODEs I", sec. II.6): y5 replaces (x, p), k7 = f(y5) and H(y5) come back for the next
// step (FSAL), (ex, ep) = y5 - y4 is the embedded error estimate.
void dopri5Step(inout rvec4 x, inout rvec4 p, inout rvec4 kx, inout rvec4 kp, real h, out rvec4 ex, out rvec4 ep,
                out real ham) {
  const rvec4 k1x = kx, k1p = kp;
  rvec4 k2x, k2p, k3x, k3p, k4x, k4p, k5x, k5p, k6x, k6p, k7x, k7p;
  geodesicRhs(x + h * ((R(1.0) / R(5.0)) * k1x), p + h * ((R(1.0) / R(5.0)) * k1p), k2x, k2p);
  geodesicRhs(x + h * ((R(3.0) / R(40.0)) * k1x + (R(9.0) / R(40.0)) * k2x), p + h * ((R(3.0) / R(40.0)) * k1p + (R(9.0) / R(40.0)) * k2p),
              k3x, k3p);
  geodesicRhs(x + h * ((R(44.0) / R(45.0)) * k1x + (R(-56.0) / R(15.0)) * k2x + (R(32.0) / R(9.0)) * k3x),
              p + h * ((R(44.0) / R(45.0)) * k1p + (R(-56.0) / R(15.0)) * k2p + (R(32.0) / R(9.0)) * k3p), k4x, k4p);
  geodesicRhs(x + h * ((R(19372.0) / R(6561.0)) * k1x + (R(-25360.0) / R(2187.0)) * k2x + (R(64448.0) / R(6561.0)) * k3x +
                       (R(-212.0) / R(729.0)) * k4x),
              p + h * ((R(19372.0) / R(6561.0)) * k1p + (R(-25360.0) / R(2187.0)) * k2p + (R(64448.0) / R(6561.0)) * k3p +
                       (R(-212.0) / R(729.0)) * k4p),
              k5x, k5p);
  geodesicRhs(x + h * ((R(9017.0) / R(3168.0)) * k1x + (R(-355.0) / R(33.0)) * k2x + (R(46732.0) / R(5247.0)) * k3x +
                       (R(49.0) / R(176.0)) * k4x + (R(-5103.0) / R(18656.0)) * k5x),
              p + h * ((R(9017.0) / R(3168.0)) * k1p + (R(-355.0) / R(33.0)) * k2p + (R(46732.0) / R(5247.0)) * k3p +
                       (R(49.0) / R(176.0)) * k4p + (R(-5103.0) / R(18656.0)) * k5p),
              k6x, k6p);
  x = x + h * ((R(35.0) / R(384.0)) * k1x + (R(500.0) / R(1113.0)) * k3x + (R(125.0) / R(192.0)) * k4x + (R(-2187.0) / R(6784.0)) * k5x +
               (R(11.0) / R(84.0)) * k6x);
  p = p + h * ((R(35.0) / R(384.0)) * k1p + (R(500.0) / R(1113.0)) * k3p + (R(125.0) / R(192.0)) * k4p + (R(-2187.0) / R(6784.0)) * k5p +
               (R(11.0) / R(84.0)) * k6p);
  geodesicRhsH(x, p, k7x, k7p, ham);
  ex = h * ((R(71.0) / R(57600.0)) * k1x + (R(-71.0) / R(16695.0)) * k3x + (R(71.0) / R(1920.0)) * k4x +
            (R(-17253.0) / R(339200.0)) * k5x + (R(22.0) / R(525.0)) * k6x + (R(-1.0) / R(40.0)) * k7x);
  ep = h * ((R(71.0) / R(57600.0)) * k1p + (R(-71.0) / R(16695.0)) * k3p + (R(71.0) / R(1920.0)) * k4p +
            (R(-17253.0) / R(339200.0)) * k5p + (R(22.0) / R(525.0)) * k6p + (R(-1.0) / R(40.0)) * k7p);
  kx = k7x;
  kp = k7p;
}

// The radius a mass's own metric uses (Spacetime::massRadius).
real massRadius(int i, rvec3 pos) {
  const rvec3 d = pos - massCenter(i);
  if (massA(i) == R(0.0) || params.model == BR_MODEL_NEWTONIAN) return length(d);
  return kerrSchildRadius(toLocal(i, d), massA(i));
}

// Spacetime::stepScale: distance to the nearest mass, shrunk near a horizon to 4 (r - r+).
real stepScale(rvec3 pos) {
  real best = R(1e30);
  for (int i = 0; i < params.massCount; ++i) {
    real d = length(pos - massCenter(i));
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    // No horizon shell in the newtonian model (Spacetime::stepScale).
    if (capture > R(0.0) && params.model != BR_MODEL_NEWTONIAN) {
      const real rPlus = real(masses[i].horizonRadius);
      if (d < R(2.0) * capture) {
        const real r = massRadius(i, pos);
        d = min(d, R(4.0) * max(r - rPlus, R(1e-9) * massM(i)));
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
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    if (capture <= R(0.0)) continue;
    holes += 1;
    const rvec3 d = pos - massCenter(i);
    // |x|^2 <= r^2 + a^2 on the Kerr-Schild spheroids: reject only beyond r_c^2 + a^2.
    if (dot(d, d) > capture * capture + massA(i) * massA(i)) continue;
    const real r1 = massRadius(i, pos);
    if (r1 < capture && r1 <= massRadius(i, prev)) return i;
  }
  if (holes < 2 || params.model == BR_MODEL_NEWTONIAN) return -1;
  real bound = R(0.0);
  for (int i = 0; i < params.massCount; ++i) {
    const real capture = real(masses[i].captureHi) + real(masses[i].captureLo);
    if (capture > R(0.0))
      bound += R(2.0) * massM(i) / max(length(pos - massCenter(i)) - abs(massA(i)), R(1e-12) * massM(i));
  }
  if (bound < R(1.0)) return -1;
  real sum = R(0.0);
  int nearest = -1;
  real best = R(1e30);
  for (int i = 0; i < params.massCount; ++i) {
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

#endif  // BENDRAY_SHARED_GPU_GEODESIC_H
