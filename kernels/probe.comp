#version 460
// The probe kernel (fp64 only): for each row of a table of inputs, the GLSL instantiation
// of every function of kernels/shared/ and of the kernels' spacetime (geodesic.glsl), so
// that a test can hold each to its C++ instantiation (tests/vulkan/probe_test.cpp) on the
// scene's masses: the right-hand side and the Hamiltonian, a dopri5 step (5th-order
// result, error estimate, FSAL stage, dense output and the bound on its departure from a
// chord), the step scale, the capture test, the masses' radii and null vectors, the
// launch state of a ray leaving a point (render/launch.glsl), the error norm and the step
// controller, the analytic primitives, the sky's functions, the hash, the straight tail
// and the light from matter (emission.h, cie.h).
//
// Table layout: shared/probe_layout.h (BR_PROBE_STRIDE doubles a row).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

// The sky's functions in double here (the render kernel's are float), so that they are
// held to 1e-12 like the rest.
#define BR_SKY_FP64

#include "shared/chord_bound.h"
#include "shared/cie.h"
#include "shared/compat.h"
#include "shared/dopri5.h"
#include "shared/emission.h"
#include "shared/gpu_scene.h"
#include "shared/hash.h"
#include "shared/kerr_schild.h"
#include "shared/mass_rules.h"
#include "shared/primitives.h"
#include "shared/probe_layout.h"
#include "shared/sky.h"
#include "shared/step_control.h"
#include "shared/straight_tail.h"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(std430, set = 0, binding = BR_BINDING_PARAMS) readonly buffer ParamsBuffer { GpuParams params; };
layout(std430, set = 0, binding = BR_BINDING_MASSES) readonly buffer MassBuffer { GpuMass masses[]; };
layout(std430, set = 0, binding = BR_BINDING_PROBE) buffer ProbeBuffer { double probe[]; };

layout(push_constant) uniform PushConstants { GpuPush tile; };

#include "scene_constants.glsl"  // not specialized: the parameters
#include "geodesic.glsl"
#include "render/launch.glsl"

int base;

double at(int k) { return probe[base + k]; }
rvec3 at3(int k) { return rvec3(at(k), at(k + 1), at(k + 2)); }
rvec4 at4(int k) { return rvec4(at(k), at(k + 1), at(k + 2), at(k + 3)); }
void put(int k, double v) { probe[base + k] = v; }
void put3(int k, rvec3 v) {
  for (int c = 0; c < 3; ++c) put(k + c, v[c]);
}
void put4(int k, rvec4 v) {
  for (int c = 0; c < 4; ++c) put(k + c, v[c]);
}

