// Geodesic kernels: integration steps per second per core for every integrator x metric,
// and the cost of one right-hand side, hand-written against automatic derivatives.
// Run: build/release/bendray_bench --benchmark_filter=... (see docs/benchmarks.md).
#include "cpu/cpu_renderer.h"
#include "geodesic/integrators.h"
#include "geodesic/tracer.h"
#include "loader/scene_loader.h"
#include "spacetime/kerr_schild_lanes.h"
#include "spacetime/metric_spacetime.h"
#include "spacetime/observer.h"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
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
      return std::make_unique<MetricSpacetime>(kerrSchildMetricFunction(oneHole(0.9), true),
                                               ModelKind::Kerr, oneHole(0.9));
  }
}
const char* kNames[] = {"newtonian", "schwarzschild", "kerr", "kerr_autodiff"};

// A fan of camera rays from r = 30 past the hole (most bend strongly, some are captured).
std::vector<GeodesicState> fan(const Spacetime& st) {
  const Tetrad cam = observerTetrad(st, dvec3(0, 2, -30), dvec3(0, -2, 30), dvec3(0, 1, 0));
  std::vector<GeodesicState> rays;
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i)
      rays.push_back(backwardRayState(
          st, cam, glm::normalize(dvec3(-0.3 + 0.6 * i / 7, -0.2 + 0.4 * j / 7, 1.0))));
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
                    static_cast<int>(IntegratorKind::Gl4),
                    static_cast<int>(IntegratorKind::Dopri5)},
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
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(rays.size()));
  state.SetLabel(kNames[state.range(0)]);
}
BENCHMARK(BM_RightHandSide)->DenseRange(0, 3);

// The Kerr right-hand side as the integrator sees it: each evaluation's input depends on
// the previous one's output (a dopri5 stage waits for the one before), so this measures
// latency where BM_RightHandSide (independent rays) measures throughput. Arg 1: with the
// Hamiltonian from the same terms (the step's last stage, FSAL).
void BM_KerrRightHandSideChained(benchmark::State& state) {
  const KerrSchildSpacetime st(oneHole(0.9), true);
  const std::vector<GeodesicState> rays = fan(st);
  const bool withHamiltonian = state.range(0) != 0;
  GeodesicState y = rays[27], d;
  double h = 0;
  for (auto _ : state) {
    if (withHamiltonian) st.derivatives(y, d, h);
    else st.derivatives(y, d);
    // A step too small to move the state (1e-30), but one the next call must wait for.
    y.x += 1e-30 * d.x;
    y.p += 1e-30 * (d.p + h);
  }
  benchmark::DoNotOptimize(y);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_KerrRightHandSideChained)->Arg(0)->Arg(1);

// The same chain, kKerrLanes rays side by side through the lanes' right-hand side
// (kerrSchildDerivativesLanes, with H; what traceGeodesics' lockstep lanes evaluate):
// items are single-ray right-hand sides, so the time per item compares with the chained
// one-ray benchmark above.
void BM_KerrRightHandSideLanes(benchmark::State& state) {
  const KerrSchildSpacetime st(oneHole(0.9), true);
  const std::vector<GeodesicState> rays = fan(st);
  GeodesicLanes y, d;
  LaneScalars h;
  for (int l = 0; l < kKerrLanes; ++l) y.setLane(l, rays[static_cast<std::size_t>(27 + 5 * l)]);
  for (auto _ : state) {
    kerrSchildDerivativesLanes(st, y, d, h);
    for (int c = 0; c < 8; ++c)
      for (int l = 0; l < kKerrLanes; ++l) y.v[c][l] += 1e-30 * (d.v[c][l] + h.v[l]);
  }
  benchmark::DoNotOptimize(y);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kKerrLanes);
}
BENCHMARK(BM_KerrRightHandSideLanes);

// Whole rays of the Gyoto comparison's frame (scenes/bench/kerr_disk.toml, dopri5 1e-6,
// render.accuracy 0.001, docs/benchmarks.md), every 8th pixel of every 8th row of the
// 512^2 frame, one thread: accepted steps per second, with the attempts (accepted +
// rejected) and queries per ray as counters. Arg 0: one ray at a time (traceGeodesic);
// 1: all of them through traceGeodesics (lockstep lanes, as the renderer traces a tile).
void BM_KerrDiskRays(benchmark::State& state) {
  const char* root = std::getenv("BENDRAY_SOURCE_DIR");  // run from the source root, or set it
  const std::filesystem::path file =
      std::filesystem::path(root ? root : ".") / "scenes/bench/kerr_disk.toml";
  const CpuRenderer renderer(
      loadScene(file, {"integrator.tolerance=1e-6", "render.accuracy=0.001"}));
  EmbreeScene::enableFlushToZero();
  std::vector<GeodesicState> rays;
  for (int j = 4; j < 512; j += 8)
    for (int i = 4; i < 512; i += 8) rays.push_back(renderer.camera().ray(i + 0.5, j + 0.5));
  std::int64_t steps = 0, rejected = 0, queries = 0;
  const bool lanes = state.range(0) != 0;
  std::vector<TraceResult> results(rays.size());
  for (auto _ : state) {
    if (lanes) {
      traceGeodesics(renderer.spacetime(), rays.data(), static_cast<int>(rays.size()),
                     renderer.traceOptions(), results.data());
    } else {
      for (std::size_t k = 0; k < rays.size(); ++k)
        results[k] = traceGeodesic(renderer.spacetime(), rays[k], renderer.traceOptions());
    }
    for (const TraceResult& res : results) {
      steps += res.steps;
      rejected += res.rejectedSteps;
      queries += res.segmentQueries;
    }
    benchmark::DoNotOptimize(results.data());
  }
  const double perRay =
      1.0 / (static_cast<double>(state.iterations()) * static_cast<double>(rays.size()));
  state.counters["steps_per_ray"] = static_cast<double>(steps) * perRay;
  state.counters["attempts_per_ray"] = static_cast<double>(steps + rejected) * perRay;
  state.counters["queries_per_ray"] = static_cast<double>(queries) * perRay;
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_KerrDiskRays)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
