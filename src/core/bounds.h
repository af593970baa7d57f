// An axis-aligned box, the one both backends use: the CPU's scene and instance bounds
// (Embree) and the GPU's BVH boxes and influence-region reach (pbrt-v4's Bounds3 is the
// model). Empty when lower > upper on any axis, as the default-constructed box is.
#pragma once

#include "core/math.h"

#include <limits>

namespace bendray {

template <typename Vec>
struct Bounds3 {
  using Scalar = typename Vec::value_type;

  Vec lower{std::numeric_limits<Scalar>::infinity()};
  Vec upper{-std::numeric_limits<Scalar>::infinity()};

  Bounds3() = default;
  Bounds3(const Vec& lo, const Vec& hi) : lower(lo), upper(hi) {}

  bool empty() const { return lower.x > upper.x || lower.y > upper.y || lower.z > upper.z; }
  void extend(const Vec& p) { lower = glm::min(lower, p), upper = glm::max(upper, p); }
  void extend(const Bounds3& b) {
    lower = glm::min(lower, b.lower), upper = glm::max(upper, b.upper);
  }
  // Corner c of 8: bit 0 picks upper.x, bit 1 upper.y, bit 2 upper.z.
  Vec corner(int c) const {
    return Vec((c & 1) ? upper.x : lower.x, (c & 2) ? upper.y : lower.y,
               (c & 4) ? upper.z : lower.z);
  }
};

using Bounds3d = Bounds3<dvec3>;
using Bounds3f = Bounds3<vec3>;

// The box of the box `b` under the affine map `m` (its 8 corners mapped).
inline Bounds3d transformBounds(const dmat4& m, const Bounds3d& b) {
  Bounds3d out;
  for (int c = 0; c < 8; ++c) out.extend(dvec3(m * dvec4(b.corner(c), 1.0)));
  return out;
}

}  // namespace bendray
