// The stateless hash of the sample jitter both renderers draw (src/cpu/cpu_renderer.cpp,
// the render kernel's main): splitmix64's finalizer (Steele, Lea & Flood 2014, "Fast
// splittable pseudorandom number generators", OOPSLA), and its bits as a number in
// [0, 1). GLSL needs GL_EXT_shader_explicit_arithmetic_types_int64 before including.
#ifndef BENDRAY_SHARED_HASH_H
#define BENDRAY_SHARED_HASH_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// The constants' suffix `ul`: uint64_t in GLSL, unsigned long in C++ (64 bits where the
// engine builds, checked below).
#ifdef __cplusplus
static_assert(sizeof(unsigned long) == sizeof(uint64_t),
              "the hash's constants need a 64-bit unsigned long");
#endif

BR_INLINE uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ul;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ul;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBul;
  return x ^ (x >> 31);
}

#if defined(__cplusplus) || !defined(BR_FP32)
// The top 53 bits of x as a double in [0, 1) (2^-53 steps).
BR_INLINE double unitFromBits53(uint64_t x) {
  return double(x >> 11) * (R(1.0) / R(9007199254740992.0));
}
#endif
// The top 24 bits as a float in [0, 1) (2^-24 steps): the fp32 kernel's.
BR_INLINE float unitFromBits24(uint64_t x) { return float(uint(x >> 40)) * (1.0f / 16777216.0f); }

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_HASH_H
