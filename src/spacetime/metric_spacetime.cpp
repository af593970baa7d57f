#include "spacetime/metric_spacetime.h"

#include "core/error.h"

namespace bendray {

namespace {

// Gauss-Jordan inverse with partial pivoting; works for any field-like scalar.
template <class T>
std::array<std::array<T, 4>, 4> invert4(std::array<std::array<T, 4>, 4> a) {
  std::array<std::array<T, 4>, 4> inv{};
  for (int i = 0; i < 4; ++i) inv[i][i] = T(1.0);
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::abs(valueOf(a[r][c])) > std::abs(valueOf(a[pivot][c]))) pivot = r;
    if (valueOf(a[pivot][c]) == 0.0) throw RuntimeError("metric is singular");
    std::swap(a[c], a[pivot]);
    std::swap(inv[c], inv[pivot]);
    const T k = T(1.0) / a[c][c];
    for (int j = 0; j < 4; ++j) {
      a[c][j] = a[c][j] * k;
      inv[c][j] = inv[c][j] * k;
    }
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      const T m = a[r][c];
      for (int j = 0; j < 4; ++j) {
        a[r][j] = a[r][j] - m * a[c][j];
        inv[r][j] = inv[r][j] - m * inv[c][j];
      }
    }
  }
  return inv;
}

DualPoint seed(const dvec4& x) {
  return {Dual4::variable(x.x, 0), Dual4::variable(x.y, 1), Dual4::variable(x.z, 2),
          Dual4::variable(x.w, 3)};
}

}  // namespace

MetricSpacetime::MetricSpacetime(MetricFunction metric, ModelKind kind,
                                 const std::vector<MassSpec>& masses)
    : metric_(std::move(metric)), kind_(kind) {
  KerrSchildSpacetime helper(masses, kind == ModelKind::Kerr);
  masses_ = helper.masses();
}

DualMatrix MetricSpacetime::inverseAt(const dvec4& x) const { return invert4(metric_(seed(x))); }

void MetricSpacetime::derivatives(const GeodesicState& s, GeodesicState& ds) const {
  const DualMatrix ginv = inverseAt(s.x);
  // dx^mu/dl = g^{mu nu} p_nu;  dp_mu/dl = -1/2 d_mu g^{ab} p_a p_b.
  dvec4 velocity(0.0), force(0.0);
  for (int a = 0; a < 4; ++a) {
    for (int b = 0; b < 4; ++b) {
      const double pp = s.p[a] * s.p[b];
      velocity[a] += ginv[a][b].v * s.p[b];
      for (int mu = 0; mu < 4; ++mu) force[mu] -= 0.5 * ginv[a][b].d[mu] * pp;
    }
  }
  ds.x = velocity;
  ds.p = force;
}

double MetricSpacetime::hamiltonian(const GeodesicState& s) const {
  const dmat4 g = inverseMetric(s.x);
  double h = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) h += g[a][b] * s.p[a] * s.p[b];
  return 0.5 * h;
}

dmat4 MetricSpacetime::inverseMetric(const dvec4& x) const {
  const DualMatrix ginv = inverseAt(x);
  dmat4 out;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) out[a][b] = ginv[a][b].v;
  return out;
}

dmat4 MetricSpacetime::metric(const dvec4& x) const {
  const DualMatrix g = metric_(seed(x));
  dmat4 out;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) out[a][b] = g[a][b].v;
  return out;
}

MetricFunction kerrSchildMetricFunction(const std::vector<MassSpec>& masses, bool withSpin) {
  return [masses, withSpin](const DualPoint& x) {
    DualMatrix g{};
    g[0][0] = Dual4(-1.0);
    for (int i = 1; i < 4; ++i) g[i][i] = Dual4(1.0);
    for (const MassSpec& m : masses) {
      const Frame fr = Frame::fromAxis(m.axis);
      const double a = withSpin ? m.spin * m.mass : 0.0;
      const Dual4 dx = x[1] - m.position.x, dy = x[2] - m.position.y, dz = x[3] - m.position.z;
      // Local coordinates: rows of the frame.
      const Dual4 lx = dx * fr.e1.x + dy * fr.e1.y + dz * fr.e1.z;
      const Dual4 ly = dx * fr.e2.x + dy * fr.e2.y + dz * fr.e2.z;
      const Dual4 lz = dx * fr.e3.x + dy * fr.e3.y + dz * fr.e3.z;
      const Dual4 w = lx * lx + ly * ly + lz * lz - a * a;
      const Dual4 r = sqrt(0.5 * w + sqrt(0.25 * w * w + a * a * lz * lz));
      const Dual4 s = r * r + a * a;
      const Dual4 f = 2.0 * m.mass * r * r * r / (r * r * r * r + a * a * lz * lz);
      const Dual4 l1 = (r * lx + a * ly) / s, l2 = (r * ly - a * lx) / s, l3 = lz / r;
      // Back to world components of the spatial covector.
      std::array<Dual4, 4> l = {Dual4(1.0), l1 * fr.e1.x + l2 * fr.e2.x + l3 * fr.e3.x,
                                l1 * fr.e1.y + l2 * fr.e2.y + l3 * fr.e3.y,
                                l1 * fr.e1.z + l2 * fr.e2.z + l3 * fr.e3.z};
      for (int mu = 0; mu < 4; ++mu)
        for (int nu = 0; nu < 4; ++nu) g[mu][nu] += f * l[mu] * l[nu];
    }
    return g;
  };
}

}  // namespace bendray
