#include "geodesic/integrators.h"

#include <shared/chord_bound.h>

namespace bendray {

void DenseStep::setHermite(const GeodesicState& y0, const GeodesicState& f0,
                           const GeodesicState& y1, const GeodesicState& f1, double h) {
  dopri_ = false;
  c1_ = y0;
  c2_ = y1;
  c3_ = h * f0;
  c4_ = h * f1;
}

void DenseStep::setDopri5(const GeodesicState& y0, const Dopri5Result& r, double h) {
  // Hairer, Norsett & Wanner (Solving ODEs I, sec. II.6, code DOPRI5: "dense output of
  // Shampine 1986"): kernels/shared/dopri5.h.
  dopri_ = true;
  c1_ = y0;
  c2_ = shared::dopri5DenseC2(y0, r.y5);
  c3_ = shared::dopri5DenseC3(h, r.k1, c2_);
  c4_ = shared::dopri5DenseC4(h, r.k7, c2_, c3_);
  c5_ = shared::dopri5DenseC5(h, r.k1, r.k3, r.k4, r.k5, r.k6, r.k7);
}

GeodesicState DenseStep::state(double t) const {
  if (dopri_) return shared::dopri5Dense(c1_, c2_, c3_, c4_, c5_, t);
  // Cubic Hermite basis.
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2,
               h11 = t3 - t2;
  return h00 * c1_ + h10 * c3_ + h01 * c2_ + h11 * c4_;
}

double DenseStep::chordDepartureBound(double ta, double tb, const dvec3& chord) const {
  const auto xyz = [](const GeodesicState& s) { return dvec3(s.x.y, s.x.z, s.x.w); };
  if (dopri_) return shared::chordDepartureBound(xyz(c3_), xyz(c4_), xyz(c5_), chord, ta, tb);
  // The cubic Hermite interpolant in the same form (c5 = 0): c3 = h f0 - (y1 - y0),
  // c4 = 2 (y1 - y0) - h f0 - h f1.
  const dvec3 step = xyz(c2_) - xyz(c1_), v0 = xyz(c3_), v1 = xyz(c4_);
  return shared::chordDepartureBound(v0 - step, 2.0 * step - v0 - v1, dvec3(0.0), chord, ta, tb);
}

dvec3 DenseStep::position(double t) const {
  const GeodesicState s = state(t);
  return dvec3(s.x.y, s.x.z, s.x.w);
}

}  // namespace bendray
