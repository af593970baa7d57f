// Influence regions and the straight stretches between them (src/render/influence.h;
// src/geodesic/tracer.cpp applyTail): outside every region a ray is a straight line whose
// first-order bending (straight_tail.h) is applied where it enters a region or escapes.

// Sum over masses of the first-order turn still to come at (pos, d), as a rotation of d.
rvec3 applyTail(rvec3 pos, rvec3 d) {
  rvec3 turned = d;
  for (int i = 0; i < sceneMassCount(); ++i) {
    rvec3 toward;
    const real turn = straightTail(pos - massCenter(i), d, massM(i), sceneModel() == BR_MODEL_NEWTONIAN, toward);
    turned += turn * toward;
  }
  return normalize(turned);
}

// The bending a straight stretch a -> b (direction d) ignores, to first order: the tail
// at a minus the tail at b, for each mass.
rvec3 bendStretch(rvec3 a, rvec3 b, rvec3 d) {
  rvec3 turned = d;
  for (int i = 0; i < sceneMassCount(); ++i) {
    rvec3 towardA, towardB;
    const bool newtonian = sceneModel() == BR_MODEL_NEWTONIAN;
    const real ta = straightTail(a - massCenter(i), d, massM(i), newtonian, towardA);
    const real tb = straightTail(b - massCenter(i), d, massM(i), newtonian, towardB);
    turned += (ta - tb) * towardA;
  }
  return normalize(turned);
}

int insideRegion(rvec3 pos) {
  for (int i = 0; i < sceneMassCount(); ++i) {
    const rvec3 rel = pos - massCenter(i);
    const real radius = real(masses[i].influenceRadius);
    if (dot(rel, rel) < radius * radius) return i;
  }
  return -1;
}

// Distance along d (unit) from pos to where it next enters an influence region, or kInf.
real nextRegionEntry(rvec3 pos, rvec3 d) {
  real best = kInf;
  for (int i = 0; i < sceneMassCount(); ++i) {
    real t0, t1;
    if (!sphereRoots(pos, d, massCenter(i), real(masses[i].influenceRadius), t0, t1)) continue;
    if (t1 <= R(0.0)) continue;  // behind
    best = min(best, max(t0, R(0.0)));
  }
  return best;
}
