#include "spacetime/observer.h"

#include "core/error.h"
#include "spacetime/orbits.h"

#include <fmt/format.h>
#include <shared/kerr_schild.h>

namespace bendray {

namespace {

double inner(const dmat4& g, const dvec4& a, const dvec4& b) {
  double s = 0;
  for (int mu = 0; mu < 4; ++mu)
    for (int nu = 0; nu < 4; ++nu) s += g[mu][nu] * a[mu] * b[nu];
  return s;
}

dvec4 lower(const dmat4& g, const dvec4& v) {
  dvec4 out(0.0);
  for (int mu = 0; mu < 4; ++mu)
    for (int nu = 0; nu < 4; ++nu) out[mu] += g[mu][nu] * v[nu];
  return out;
}

}  // namespace

Tetrad observerTetrad(const Spacetime& st, const dvec3& position, const dvec3& forward,
                      const dvec3& up) {
  for (std::size_t i = 0; i < st.masses().size(); ++i) {
    const MassTerm& m = st.masses()[i];
    if (m.captureRadius <= 0 || st.isNewtonian()) continue;
    const double rPlus = horizonRadius(m.mass, m.a / m.mass);
    const double r = st.massRadius(static_cast<int>(i), position);
    if (r <= rPlus)
      throw RuntimeError(fmt::format(
          "the observer at ({}, {}, {}) is inside the horizon of mass {} (r = {:.6g} <= r+ = {:.6g}): "
          "no static observer or ZAMO exists there",
          position.x, position.y, position.z, i, r, rPlus));
  }

  Tetrad t;
  t.position = dvec4(0.0, position);
  const dmat4 g = st.metric(t.position);
  t.metric = g;
  if (g[0][0] < 0) {
    t.kind = ObserverKind::Static;
    t.u = dvec4(1.0 / std::sqrt(-g[0][0]), 0, 0, 0);
  } else {
    // Inside an ergoregion: the zero-angular-momentum observer u_mu = -alpha delta^t_mu.
    t.kind = ObserverKind::Zamo;
    const dmat4 ginv = st.inverseMetric(t.position);
    const double alpha = 1.0 / std::sqrt(-ginv[0][0]);
    t.u = -alpha * dvec4(ginv[0][0], ginv[0][1], ginv[0][2], ginv[0][3]);
  }
  auto project = [&](const dvec3& d) {
    const dvec4 v(0.0, d);
    return v + inner(g, t.u, v) * t.u;
  };
  auto normalized = [&](const dvec4& v) { return v / std::sqrt(inner(g, v, v)); };
  const dvec3 f = glm::normalize(forward);
  const dvec3 rgt = glm::normalize(glm::cross(f, up));
  const dvec3 trueUp = glm::cross(rgt, f);
  t.forward = normalized(project(f));
  dvec4 eu = project(trueUp);
  eu -= inner(g, eu, t.forward) * t.forward;
  t.up = normalized(eu);
  dvec4 er = project(rgt);
  er -= inner(g, er, t.forward) * t.forward + inner(g, er, t.up) * t.up;
  t.right = normalized(er);
  return t;
}

GeodesicState backwardRayState(const Spacetime& st, const Tetrad& tetrad, const dvec3& n) {
  GeodesicState s;
  s.x = tetrad.position;
  const dvec4 spatial = n.x * tetrad.right + n.y * tetrad.up + n.z * tetrad.forward;
  if (st.isNewtonian()) {
    // No metric: the paper's unit-speed particle leaves along the world direction.
    s.p = dvec4(0.0, glm::normalize(dvec3(spatial.y, spatial.z, spatial.w)));
    return s;
  }
  // k = u - n is the arriving photon; trace p = -k (lowered).
  s.p = lower(tetrad.metric, -tetrad.u + spatial);
  return s;
}

double photonEnergy(const GeodesicState& s) { return s.p.x; }

double photonAngularMomentum(const Spacetime& st, const GeodesicState& s, int massIndex) {
  dvec3 x(s.x.y, s.x.z, s.x.w);
  dvec3 p(s.p.y, s.p.z, s.p.w);
  if (massIndex >= 0 && massIndex < static_cast<int>(st.masses().size())) {
    const MassTerm& m = st.masses()[massIndex];
    x = m.frame.toLocal(x - m.center);
    p = m.frame.toLocal(p);
  }
  return -(x.x * p.y - x.y * p.x);
}

double carterConstant(const Spacetime& st, const GeodesicState& s) {
  BENDRAY_CHECK(st.masses().size() == 1, "Carter's constant needs exactly one mass");
  const MassTerm& m = st.masses()[0];
  const dvec3 x = m.frame.toLocal(dvec3(s.x.y, s.x.z, s.x.w) - m.center);
  const dvec3 p = m.frame.toLocal(dvec3(s.p.y, s.p.z, s.p.w));
  const double a = m.a;
  const double r = shared::kerrSchildRadius(x, a);
  const double cosT = x.z / r;
  const double sin2 = 1.0 - cosT * cosT;
  const double sinT = std::sqrt(sin2);
  // x + i y = (r + i a) sin(theta) e^{i phi}, z = r cos(theta):
  // p_theta = cot(theta) (x p_x + y p_y) - r sin(theta) p_z  (same in BL and KS).
  const double pTheta = cosT / sinT * (x.x * p.x + x.y * p.y) - r * sinT * p.z;
  const double lz = x.x * p.y - x.y * p.x;
  const double e = s.p.x;
  return pTheta * pTheta + cosT * cosT * (lz * lz / sin2 - a * a * e * e);
}

}  // namespace bendray
