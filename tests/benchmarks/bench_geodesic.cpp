// Geodesic kernels: integration steps per second per core for every integrator x metric,
// and the cost of one right-hand side, hand-written against automatic derivatives.
// Run: build/release/bendray_bench --benchmark_filter=... (see docs/benchmarks.md).
#include "geodesic/integrators.h"
#include "geodesic/tracer.h"
#include "spacetime/metric_spacetime.h"
#include "spacetime/observer.h"

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

using namespace bendray;

namespace {

std::vector<MassSpec> oneHole(double spin) {
  MassSpec m;
  m.mass = 1;
  m.spin = spin;
  m.axis = glm::normalize(dvec3(0.1, 1.0, 0.2));
  return {m};
}

std::unique_ptr<Spacetime> makeBench(int which) {
  switch (which) {
    case 0: return std::make_unique<NewtonianSpacetime>(oneHole(0));
    case 1: return std::make_unique<KerrSchildSpacetime>(oneHole(0), false);
    case 2: return std::make_unique<KerrSchildSpacetime>(oneHole(0.9), true);
    default:
      return std::make_unique<MetricSpacetime>(kerrSchildMetricFunction(oneHole(0.9), true), ModelKind::Kerr,
                                               oneHole(0.9));
  }
}
const char* kNames[] = {"newtonian", "schwarzschild", "kerr", "kerr_autodiff"};

// A fan of camera rays from r = 30 past the hole (most bend strongly, some are captured).
std::vector<GeodesicState> fan(const Spacetime& st) {
  const Tetrad cam = observerTetrad(st, dvec3(0, 2, -30), dvec3(0, -2, 30), dvec3(0, 1, 0));
  std::vector<GeodesicState> rays;
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i)
      rays.push_back(backwardRayState(st, cam, glm::normalize(dvec3(-0.3 + 0.6 * i / 7, -0.2 + 0.4 * j / 7, 1.0))));
  return rays;
}

void BM_Trace(benchmark::State& state) {
  const auto method = static_cast<IntegratorKind>(state.range(0));
  const std::unique_ptr<Spacetime> st = makeBench(static_cast<int>(state.range(1)));
  const std::vector<GeodesicState> rays = fan(*st);
  TraceOptions opt;
  opt.integrator.method = method;
  opt.integrator.step = 0.05;
  opt.integrator.tolerance = 1e-8;
  std::int64_t steps = 0;
  for (auto _ : state) {
    for (const GeodesicState& r : rays) {
      const TraceResult res = traceGeodesic(*st, r, opt);
      steps += res.steps;
      benchmark::DoNotOptimize(res.escapeDirection);
    }
  }
  state.SetItemsProcessed(steps);
  state.SetLabel(std::string(toString(method)) + "/" + kNames[state.range(1)]);
}
BENCHMARK(BM_Trace)
    ->ArgsProduct({{static_cast<int>(IntegratorKind::Euler), static_cast<int>(IntegratorKind::Rk4),
                    static_cast<int>(IntegratorKind::Gl4), static_cast<int>(IntegratorKind::Dopri5)},
                   {0, 1, 2, 3}})
    ->Unit(benchmark::kMillisecond);

void BM_RightHandSide(benchmark::State& state) {
  const std::unique_ptr<Spacetime> st = makeBench(static_cast<int>(state.range(0)));
  const std::vector<GeodesicState> rays = fan(*st);
  GeodesicState d;
  for (auto _ : state) {
    for (const GeodesicState& r : rays) {
      st->derivatives(r, d);
      benchmark::DoNotOptimize(d);
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(rays.size()));
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(BM_RightHandSide)->DenseRange(0, 3);

}  // namespace

BENCHMARK_MAIN();
