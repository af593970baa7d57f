// The Vulkan renderer against the thin sphere between two masses
// (tests/geodesic/two_mass_gap.h): its first step's curve (the cubic Hermite interpolant
// of the step's ends) bends one way, then the other, its midpoint within about 1e-4 of
// its chord while the curve passes through a sphere 1e-3 from the chord. The step's
// chord departure bound (kernels/shared/chord_bound.h) cuts it into pieces that follow
// the curve into the sphere; the midpoint's deviation would have left it one chord that
// misses.
#include "geodesic/camera.h"
#include "geodesic/two_mass_gap.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

using namespace bendray;
using namespace bendray::testing;
using bendray::test::validated;

TEST(GpuChordBound, AThinSphereInTheGapThatTheStepsChordMissesIsHit) {
  REQUIRE_DEVICE();
  // The sphere where the CPU's curve of the same first step strays farthest from its
  // chord, of half that distance.
  const CpuRenderer bare(gapScene(dvec3(0.0), 0.0));
  const TraceResult path = bare.tracePixel(0.5, 0.5, true);
  ASSERT_GE(path.path.size(), 2u);
  DenseStep dense;
  firstGapStep(bare.spacetime(), path.path[0], dense);
  const Departure far = sampledDeparture(dense, 0.0, 1.0);
  ASSERT_GT(far.distance, 3 * kGapSegmentTolerance);
  const dvec3 center = dense.position(far.theta);
  const double radius = 0.5 * far.distance;
  for (const VulkanPrecision precision : {VulkanPrecision::Fp64, VulkanPrecision::Fp32}) {
    Scene scene = gapScene(center, radius);
    scene.vulkan.precision = precision;
    VulkanRenderer gpu(scene, validated());
    const Film film = gpu.render();
    const char* name = precision == VulkanPrecision::Fp64 ? "fp64" : "fp32";
    EXPECT_EQ(film.get(0, 0).fate, Fate::Hit) << name;
    EXPECT_EQ(film.get(0, 0).id, 0) << name;
    EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0) << name;
  }
}
