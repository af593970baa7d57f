// The probe kernel: one rk4 step on the GPU against the CPU's.
#include "geodesic/camera.h"
#include "geodesic/integrators.h"
#include "loader/scene_loader.h"
#include "spacetime/orbits.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// Canonical rays, one rk4 step on the GPU against the CPU's rk4Step.
TEST(Probe, Rk4StepMatchesTheCpuInFp64) {
  REQUIRE_DEVICE();
  for (const double spin : {0.0, 0.9}) {
    Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
    scene.vulkan.precision = VulkanPrecision::Fp64;
    scene.spacetime.model = spin > 0 ? ModelKind::Kerr : ModelKind::Schwarzschild;
    scene.spacetime.masses[0].spin = spin;
    scene.spacetime.masses[0].axis = dvec3(0, 0, 1);
    VulkanRenderer renderer(scene, validated());
    const Spacetime& st = renderer.spacetime();
    std::vector<GeodesicState> states;
    std::vector<double> steps;
    // The r = 3M photon orbit (Schwarzschild) or the prograde equatorial photon orbit.
    const double rOrbit = photonOrbitRadius(1.0, spin, true);
    // Kerr-Schild radius r at x on the equator: x^2 = r^2 + a^2.
    states.push_back(rayFromPoint(st, dvec3(std::sqrt(rOrbit * rOrbit + spin * spin), 0, 0), dvec3(0, 1, 0)));
    steps.push_back(0.05);
    // Weak-field deflection: b = 1000 M, far upstream.
    states.push_back(rayFromPoint(st, dvec3(-1e5, 1000, 0), dvec3(1, 0, 0)));
    steps.push_back(500.0);
    // A steep one near the horizon and an off-plane one.
    states.push_back(rayFromPoint(st, dvec3(2.5, 1.0, 1.5), dvec3(-0.3, 0.5, -0.8)));
    steps.push_back(0.01);
    states.push_back(rayFromPoint(st, dvec3(10, -3, 7), dvec3(0.2, 0.9, 0.1)));
    steps.push_back(0.3);
    const auto gpu = renderer.probeRk4(states, steps);
    for (std::size_t k = 0; k < states.size(); ++k) {
      const GeodesicState cpu =
          visitSpacetime(st, [&](const auto& s) { return rk4Step(s, states[k], evalRhs(s, states[k]), steps[k]); });
      for (int c = 0; c < 4; ++c) {
        EXPECT_NEAR(gpu[k].x[c], cpu.x[c], 1e-12 * std::max(1.0, std::abs(cpu.x[c]))) << "spin " << spin << " ray " << k;
        EXPECT_NEAR(gpu[k].p[c], cpu.p[c], 1e-12 * std::max(1.0, std::abs(cpu.p[c]))) << "spin " << spin << " ray " << k;
      }
      // The step did something: a wrong right-hand side cannot pass by standing still.
      EXPECT_GT(glm::length(dvec3(cpu.x.y, cpu.x.z, cpu.x.w) - dvec3(states[k].x.y, states[k].x.z, states[k].x.w)), 0);
    }
    EXPECT_EQ(renderer.context().validationErrors() + renderer.context().validationWarnings(), 0);
  }
}

}  // namespace
}  // namespace bendray
