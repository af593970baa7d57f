// The probe kernel's table (kernels/probe.comp; host side src/vulkan/kernel_probe.h): one
// row of BR_PROBE_STRIDE doubles per case, the inputs first, then what the kernel writes.
// Each shared function reads its own inputs, so that each is held to its C++
// instantiation on its own (tests/vulkan/probe_test.cpp). Integers and flags are stored
// as doubles; the hash's 64-bit words bit for bit.
#ifndef BENDRAY_SHARED_PROBE_LAYOUT_H
#define BENDRAY_SHARED_PROBE_LAYOUT_H

// Inputs.
#define BR_PROBE_X 0            // geodesic state x^mu (4) ...
#define BR_PROBE_P 4            // ... and p_mu (4)
#define BR_PROBE_H 8            // affine step of the dopri5 step
#define BR_PROBE_THETA 9        // where in the step the dense output is read
#define BR_PROBE_PREV 10        // previous position (3), for the capture test at x
#define BR_PROBE_EX 13          // error estimate, spatial position part (3) ...
#define BR_PROBE_EP 16          // ... and momentum part (3), with p above as the step's start
#define BR_PROBE_TOL 19         // the error norm's tolerance ...
#define BR_PROBE_SCALE 20       // ... and length scale
#define BR_PROBE_ERR 21         // controller: an error norm ...
#define BR_PROBE_LOG_ERR 22     // ... the log of an accepted one ...
#define BR_PROBE_LOG_PREV 23    // ... the previous log ...
#define BR_PROBE_EXP 24         // ... exp of the exponent ...
#define BR_PROBE_REJECTED 25    // ... the last attempt was rejected (0, 1) ...
#define BR_PROBE_SPEED 26       // ... |dx/dlambda| ...
#define BR_PROBE_STEP_SCALE 27  // ... and the local scale (with h above)
#define BR_PROBE_O 28           // primitives: ray origin (3) ...
#define BR_PROBE_D 31           // ... direction (3) ...
#define BR_PROBE_C 34           // ... sphere centre / plane point (3) ...
#define BR_PROBE_RADIUS 37      // ... sphere radius ...
#define BR_PROBE_NORMAL 38      // ... plane normal (3) ...
#define BR_PROBE_T_NEAR 41      // ... and the interval of the plane crossing
#define BR_PROBE_T_FAR 42
#define BR_PROBE_Q 43  // SDF disk: local point (3), outer, inner radius, half thickness
#define BR_PROBE_OUTER 46
#define BR_PROBE_INNER 47
#define BR_PROBE_HALF 48
#define BR_PROBE_WAVE_X 49  // sky: square wave argument, half width, size
#define BR_PROBE_WAVE_H 50
#define BR_PROBE_WAVE_SIZE 51
#define BR_PROBE_SRGB 52       // an sRGB-encoded value
#define BR_PROBE_HASH 53       // a 64-bit word
#define BR_PROBE_TAIL_MASS 54  // straight tail: mass, newtonian (0, 1); at o relative, along d
#define BR_PROBE_TAIL_NEWTON 55
#define BR_PROBE_LAUNCH_POS 56  // launch state: position (3) and direction (3)
#define BR_PROBE_LAUNCH_DIR 59
#define BR_PROBE_PIECE_A 62  // a piece [a, b] of the dopri5 step, for its chord departure bound
#define BR_PROBE_PIECE_B 63
#define BR_PROBE_INPUTS 64

// Outputs.
#define BR_PROBE_RHS 64          // dx (4), dp (4), H (1) at (x, p)
#define BR_PROBE_HAMILTONIAN 73  // H(x, p) alone
#define BR_PROBE_Y5 74           // dopri5: y5 (8), err = y5 - y4 (8), k7 = f(y5) (8), H(y5)
#define BR_PROBE_ERROR 82
#define BR_PROBE_K7 90
#define BR_PROBE_H5 98
#define BR_PROBE_DENSE 99  // the dense output at theta (8)
#define BR_PROBE_STEP_SCALE_OUT 107
#define BR_PROBE_CAPTURED 108     // the capturing mass, -1 for none
#define BR_PROBE_MASS_RADIUS 109  // of masses 0 and 1 (2)
#define BR_PROBE_NULL 111         // f, l_i (local frame) of masses 0 and 1 (2 x 4)
#define BR_PROBE_NORM 119
#define BR_PROBE_CONTROL 120  // rejected factor, log argument, exponent, accepted factor, next step
#define BR_PROBE_SPHERE 125   // hit, t0, t1
#define BR_PROBE_PLANE 128    // hit, t
#define BR_PROBE_SDF 130      // value, normal (3)
#define BR_PROBE_SKY 134  // square wave, its integral, its mean, sRGB decoded, star sigma, cut-off
#define BR_PROBE_HASH_OUT 140     // splitmix64 (bits), 53-bit and 24-bit units
#define BR_PROBE_TAIL 143         // turn, toward (3)
#define BR_PROBE_LAUNCH 147       // launched (0, 1), x (4), p (4)
#define BR_PROBE_CHORD_BOUND 156  // the dense output's chord departure bound on the piece

// Light from matter (emission.h, cie.h): its inputs, then what the kernel writes.
#define BR_PROBE_EMIT_X 160     // a local disk point (3) ...
#define BR_PROBE_EMIT_P 163     // ... a covariant momentum (p_t, p_i) (4) ...
#define BR_PROBE_EMIT_MASS 167  // ... the mass M, a, the orbit's sense (+-1) ...
#define BR_PROBE_EMIT_A 168
#define BR_PROBE_EMIT_ORBIT 169
#define BR_PROBE_EMIT_R 170  // ... a radius, the inner edge and the signed spin of the flux
#define BR_PROBE_EMIT_R0 171
#define BR_PROBE_EMIT_SPIN 172
#define BR_PROBE_EMIT_KELVIN 173  // ... a temperature and the reference one ...
#define BR_PROBE_EMIT_REF 174
#define BR_PROBE_EMIT_GTT 175  // ... and a g_tt < 0
#define BR_PROBE_EMISSION 176  // Omega, u^t, p.u with the disk matter and the static observer, g
#define BR_PROBE_FLUX 181      // the Page-Thorne flux (float)
#define BR_PROBE_COLOR 182     // blackbody colour (3) and XYZ (3) (float)
#define BR_PROBE_STRIDE 192

#endif  // BENDRAY_SHARED_PROBE_LAYOUT_H
