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

void checkOutsideHorizons(const Spacetime& st, const dvec3& position) {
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
}

// The static observer, or inside an ergoregion (g_tt >= 0) the observer at rest in the
// Kerr-Schild slicing, u_mu = -alpha delta^t_mu (zero angular momentum).
dvec4 staticOrSliceNormal(const Spacetime& st, const dvec4& x, const dmat4& g, ObserverKind& kind) {
  if (g[0][0] < 0) {
    kind = ObserverKind::Static;
    return dvec4(1.0 / std::sqrt(-g[0][0]), 0, 0, 0);
  }
  kind = ObserverKind::Zamo;
  const dmat4 ginv = st.inverseMetric(x);
  const double alpha = 1.0 / std::sqrt(-ginv[0][0]);
  return -alpha * dvec4(ginv[0][0], ginv[0][1], ginv[0][2], ginv[0][3]);
}

// The frame (forward, up, right) of `t.u` at the tetrad's position, as docs/conventions.md
// "Camera" specifies.
void buildFrame(Tetrad& t, const dvec3& forward, const dvec3& up) {
  const dmat4& g = t.metric;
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
}

const char* kindName(ObserverKind k) {
  switch (k) {
    case ObserverKind::Static: return "static";
    case ObserverKind::Zamo: return "zamo";
    case ObserverKind::Circular: return "circular";
    case ObserverKind::Infall: return "infall";
  }
  return "?";
}

// g^{mu nu} a_mu b_nu.
double innerCovector(const dmat4& ginv, const dvec4& a, const dvec4& b) {
  return inner(ginv, a, b);
}

dvec4 raise(const dmat4& ginv, const dvec4& w) { return lower(ginv, w); }

}  // namespace

Tetrad observerTetrad(const Spacetime& st, const dvec3& position, const dvec3& forward,
                      const dvec3& up) {
  checkOutsideHorizons(st, position);
  Tetrad t;
  t.position = dvec4(0.0, position);
  const dmat4 g = st.metric(t.position);
  t.metric = g;
  t.u = staticOrSliceNormal(st, t.position, g, t.kind);
  t.observer = t.u;
  buildFrame(t, forward, up);
  return t;
}

dvec4 observerVelocity(const Spacetime& st, const ObserverSettings& o, const dvec3& position) {
  checkOutsideHorizons(st, position);
  const dvec4 x(0.0, position);
  if (st.isNewtonian()) {
    if (o.kind != ObserverKind::Static)
      throw RuntimeError(fmt::format(
          "the newtonian model has no metric, so no \"{}\" observer: only the static camera",
          kindName(o.kind)));
    return dvec4(1, 0, 0, 0);
  }
  const dmat4 g = st.metric(x);
  if (o.kind == ObserverKind::Static) {
    ObserverKind k;
    if (g[0][0] >= 0 && o.explicitKind)
      throw RuntimeError(fmt::format(
          "no static observer exists at ({}, {}, {}): it lies inside an ergoregion (g_tt = {:.6g} "
          ">= 0), where staying at rest would be faster than light",
          position.x, position.y, position.z, g[0][0]));
    return staticOrSliceNormal(st, x, g, k);
  }
  if (st.masses().empty() && o.kind == ObserverKind::Zamo) return dvec4(1, 0, 0, 0);
  if (st.masses().size() != 1)
    throw RuntimeError(
        fmt::format("a \"{}\" observer is defined about one mass; the spacetime has {}",
                    kindName(o.kind), st.masses().size()));
  const MassTerm& m = st.masses()[0];
  const double M = m.mass, a = m.a;
  const dvec3 local = m.frame.toLocal(position - m.center);
  const double r = shared::kerrSchildRadius(local, a);
  const double sigma = r * r + a * a * (local.z / r) * (local.z / r);
  // d r (world components) of the Kerr-Schild radius r^4 - (|x|^2 - a^2) r^2 - a^2 z^2 = 0,
  // where x^2 + y^2 = (r^2 + a^2) sin^2(theta), z = r cos(theta): the Boyer-Lindquist r.
  const dvec3 gradLocal =
      dvec3(r * r * local.x, r * r * local.y, (r * r + a * a) * local.z) / (r * sigma);
  const dvec4 dr(0.0, m.frame.toWorld(gradLocal));
  const dvec4 dt(1, 0, 0, 0);
  const dmat4 ginv = st.inverseMetric(x);
  const double gtt = innerCovector(ginv, dt, dt), gtr = innerCovector(ginv, dt, dr),
               grr = innerCovector(ginv, dr, dr);
  switch (o.kind) {
    case ObserverKind::Zamo: {
      // u_phi = u_theta = 0 and u^r = 0: u_mu = -N (dt - (g^{tr}/g^{rr}) dr), which is
      // -alpha dt_BL (Bardeen, Press & Teukolsky 1972, eq. 3.2).
      const dvec4 w = dt - (gtr / grr) * dr;
      const double n2 = innerCovector(ginv, w, w);
      return raise(ginv, -w / std::sqrt(-n2));
    }
    case ObserverKind::Circular: {
      const double height = local.z;
      if (std::abs(height) > 1e-9 * r)
        throw RuntimeError(fmt::format(
            "a circular orbit lies in the equatorial plane of the mass; the camera is {:.6g} off it",
            height));
      // Keplerian angular velocity, Bardeen, Press & Teukolsky 1972, eq. 2.16:
      // Omega = +-sqrt(M) / (r^{3/2} +- a sqrt(M)), upper sign prograde.
      const double s = o.retrograde ? -1.0 : 1.0;
      const double omega = s * std::sqrt(M) / (std::pow(r, 1.5) + s * a * std::sqrt(M));
      // d/dphi, the rotation about the axis (x + iy = (r + ia) sin(theta) e^{i phi}).
      const dvec4 xiPhi(0.0, m.frame.toWorld(dvec3(-local.y, local.x, 0.0)));
      const dvec4 v = dt + omega * xiPhi;
      const double n2 = inner(g, v, v);
      if (n2 >= 0)
        throw RuntimeError(fmt::format(
            "no {} circular orbit exists at r = {:.6g}: inside the photon orbit r = {:.6g} it "
            "would be faster than light",
            o.retrograde ? "retrograde" : "prograde", r,
            photonOrbitRadius(M, a / M, !o.retrograde)));
      return v / std::sqrt(-n2);
    }
    case ObserverKind::Infall: {
      // Zero angular momentum (u_phi = 0), u_theta = 0 here, energy E = 1 from rest at
      // infinity or E = alpha(r0, theta), the ZAMO's at the starting radius r0 (there
      // u^r = 0: R(r0) = 0 of the radial equation, Carter 1968, with Q = a^2 cos^2(theta)
      // (1 - E^2)). u_mu = -E dt + q dr with g^{mu nu} u_mu u_nu = -1 and u^r < 0.
      double e = 1.0;
      if (o.infallFrom > 0) {
        if (o.infallFrom <= r)
          throw RuntimeError(fmt::format(
              "an infall from r0 = {:.6g} cannot pass the camera at r = {:.6g} (r0 must be larger)",
              o.infallFrom, r));
        const double r0 = o.infallFrom, c2 = (local.z / r) * (local.z / r);
        const double delta = r0 * r0 - 2 * M * r0 + a * a, sig = r0 * r0 + a * a * c2;
        const double big = (r0 * r0 + a * a) * (r0 * r0 + a * a) - a * a * delta * (1 - c2);
        e = std::sqrt(delta * sig / big);
      }
      const double disc = std::max(0.0, e * e * (gtr * gtr - grr * gtt) - grr);
      const double q = (e * gtr - std::sqrt(disc)) / grr;
      return raise(ginv, -e * dt + q * dr);
    }
    case ObserverKind::Static: break;
  }
  return dvec4(1, 0, 0, 0);
}

