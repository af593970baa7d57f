#include "geodesic/integrators.h"

namespace bendray {

void DenseStep::setHermite(const GeodesicState& y0, const GeodesicState& f0, const GeodesicState& y1,
                           const GeodesicState& f1, double h) {
  dopri_ = false;
  c1_ = y0;
  c2_ = y1;
  c3_ = h * f0;
  c4_ = h * f1;
}

void DenseStep::setDopri5(const GeodesicState& y0, const Dopri5Result& r, double h) {
  // Hairer, Norsett & Wanner (Solving ODEs I, sec. II.6, code DOPRI5: "dense output of
  // Shampine 1986").
  constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                   d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                   d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
  dopri_ = true;
  c1_ = y0;
  c2_ = r.y5 + (-1.0) * y0;
  c3_ = h * r.k1 + (-1.0) * c2_;
  c4_ = c2_ + (-h) * r.k7 + (-1.0) * c3_;
  c5_ = h * (d1 * r.k1 + d3 * r.k3 + d4 * r.k4 + d5 * r.k5 + d6 * r.k6 + d7 * r.k7);
}

GeodesicState DenseStep::state(double t) const {
  if (dopri_) {
    const double u = 1.0 - t;
    return c1_ + t * (c2_ + u * (c3_ + t * (c4_ + u * c5_)));
  }
  // Cubic Hermite basis.
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2,
               h11 = t3 - t2;
  return h00 * c1_ + h10 * c3_ + h01 * c2_ + h11 * c4_;
}

dvec3 DenseStep::position(double t) const {
  const GeodesicState s = state(t);
  return dvec3(s.x.y, s.x.z, s.x.w);
}

}  // namespace bendray
