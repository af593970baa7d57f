// Lets one header be both C++ (GLM, double precision) and GLSL (compute kernels).
//
// Shared physics headers use `real`, `rvec3`, `rvec4`, the BR_IN/BR_OUT/BR_INOUT
// parameter qualifiers, BR_INLINE for functions and `R(x)` for constants, and wrap their
// content in BR_NAMESPACE_BEGIN / BR_NAMESPACE_END. In GLSL, define BR_FP32 before
// including to compute in float instead of double.
#ifndef BENDRAY_SHARED_COMPAT_H
#define BENDRAY_SHARED_COMPAT_H

#ifdef __cplusplus

#include <glm/glm.hpp>

#include <cmath>

namespace bendray::shared {
using real = double;
using rvec3 = glm::dvec3;
using rvec4 = glm::dvec4;
using glm::cross;
using glm::dot;
using glm::length;
using glm::normalize;
using std::abs;
using std::sqrt;
// Constants: R(0.5) is a double in C++ (a function, not a macro, so nothing leaks into
// code that includes these headers) and a real(...) conversion in GLSL.
constexpr double R(double x) { return x; }
}  // namespace bendray::shared

#define BR_NAMESPACE_BEGIN namespace bendray::shared {
#define BR_NAMESPACE_END }
#define BR_IN(T) const T&
#define BR_OUT(T) T&
#define BR_INOUT(T) T&
#define BR_INLINE inline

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
#define BR_NAMESPACE_BEGIN
#define BR_NAMESPACE_END
#define BR_IN(T) T
#define BR_OUT(T) out T
#define BR_INOUT(T) inout T
#define BR_INLINE

#endif

#endif  // BENDRAY_SHARED_COMPAT_H