Tetrad observerTetrad(const Spacetime& st, const dvec3& position, const dvec3& forward,
                      const dvec3& up, const ObserverSettings& o) {
  const bool boosted = o.velocity != dvec3(0.0);
  if (st.isNewtonian() && boosted)
    throw RuntimeError(
        "the newtonian model has no metric, so a camera velocity cannot be applied to it");
  if (o.kind == ObserverKind::Static && !boosted) {
    if (o.explicitKind) observerVelocity(st, o, position);  // throws inside an ergoregion
    return observerTetrad(st, position, forward, up);
  }
  Tetrad t;
  t.position = dvec4(0.0, position);
  t.kind = o.kind;
  t.observer = observerVelocity(st, o, position);
  t.metric = st.metric(t.position);
  if (o.kind == ObserverKind::Static && t.metric[0][0] >= 0) t.kind = ObserverKind::Zamo;
  t.u = t.observer;
  buildFrame(t, forward, up);
  if (!boosted) return t;
  const double v2 = glm::dot(o.velocity, o.velocity);
  if (v2 >= 1)
    throw RuntimeError(
        fmt::format("a camera velocity needs |v| < 1; found |v| = {:.6g}", std::sqrt(v2)));
  const dmat4& g = t.metric;
  // The observer's rest-space axes along the world axes, Gram-Schmidt in the order x, y, z.
  dvec4 w(0.0);
  dvec4 axes[3];
  for (int i = 0; i < 3; ++i) {
    dvec4 e(0.0);
    e[i + 1] = 1.0;
    e += inner(g, t.observer, e) * t.observer;
    for (int j = 0; j < i; ++j) e -= inner(g, e, axes[j]) * axes[j];
    axes[i] = e / std::sqrt(inner(g, e, e));
    w += o.velocity[i] * axes[i];
  }
  const double gamma = 1.0 / std::sqrt(1.0 - v2);
  const dvec4 u0 = t.observer, u1 = gamma * (u0 + w);
  // The pure boost taking u0 to u1: L X = X + ((u0 + u1).X / (1 + gamma)) (u0 + u1)
  // - 2 (u0.X) u1, identity on what is orthogonal to both.
  auto boost = [&](const dvec4& v) {
    return v + (inner(g, u0 + u1, v) / (1.0 + gamma)) * (u0 + u1) - 2.0 * inner(g, u0, v) * u1;
  };
  t.u = u1;
  t.forward = boost(t.forward);
  t.up = boost(t.up);
  t.right = boost(t.right);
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