void probeGeodesic() {
  const rvec4 x = at4(BR_PROBE_X), p = at4(BR_PROBE_P);
  rvec4 kx, kp;
  real ham;
  geodesicRhsH(x, p, kx, kp, ham);
  put4(BR_PROBE_RHS, kx);
  put4(BR_PROBE_RHS + 4, kp);
  put(BR_PROBE_RHS + 8, ham);
  put(BR_PROBE_HAMILTONIAN, hamiltonian(x, p));

  // One dopri5 step, keeping the stages for the dense output (geodesic.glsl dopri5Step
  // combines them the same way).
  const real h = at(BR_PROBE_H);
  rvec4 x5 = x, p5 = p, k7x = kx, k7p = kp, ex, ep;
  real ham5;
  dopri5Step(x5, p5, k7x, k7p, h, ex, ep, ham5);
  put4(BR_PROBE_Y5, x5);
  put4(BR_PROBE_Y5 + 4, p5);
  put4(BR_PROBE_ERROR, ex);
  put4(BR_PROBE_ERROR + 4, ep);
  put4(BR_PROBE_K7, k7x);
  put4(BR_PROBE_K7 + 4, k7p);
  put(BR_PROBE_H5, ham5);

  // The dense output from the stages of the same step.
  rvec4 k2x, k2p, k3x, k3p, k4x, k4p, k5x, k5p, k6x, k6p;
  geodesicRhs(dopri5Stage2(x, h, kx), dopri5Stage2(p, h, kp), k2x, k2p);
  geodesicRhs(dopri5Stage3(x, h, kx, k2x), dopri5Stage3(p, h, kp, k2p), k3x, k3p);
  geodesicRhs(dopri5Stage4(x, h, kx, k2x, k3x), dopri5Stage4(p, h, kp, k2p, k3p), k4x, k4p);
  geodesicRhs(dopri5Stage5(x, h, kx, k2x, k3x, k4x), dopri5Stage5(p, h, kp, k2p, k3p, k4p), k5x, k5p);
  geodesicRhs(dopri5Stage6(x, h, kx, k2x, k3x, k4x, k5x), dopri5Stage6(p, h, kp, k2p, k3p, k4p, k5p), k6x, k6p);
  const real theta = at(BR_PROBE_THETA);
  const rvec4 c2x = dopri5DenseC2(x, x5), c2p = dopri5DenseC2(p, p5);
  const rvec4 c3x = dopri5DenseC3(h, kx, c2x), c3p = dopri5DenseC3(h, kp, c2p);
  const rvec4 c4x = dopri5DenseC4(h, k7x, c2x, c3x), c4p = dopri5DenseC4(h, k7p, c2p, c3p);
  const rvec4 c5x = dopri5DenseC5(h, kx, k3x, k4x, k5x, k6x, k7x), c5p = dopri5DenseC5(h, kp, k3p, k4p, k5p, k6p, k7p);
  put4(BR_PROBE_DENSE, dopri5Dense(x, c2x, c3x, c4x, c5x, theta));
  put4(BR_PROBE_DENSE + 4, dopri5Dense(p, c2p, c3p, c4p, c5p, theta));
  const real a = at(BR_PROBE_PIECE_A), b = at(BR_PROBE_PIECE_B);
  const rvec3 pieceChord = dopri5Dense(x, c2x, c3x, c4x, c5x, b).yzw - dopri5Dense(x, c2x, c3x, c4x, c5x, a).yzw;
  put(BR_PROBE_CHORD_BOUND, chordDepartureBound(c3x.yzw, c4x.yzw, c5x.yzw, pieceChord, a, b));

  const rvec3 pos = x.yzw;
  put(BR_PROBE_STEP_SCALE_OUT, stepScale(pos));
  put(BR_PROBE_CAPTURED, double(capturedBy(pos, at3(BR_PROBE_PREV))));
  for (int i = 0; i < 2; ++i) {
    if (i >= params.massCount) continue;
    put(BR_PROBE_MASS_RADIUS + i, massRadius(i, pos));
    real f;
    const rvec3 l = kerrSchildNullVector(toLocal(i, pos - massCenter(i)), massM(i), massA(i), f);
    put(BR_PROBE_NULL + 4 * i, f);
    put3(BR_PROBE_NULL + 4 * i + 1, l);
  }
}

void probeControl() {
  put(BR_PROBE_NORM, dopri5ErrorNorm(at3(BR_PROBE_EX), at3(BR_PROBE_EP), at4(BR_PROBE_P), at(BR_PROBE_TOL), at(BR_PROBE_SCALE)));
  const real err = at(BR_PROBE_ERR);
  const real fac = acceptedStepFactor(at(BR_PROBE_EXP), at(BR_PROBE_REJECTED) != 0.0LF);
  put(BR_PROBE_CONTROL, rejectedStepFactor(err));
  put(BR_PROBE_CONTROL + 1, controlErrorNorm(err));
  put(BR_PROBE_CONTROL + 2, controlExponent(at(BR_PROBE_LOG_ERR), at(BR_PROBE_LOG_PREV)));
  put(BR_PROBE_CONTROL + 3, fac);
  put(BR_PROBE_CONTROL + 4, nextRelativeStep(at(BR_PROBE_H), fac, at(BR_PROBE_SPEED), at(BR_PROBE_STEP_SCALE)));
}

void probePrimitives() {
  const rvec3 o = at3(BR_PROBE_O), d = at3(BR_PROBE_D), c = at3(BR_PROBE_C);
  real t0, t1, t;
  put(BR_PROBE_SPHERE, sphereRoots(o, d, c, at(BR_PROBE_RADIUS), t0, t1) ? 1.0LF : 0.0LF);
  put(BR_PROBE_SPHERE + 1, t0);
  put(BR_PROBE_SPHERE + 2, t1);
  put(BR_PROBE_PLANE, planeCrossing(c, at3(BR_PROBE_NORMAL), o, d, at(BR_PROBE_T_NEAR), at(BR_PROBE_T_FAR), t) ? 1.0LF : 0.0LF);
  put(BR_PROBE_PLANE + 1, t);
  rvec3 normal;
  put(BR_PROBE_SDF, sdfDisk(at3(BR_PROBE_Q), at(BR_PROBE_OUTER), at(BR_PROBE_INNER), at(BR_PROBE_HALF), normal));
  put3(BR_PROBE_SDF + 1, normal);
}

