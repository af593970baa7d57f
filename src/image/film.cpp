#include "image/film.h"

#include "core/error.h"

#include <algorithm>

namespace bendray {

Film::Film(int width, int height) : width_(width), height_(height) {
  BENDRAY_CHECK(width > 0 && height > 0, "film size must be positive");
  for (auto& p : planes_) p.assign(pixelCount(), 0.0f);
}

void Film::set(int i, int j, const PixelResult& p) {
  const std::size_t k = index(i, j);
  auto put = [&](Aov a, double v) { planes_[static_cast<int>(a)][k] = static_cast<float>(v); };
  put(Aov::R, p.color.x);
  put(Aov::G, p.color.y);
  put(Aov::B, p.color.z);
  put(Aov::A, p.alpha);
  put(Aov::Fate, static_cast<int>(p.fate));
  put(Aov::Id, p.id);
  put(Aov::Steps, p.steps);
  put(Aov::EscapeX, p.escape.x);
  put(Aov::EscapeY, p.escape.y);
  put(Aov::EscapeZ, p.escape.z);
  // A blown constraint can exceed the float range; keep it the largest finite float.
  put(Aov::Constraint, std::min(p.constraint, 3.4e38));
  put(Aov::HitX, p.hit.x);
  put(Aov::HitY, p.hit.y);
  put(Aov::HitZ, p.hit.z);
  put(Aov::Redshift, p.redshift);
  put(Aov::DiskRadius, p.diskRadius);
}

PixelResult Film::get(int i, int j) const {
  const std::size_t k = index(i, j);
  auto v = [&](Aov a) { return static_cast<double>(planes_[static_cast<int>(a)][k]); };
  PixelResult p;
  p.color = {v(Aov::R), v(Aov::G), v(Aov::B)};
  p.alpha = v(Aov::A);
  p.fate = static_cast<Fate>(static_cast<int>(v(Aov::Fate)));
  p.id = static_cast<int>(v(Aov::Id));
  p.steps = v(Aov::Steps);
  p.escape = {v(Aov::EscapeX), v(Aov::EscapeY), v(Aov::EscapeZ)};
  p.constraint = v(Aov::Constraint);
  p.hit = {v(Aov::HitX), v(Aov::HitY), v(Aov::HitZ)};
  p.redshift = v(Aov::Redshift);
  p.diskRadius = v(Aov::DiskRadius);
  return p;
}

}  // namespace bendray
