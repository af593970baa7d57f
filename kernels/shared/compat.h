// Lets one header be both C++ (GLM, double precision) and GLSL (compute kernels).
//
// Shared physics headers use `real`, `rvec3`, `rvec4`, the BR_IN/BR_OUT/BR_INOUT
// parameter qualifiers, BR_INLINE for functions, BR_CONST for constants and `R(x)` for
// literals, and wrap their content in BR_NAMESPACE_BEGIN / BR_NAMESPACE_END. In GLSL,
// define BR_FP32 before including to compute in float instead of double.
//
// Functions of a whole state (the Runge-Kutta stage combinations) are written once for
// any state type: BR_STATE_TEMPLATE before them, BrState for the state and BrScalar for
// the step; in C++ they are templates (a GeodesicState, a block of rays side by side), in
// GLSL functions of one rvec4 (called for x and for p).
//
// The sky's functions use `sreal` / `svec3` and `SR(x)`: double in C++, float in the
// kernels (which shade in float), double where a kernel defines BR_SKY_FP64 (the probe).
//
// The emission's functions (emission.h, cie.h: logarithms, cosines, exponentials, which
// GLSL has in float only) use `freal` / `fvec3` and `FR(x)`: double in C++, float in
// every kernel. A constant table is BR_TABLE_BEGIN(type, name, size) values... BR_TABLE_END.
//
// Primitives whose two languages differ: isFiniteReal, copySign (the sign bit of y),
// hypotReal (std::hypot in C++; the plain root of the sum of squares in GLSL, which has
// no hypot).
//
// BR_DONT_UNROLL before a loop keeps it rolled in the kernels ([[dont_unroll]] of
// GL_EXT_control_flow_attributes, which every kernel enables); nothing in C++.
#ifndef BENDRAY_SHARED_COMPAT_H
#define BENDRAY_SHARED_COMPAT_H

#ifdef __cplusplus

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace bendray::shared {
using real = double;
using rvec3 = glm::dvec3;
using rvec4 = glm::dvec4;
using sreal = double;
using svec3 = glm::dvec3;
using freal = double;
using fvec3 = glm::dvec3;
using std::uint64_t;
using uint = std::uint32_t;
using glm::cross;
using glm::dot;
using glm::length;
using glm::normalize;
using std::abs;
using std::acos;
using std::clamp;
using std::cos;
using std::exp;
using std::floor;
using std::log;
using std::max;
using std::min;
using std::pow;
using std::sqrt;
// Constants: R(0.5) is a double in C++ (a function, not a macro, so nothing leaks into
// code that includes these headers) and a real(...) conversion in GLSL.
constexpr double R(double x) { return x; }
constexpr double SR(double x) { return x; }
constexpr double FR(double x) { return x; }
inline bool isFiniteReal(double x) { return std::isfinite(x); }
inline double copySign(double x, double y) { return std::copysign(x, y); }
inline double hypotReal(double x, double y) { return std::hypot(x, y); }
}  // namespace bendray::shared

#define BR_NAMESPACE_BEGIN namespace bendray::shared {
#define BR_NAMESPACE_END }
#define BR_IN(T) const T&
#define BR_OUT(T) T&
#define BR_INOUT(T) T&
#define BR_INLINE inline
#define BR_CONST constexpr
#define BR_STATE_TEMPLATE template <class BrState, class BrScalar = double>
#define BR_DONT_UNROLL
#define BR_TABLE_BEGIN(type, name, size) constexpr type name[size] = {
#define BR_TABLE_END \
  }                  \
  ;

#else  // GLSL

#ifdef BR_FP32
#define real float
#define rvec3 vec3
#define rvec4 vec4
#define R(x) float(x)
#else
#define real double
#define rvec3 dvec3
#define rvec4 dvec4
#define R(x) double(x)
#endif
#ifdef BR_SKY_FP64
#define sreal double
#define svec3 dvec3
#define SR(x) double(x)
#else
#define sreal float
#define svec3 vec3
#define SR(x) float(x)
#endif
#define freal float
#define fvec3 vec3
#define FR(x) float(x)
#define BR_NAMESPACE_BEGIN
#define BR_NAMESPACE_END
#define BR_IN(T) T
#define BR_OUT(T) out T
#define BR_INOUT(T) inout T
#define BR_INLINE
#define BR_CONST const
#define BR_STATE_TEMPLATE
#define BrState rvec4
#define BrScalar real
#define BR_TABLE_BEGIN(type, name, size) const type name[size] = type[size](
#define BR_TABLE_END );
#define BR_DONT_UNROLL [[dont_unroll]]

bool isFiniteReal(real x) { return !(isnan(x) || isinf(x)); }
#ifdef BR_FP32
real copySign(real x, real y) {
  return (floatBitsToUint(y) & 0x80000000u) != 0u ? -abs(x) : abs(x);
}
#else
real copySign(real x, real y) {
  return (unpackDouble2x32(y).y & 0x80000000u) != 0u ? -abs(x) : abs(x);
}
#endif
real hypotReal(real x, real y) { return sqrt(x * x + y * y); }

#endif

#endif  // BENDRAY_SHARED_COMPAT_H
