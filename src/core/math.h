// Math aliases over GLM used by the whole engine (double precision throughout the CPU
// reference; the GPU path chooses its own precision in kernels/).
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <limits>
#include <numbers>

namespace bendray {

using glm::dmat3;
using glm::dmat4;
using glm::dvec2;
using glm::dvec3;
using glm::dvec4;
using glm::ivec2;
using glm::vec3;
using glm::vec4;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

inline bool isFinite(const dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline bool isFinite(const dvec4& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

// An orthonormal basis whose third vector is `axis` (unit). Rows of the returned matrix
// map world vectors to the local frame: local = basis * world (GLM is column-major, so
// the rows are stored transposed; use toLocal/toWorld below).
struct Frame {
  dvec3 e1{1, 0, 0}, e2{0, 1, 0}, e3{0, 0, 1};

  static Frame fromAxis(const dvec3& axis) {
    Frame f;
    f.e3 = glm::normalize(axis);
    // Duff et al. 2017, "Building an Orthonormal Basis, Revisited" (JCGT 6(1)).
    const double sign = std::copysign(1.0, f.e3.z);
    const double a = -1.0 / (sign + f.e3.z);
    const double b = f.e3.x * f.e3.y * a;
    f.e1 = dvec3(1.0 + sign * f.e3.x * f.e3.x * a, sign * b, -sign * f.e3.x);
    f.e2 = dvec3(b, sign + f.e3.y * f.e3.y * a, -f.e3.y);
    return f;
  }
  dvec3 toLocal(const dvec3& v) const {
    return {glm::dot(e1, v), glm::dot(e2, v), glm::dot(e3, v)};
  }
  dvec3 toWorld(const dvec3& v) const { return e1 * v.x + e2 * v.y + e3 * v.z; }
};

}  // namespace bendray
