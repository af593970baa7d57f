// The generic path: a spacetime given only by its metric g_{mu nu}(x). The Hamiltonian
// derivatives come from forward-mode automatic differentiation (dual numbers), so a new
// metric is one function. Slower than the hand-written Kerr-Schild terms, and the
// reference they are tested against.
#pragma once

#include "spacetime/dual.h"
#include "spacetime/spacetime.h"

#include <array>
#include <functional>

namespace bendray {

using Dual4 = Dual<4>;
using DualPoint = std::array<Dual4, 4>;  // (t, x, y, z)
using DualMatrix = std::array<std::array<Dual4, 4>, 4>;

// g_{mu nu}(x): lower-index metric, symmetric.
using MetricFunction = std::function<DualMatrix(const DualPoint&)>;

class MetricSpacetime final : public Spacetime {
 public:
  // `kind` is what the spacetime reports itself as (for capture and escape rules);
  // `masses` are used for step control and capture only, not for the metric.
  MetricSpacetime(MetricFunction metric, ModelKind kind, const std::vector<MassSpec>& masses);

  ModelKind kind() const override { return kind_; }
  bool generic() const override { return true; }
  void derivatives(const GeodesicState& s, GeodesicState& ds) const override;
  double hamiltonian(const GeodesicState& s) const override;
  dmat4 inverseMetric(const dvec4& x) const override;
  dmat4 metric(const dvec4& x) const override;

 private:
  DualMatrix inverseAt(const dvec4& x) const;
  MetricFunction metric_;
  ModelKind kind_;
};

// Kerr-Schild metric g = eta + sum f l (x) l, written only as g_{mu nu}(x), for any
// scalar type; with one mass it is the metric KerrSchildSpacetime integrates.
MetricFunction kerrSchildMetricFunction(const std::vector<MassSpec>& masses, bool withSpin);

}  // namespace bendray