void probeSky() {
  const sreal x = at(BR_PROBE_WAVE_X), h = at(BR_PROBE_WAVE_H), size = at(BR_PROBE_WAVE_SIZE);
  put(BR_PROBE_SKY, squareWave(x, size));
  put(BR_PROBE_SKY + 1, squareWaveIntegral(x, size));
  put(BR_PROBE_SKY + 2, meanSquareWave(x, h, size));
  put(BR_PROBE_SKY + 3, double(srgbDecode(float(at(BR_PROBE_SRGB)))));
  put(BR_PROBE_SKY + 4, kStarAngularSigma);
  put(BR_PROBE_SKY + 5, kStarCutoff);
  const uint64_t word = doubleBitsToUint64(at(BR_PROBE_HASH));
  put(BR_PROBE_HASH_OUT, uint64BitsToDouble(splitmix64(word)));
  put(BR_PROBE_HASH_OUT + 1, unitFromBits53(word));
  put(BR_PROBE_HASH_OUT + 2, double(unitFromBits24(word)));
}

void probeLaunch() {
  rvec4 x, p;
  const bool launched = launchState(at3(BR_PROBE_LAUNCH_POS), at3(BR_PROBE_LAUNCH_DIR), x, p);
  put(BR_PROBE_LAUNCH, launched ? 1.0LF : 0.0LF);
  put4(BR_PROBE_LAUNCH + 1, x);
  put4(BR_PROBE_LAUNCH + 5, p);
}

void probeTail() {
  rvec3 toward;
  put(BR_PROBE_TAIL, straightTail(at3(BR_PROBE_O), normalize(at3(BR_PROBE_D)), at(BR_PROBE_TAIL_MASS), at(BR_PROBE_TAIL_NEWTON) != 0.0LF, toward));
  put3(BR_PROBE_TAIL + 1, toward);
}

void probeEmission() {
  const rvec3 x = at3(BR_PROBE_EMIT_X);
  const rvec4 p = at4(BR_PROBE_EMIT_P);
  const real mass = at(BR_PROBE_EMIT_MASS), a = at(BR_PROBE_EMIT_A), orbit = at(BR_PROBE_EMIT_ORBIT);
  const real omega = keplerianOmega(kerrSchildRadius(x, a), mass, a, orbit);
  put(BR_PROBE_EMISSION, omega);
  put(BR_PROBE_EMISSION + 1, circularOrbitUt(x, mass, a, omega));
  const real disk = diskMatterMomentumDot(x, p.x, p.yzw, mass, a, orbit);
  put(BR_PROBE_EMISSION + 2, disk);
  put(BR_PROBE_EMISSION + 3, staticMomentumDot(p.x, at(BR_PROBE_EMIT_GTT)));
  put(BR_PROBE_EMISSION + 4, redshiftFactor(R(1.0), p.x, disk, p.x));
  put(BR_PROBE_FLUX, double(pageThorneFlux(float(at(BR_PROBE_EMIT_R)), float(at(BR_PROBE_EMIT_R0)), float(mass), float(at(BR_PROBE_EMIT_SPIN)))));
  const float kelvin = float(at(BR_PROBE_EMIT_KELVIN)), reference = float(at(BR_PROBE_EMIT_REF));
  put3(BR_PROBE_COLOR, rvec3(blackbodyColor(kelvin, reference)));
  put3(BR_PROBE_COLOR + 3, rvec3(blackbodyXyz(kelvin)));
}

void main() {
  const int row = int(gl_GlobalInvocationID.x);
  if (row >= tile.tileWidth) return;
  base = row * BR_PROBE_STRIDE;
  probeGeodesic();
  probeControl();
  probePrimitives();
  probeSky();
  probeTail();
  probeLaunch();
  probeEmission();
}
