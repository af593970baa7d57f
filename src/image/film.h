// The film both renderers fill: one float plane per AOV (docs/conventions.md "EXR channels").
#pragma once

#include "core/math.h"
#include "geodesic/fate.h"

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace bendray {

// The AOVs in the order of their EXR channels (docs/conventions.md "EXR channels").
enum class Aov : int {
  R,
  G,
  B,
  A,
  Fate,
  Id,
  Steps,
  EscapeX,
  EscapeY,
  EscapeZ,
  Constraint,
  HitX,
  HitY,
  HitZ,
  Redshift,
  DiskRadius,
  Count
};
inline constexpr int kAovCount = static_cast<int>(Aov::Count);
// EXR channel names, in Aov order.
inline constexpr std::array<const char*, kAovCount> kAovNames = {
    "R",        "G",        "B",          "A",     "fate",  "id",    "steps",    "escape.x",
    "escape.y", "escape.z", "constraint", "hit.x", "hit.y", "hit.z", "redshift", "disk.r"};
// Channels an EXR may lack (written before they existed): readFilm fills them with 0 and
// clears Film::hasHitPoints.
inline constexpr bool isOptionalAov(Aov a) {
  return a == Aov::HitX || a == Aov::HitY || a == Aov::HitZ;
}
// Channels added later still (redshift, disk.r): readFilm fills an absent one with 0.
inline constexpr bool isLaterAov(Aov a) { return a == Aov::Redshift || a == Aov::DiskRadius; }

// What a renderer decided for one pixel (averaged over samples for colour; the AOVs of
// the central sample otherwise).
struct PixelResult {
  dvec3 color{0, 0, 0};
  double alpha = 1;
  Fate fate = Fate::Escaped;
  int id = -1;            // index of the hit object in Scene::objects, -1 for none
  double steps = 0;       // integration steps spent on the pixel (all samples)
  dvec3 escape{0, 0, 0};  // asymptotic escape direction (unit), zero unless escaped
  double constraint = 0;  // max |H| / p_t^2 along the ray
  dvec3 hit{0, 0, 0};     // world coordinates of the first hit, zero unless fate is Hit
  double redshift = 0;    // g = nu_obs / nu_em at what the ray met; 0 when captured
  double diskRadius = 0;  // Boyer-Lindquist radius of the disk point it met, else 0
};

class Film {
 public:
  Film() = default;
  Film(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t pixelCount() const { return static_cast<std::size_t>(width_) * height_; }

  // i: column from the left, j: row from the top.
  void set(int i, int j, const PixelResult& p);
  PixelResult get(int i, int j) const;

  float& at(Aov aov, int i, int j) { return planes_[static_cast<int>(aov)][index(i, j)]; }
  float at(Aov aov, int i, int j) const { return planes_[static_cast<int>(aov)][index(i, j)]; }
  std::vector<float>& plane(Aov aov) { return planes_[static_cast<int>(aov)]; }
  const std::vector<float>& plane(Aov aov) const { return planes_[static_cast<int>(aov)]; }

  // Free-form metadata written into EXR headers ("bendray:backend", timings, ...).
  std::map<std::string, std::string> metadata;
  // False for a film read from an EXR without the hit.* channels (their planes are 0).
  bool hasHitPoints = true;

 private:
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * width_ + i; }
  int width_ = 0, height_ = 0;
  std::array<std::vector<float>, kAovCount> planes_;
};

}  // namespace bendray
