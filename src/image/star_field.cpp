// The procedural star field (star_field.h).
#include "image/star_field.h"

#include "core/error.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace bendray {
namespace {

constexpr int kN = StarField::kCellsPerFaceEdge;
constexpr double kCellWidth = 2.0 / kN;  // in gnomonic face coordinates u, v in [-1, 1]
// No two points of one cell are further apart in angle than in the (u, v) plane (the
// gnomonic metric has eigenvalues 1/(1+r²) and 1/(1+r²)², both <= 1), so half the
// cell's diagonal bounds the angle from its centre to any of its points.
const double kCellAngularRadius = std::sqrt(2.0) * kCellWidth / 2.0;
// A kernel exp(-kappa (1 - cos θ)) is cut off where it has fallen to e^-kCutoff
// (kernels/shared/sky.h).
constexpr double kCutoff = shared::kStarCutoff;

// Cube faces: outward normal and the directions of +u and +v on the face.
struct Face {
  dvec3 normal, u, v;
};
const std::array<Face, 6> kFaces = {{
    {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}},
    {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
    {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},
    {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
    {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},
    {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
}};

struct CellIndex {
  int face, i, j;
};
CellIndex splitCell(int cell) { return {cell / (kN * kN), cell % kN, (cell / kN) % kN}; }
int joinCell(int face, int i, int j) { return (face * kN + j) * kN + i; }
double cellLow(int i) { return -1.0 + kCellWidth * i; }

// Face of a direction (its largest component) and its gnomonic coordinates there.
void faceCoordinates(const dvec3& d, int& face, double& u, double& v) {
  const dvec3 a = glm::abs(d);
  if (a.x >= a.y && a.x >= a.z) face = d.x >= 0 ? 0 : 1;
  else if (a.y >= a.z) face = d.y >= 0 ? 2 : 3;
  else face = d.z >= 0 ? 4 : 5;
  const Face& f = kFaces[face];
  const double n = glm::dot(d, f.normal);
  u = glm::dot(d, f.u) / n;
  v = glm::dot(d, f.v) / n;
}

// SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
// generators", OOPSLA): a counter-based stream, good enough to scatter stars.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

// Poisson-distributed count with mean `mean`: Knuth's product of uniforms (TAOCP vol. 2,
// 3.4.1) for small means, a rounded normal (Box-Muller) for large ones.
int poisson(double mean, SplitMix64& rng) {
  if (mean <= 0) return 0;
  if (mean < 30) {
    const double limit = std::exp(-mean);
    int k = 0;
    double product = rng.uniform();
    while (product > limit) {
      ++k;
      product *= rng.uniform();
    }
    return k;
  }
  const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
  const double normal = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  return std::max(0, static_cast<int>(std::lround(mean + std::sqrt(mean) * normal)));
}

// Gnomonic area element of a cube face: dΩ = du dv / (1 + u² + v²)^(3/2).
double gnomonicJacobian(double u, double v) { return std::pow(1.0 + u * u + v * v, -1.5); }

// Apparent magnitude between the brightest and faintest limits with the Euclidean
// source-count law N(<m) ∝ 10^(0.6 m): a uniform population of equal stars in flat space
// (Seeliger's argument; Binney & Merrifield, "Galactic Astronomy", 1998, §3.7). Drawn by
// inverting the truncated cumulative count.
double drawMagnitude(SplitMix64& rng) {
  const double lo = std::pow(10.0, 0.6 * StarField::kBrightestMagnitude);
  const double hi = std::pow(10.0, 0.6 * StarField::kFaintestMagnitude);
  return std::log10(lo + rng.uniform() * (hi - lo)) / 0.6;
}

// Colour of a blackbody of temperature `kelvin`: Planck's law B_λ ∝ λ^-5 / (e^(c2/λT) - 1)
// (c2 = hc/k = 1.4388e-2 m K) sampled at representative wavelengths of the Rec. 709
// primaries (611, 549, 464 nm) and scaled to Rec. 709 luminance 1. A tint, not
// colorimetry.
dvec3 blackbodyTint(double kelvin) {
  constexpr double c2 = 1.4388e-2;
  const std::array<double, 3> wavelength = {611e-9, 549e-9, 464e-9};
  dvec3 rgb;
  for (int c = 0; c < 3; ++c) {
    const double l = wavelength[c];
    rgb[c] = 1.0 / (std::pow(l, 5.0) * std::expm1(c2 / (l * kelvin)));
  }
  return rgb / glm::dot(rgb, dvec3(0.2126, 0.7152, 0.0722));
}

// The stars of one cell, from the cell's own random stream.
void generateCell(int cell, double density, std::uint64_t seed, std::vector<Star>& out) {
  SplitMix64 rng{seed ^ (static_cast<std::uint64_t>(cell) * 0xd1b54a32d192ed03ULL)};
  rng.next();
  const CellIndex c = splitCell(cell);
  const Face& face = kFaces[c.face];
  const double u0 = cellLow(c.i), v0 = cellLow(c.j);
  const int count =
      poisson(density * StarField::kStarsPerSteradian * StarField::cellSolidAngle(cell), rng);
  // Uniform in solid angle: rejection against the Jacobian's maximum over the cell (at
  // the cell's point nearest the face centre).
  const double jacobianMax =
      gnomonicJacobian(std::clamp(0.0, u0, u0 + kCellWidth), std::clamp(0.0, v0, v0 + kCellWidth));
  for (int s = 0; s < count; ++s) {
    double u, v;
    do {
      u = u0 + kCellWidth * rng.uniform();
      v = v0 + kCellWidth * rng.uniform();
    } while (rng.uniform() * jacobianMax > gnomonicJacobian(u, v));
    Star star;
    star.direction = glm::normalize(face.normal + u * face.u + v * face.v);
    star.magnitude = drawMagnitude(rng);
    star.flux = StarField::kFluxMagnitudeZero * std::pow(10.0, -0.4 * star.magnitude);
    // Surface temperatures log-uniform over M to B stars.
    star.tint = blackbodyTint(3000.0 * std::pow(20000.0 / 3000.0, rng.uniform()));
    out.push_back(star);
  }
}

// Concentration of the von Mises-Fisher kernel of angular width σ: kappa = 1/σ².
// The star spot and the footprint kernel compose by adding variances.
double kernelConcentration(double footprint) {
  const double sigma2 =
      StarField::kStarAngularSigma * StarField::kStarAngularSigma + footprint * footprint;
  return 1.0 / sigma2;
}

// Search radius (angle) of a kernel with concentration kappa.
double kernelRadius(double kappa) {
  const double chord = std::sqrt(2.0 * kCutoff / kappa);
  return chord >= 2.0 ? kPi : 2.0 * std::asin(chord / 2.0);
}

// Per-thread scratch for the cell flood fill: a generation stamp per cell marks the
// cells already queued in the current lookup.
struct FloodScratch {
  std::vector<std::uint32_t> stamp = std::vector<std::uint32_t>(StarField::kCellCount, 0);
  std::uint32_t generation = 0;
  std::vector<int> queue;
};

}  // namespace

StarField::StarField(double density, double intensity, std::uint64_t seed) : intensity_(intensity) {
  BENDRAY_CHECK(density >= 0 && std::isfinite(density), "star density must be finite and >= 0");
  cellStart_.resize(kCellCount + 1);
  for (int cell = 0; cell < kCellCount; ++cell) {
    cellStart_[cell] = static_cast<int>(stars_.size());
    generateCell(cell, density, seed, stars_);
  }
  cellStart_[kCellCount] = static_cast<int>(stars_.size());
}

int StarField::cellOf(const dvec3& direction) {
  int face;
  double u, v;
  faceCoordinates(direction, face, u, v);
  auto index = [](double x) {
    return std::clamp(static_cast<int>(std::floor((x + 1.0) / kCellWidth)), 0, kN - 1);
  };
  return joinCell(face, index(u), index(v));
}

dvec3 StarField::cellCenter(int cell) {
  const CellIndex c = splitCell(cell);
  const Face& f = kFaces[c.face];
  const double u = cellLow(c.i) + kCellWidth / 2, v = cellLow(c.j) + kCellWidth / 2;
  return glm::normalize(f.normal + u * f.u + v * f.v);
}

double StarField::cellSolidAngle(int cell) {
  // Antiderivative of the gnomonic Jacobian: ∂²/∂u∂v atan(uv / sqrt(1+u²+v²)) =
  // (1+u²+v²)^(-3/2) (check by differentiation), so a rectangle's solid angle is the
  // alternating sum over its corners.
  auto antiderivative = [](double u, double v) {
    return std::atan(u * v / std::sqrt(1.0 + u * u + v * v));
  };
  const CellIndex c = splitCell(cell);
  const double u0 = cellLow(c.i), u1 = u0 + kCellWidth, v0 = cellLow(c.j), v1 = v0 + kCellWidth;
  return antiderivative(u1, v1) - antiderivative(u0, v1) - antiderivative(u1, v0) +
         antiderivative(u0, v0);
}

dvec3 StarField::starRadiance(const Star& star, const dvec3& direction, double footprint) {
  const double kappa = kernelConcentration(footprint);
  const dvec3 chord = direction - star.direction;
  const double oneMinusCos =
      0.5 * glm::dot(chord, chord);  // exact for unit vectors, no cancellation
  const double exponent = kappa * oneMinusCos;
  if (exponent > kCutoff) return dvec3(0);
  // von Mises-Fisher density on the unit sphere (Fisher 1953, "Dispersion on a sphere"):
  // kappa / (2π (1 - e^(-2 kappa))) · e^(-kappa (1 - cos θ)), unit integral over the sphere.
  const double normalization = kappa / (2.0 * kPi * -std::expm1(-2.0 * kappa));
  return star.tint * (star.flux * normalization * std::exp(-exponent));
}

dvec3 StarField::radiance(const dvec3& direction, double footprint) const {
  const dvec3 d = glm::normalize(direction);
  const double searchRadius = kernelRadius(kernelConcentration(footprint));

  // Fast path: the search cap lies inside the cell of d. Gnomonic projection maps great
  // circles to straight lines, so the arc from d to the cell's boundary is a segment in
  // (u, v) of length >= the planar distance to the nearest edge, and its angular length
  // is at least that times the smallest scale of the projection over the cell,
  // 1 / (1 + u² + v²) at the cell's outermost corner.
  {
    int face;
    double u, v;
    faceCoordinates(d, face, u, v);
    const int cell = cellOf(d);
    const CellIndex c = splitCell(cell);
    const double u0 = cellLow(c.i), v0 = cellLow(c.j), u1 = u0 + kCellWidth, v1 = v0 + kCellWidth;
    const double edgeDistance = std::min({u - u0, u1 - u, v - v0, v1 - v});
    const double uMax = std::max(std::abs(u0), std::abs(u1)),
                 vMax = std::max(std::abs(v0), std::abs(v1));
    if (edgeDistance / (1.0 + uMax * uMax + vMax * vMax) > searchRadius) {
      dvec3 sum(0);
      for (int s = cellStart_[cell]; s < cellStart_[cell + 1]; ++s)
        sum += starRadiance(stars_[s], d, footprint);
      return sum * intensity_;
    }
  }

  thread_local FloodScratch scratch;
  if (++scratch.generation == 0) {  // wrapped: clear the stamps once every 2^32 lookups
    std::fill(scratch.stamp.begin(), scratch.stamp.end(), 0u);
    scratch.generation = 1;
  }
  std::vector<int>& queue = scratch.queue;
  queue.clear();
  auto push = [&](int cell) {
    if (scratch.stamp[cell] == scratch.generation) return;
    scratch.stamp[cell] = scratch.generation;
    queue.push_back(cell);
  };

  // Flood fill over the grid from the cell of `d`, through every cell whose centre lies
  // within reach of the search cap (with one cell of margin so that the fill crosses
  // face edges, where neighbours are found by stepping off the face's plane).
  dvec3 sum(0);
  push(cellOf(d));
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const int cell = queue[q];
    const dvec3 chord = d - cellCenter(cell);
    const double angle = 2.0 * std::asin(std::min(1.0, glm::length(chord) / 2.0));
    if (angle > searchRadius + 2.0 * kCellAngularRadius) continue;
    if (angle <= searchRadius + kCellAngularRadius) {
      for (int s = cellStart_[cell]; s < cellStart_[cell + 1]; ++s)
        sum += starRadiance(stars_[s], d, footprint);
    }
    const CellIndex c = splitCell(cell);
    const Face& f = kFaces[c.face];
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0) continue;
        const int i = c.i + di, j = c.j + dj;
        if (i >= 0 && i < kN && j >= 0 && j < kN) {
          push(joinCell(c.face, i, j));
        } else {
          const double u = cellLow(c.i) + kCellWidth * (0.5 + di);
          const double v = cellLow(c.j) + kCellWidth * (0.5 + dj);
          push(cellOf(f.normal + u * f.u + v * f.v));
        }
      }
    }
  }
  return sum * intensity_;
}

}  // namespace bendray
