// Launch states (src/geodesic/camera.cpp): the camera's rays, the rays that leave a
// surface (shadow and mirror rays: rayFromPoint), and the relaunch where a straight
// stretch enters an influence region.

// The camera ray through the image point (i + jx, j + jy) (Camera::localDirection): its
// state (x, p) from the observer's tetrad, uploaded as basis vectors (gpu_scene.h).
void cameraRay(int i, int j, real jx, real jy, out rvec4 x, out rvec4 p) {
  const int width = int(params.width), height = int(params.height);
  const real u = R(2.0) * (real(i) + jx) / real(width) - R(1.0);
  const real v = R(1.0) - R(2.0) * (real(j) + jy) / real(height);
  const real tanHalf = real(params.tanHalfFov), aspect = real(params.aspect);
  const rvec3 n = normalize(rvec3(u * tanHalf * aspect, v * tanHalf, R(1.0)));
  x = hiLo4(params.cameraHi, params.cameraLo);
  if (sceneModel() == BR_MODEL_NEWTONIAN) {
    const rvec4 spatial = n.x * hiLo4(params.contravariantHi[1], params.contravariantLo[1]) +
                          n.y * hiLo4(params.contravariantHi[2], params.contravariantLo[2]) +
                          n.z * hiLo4(params.contravariantHi[3], params.contravariantLo[3]);
    p = rvec4(R(0.0), normalize(spatial.yzw));
  } else {
    p = hiLo4(params.covariantHi[0], params.covariantLo[0]) +
        n.x * hiLo4(params.covariantHi[1], params.covariantLo[1]) +
        n.y * hiLo4(params.covariantHi[2], params.covariantLo[2]) +
        n.z * hiLo4(params.covariantHi[3], params.covariantLo[3]);
  }
}

// g_{mu nu} at x: exact for one Kerr-Schild mass (eta + f l l), the inverse of the
// superposed g^{mu nu} otherwise (KerrSchildSpacetime::metric). f and l_mu (world
// components) of mass i: shared/kerr_schild.h kerrSchildNullVector, as spacetime.cpp.
void kerrSchildVector(int i, rvec3 pos, out real f, out rvec4 lLower) {
  const rvec3 lLocal = kerrSchildNullVector(toLocal(i, pos - massCenter(i)), massM(i), massA(i), f);
  lLower = rvec4(R(1.0), toWorld(i, lLocal));
}

#ifdef BR_FP32
#define rmat4 mat4
#else
#define rmat4 dmat4
#endif

rmat4 inverseMetricAt(rvec3 pos) {
  rmat4 g = rmat4(R(0.0));
  g[0][0] = R(-1.0);
  g[1][1] = R(1.0);
  g[2][2] = R(1.0);
  g[3][3] = R(1.0);
  for (int i = 0; i < sceneMassCount(); ++i) {
    real f;
    rvec4 l;
    kerrSchildVector(i, pos, f, l);
    const rvec4 lUp = rvec4(-l.x, l.yzw);
    g -= f * outerProduct(lUp, lUp);
  }
  return g;
}

rmat4 metricAt(rvec3 pos) {
  if (sceneMassCount() != 1) return inverse(inverseMetricAt(pos));
  real f;
  rvec4 l;
  kerrSchildVector(0, pos, f, l);
  rmat4 g = f * outerProduct(l, l);
  g[0][0] -= R(1.0);
  g[1][1] += R(1.0);
  g[2][2] += R(1.0);
  g[3][3] += R(1.0);
  return g;
}

real inner4(rmat4 g, rvec4 a, rvec4 b) { return dot(a, g * b); }

// rayFromPoint (camera.cpp): the backward-traced state leaving pos along the world
// direction dir, projected onto the rest space of the static observer there (a ZAMO in
// an ergoregion). False inside a horizon (no such observer).
bool launchState(rvec3 pos, rvec3 dir, out rvec4 x, out rvec4 p) {
  x = rvec4(R(0.0), pos);
  const rvec3 d = normalize(dir);
  p = rvec4(R(0.0), d);
  if (sceneModel() == BR_MODEL_NEWTONIAN) return true;
  if (sceneModel() == BR_MODEL_FLAT) {
    p = rvec4(R(1.0), d);
    return true;
  }
  for (int i = 0; i < sceneMassCount(); ++i) {
    if (real(masses[i].captureHi) <= R(0.0)) continue;
    if (massRadius(i, pos) <= horizonOf(i)) return false;
  }
  const rmat4 g = metricAt(pos);
  rvec4 u;
  if (g[0][0] < R(0.0)) {
    u = rvec4(R(1.0) / sqrt(-g[0][0]), R(0.0), R(0.0), R(0.0));
  } else {
    const rmat4 gi = inverseMetricAt(pos);
    const real alpha = R(1.0) / sqrt(-gi[0][0]);
    u = -alpha * rvec4(gi[0][0], gi[0][1], gi[0][2], gi[0][3]);
  }
  const rvec4 v = rvec4(R(0.0), d);
  rvec4 e = v + inner4(g, u, v) * u;
  e /= sqrt(inner4(g, e, e));
  p = g * (-u + e);
  return true;
}

// A state at pos whose coordinate velocity points exactly along the unit direction d,
// with the same p_t and H = 0: where a straight stretch enters an influence region.
// The velocity is linear in the spatial momentum, v = A p + p_t w with
// A = 1 - sum f l l^T and w = sum f l (kerr_schild.h), so p = k A^-1 d - p_t A^-1 w and
// H(k) is a quadratic in k; the root with k > 0 is taken.
void relaunch(rvec3 pos, rvec3 d, inout rvec4 x, inout rvec4 p) {
  x = rvec4(x.x, pos);
  if (sceneModel() == BR_MODEL_NEWTONIAN) {
    p = rvec4(R(0.0), d);
    return;
  }
  if (sceneModel() == BR_MODEL_FLAT) {
    p = rvec4(p.x, abs(p.x) * d);
    return;
  }
  const real pt = p.x;
#ifdef BR_FP32
  mat3 a = mat3(1.0);
#else
  dmat3 a = dmat3(1.0LF);
#endif
  rvec3 w = rvec3(R(0.0));
  for (int i = 0; i < sceneMassCount(); ++i) {
    real f;
    rvec4 l;
    kerrSchildVector(i, pos, f, l);
    a -= f * outerProduct(l.yzw, l.yzw);
    w += f * l.yzw;
  }
  const rvec3 dirPart = inverse(a) * d;
  const rvec3 offset = -pt * (inverse(a) * w);
  const real h0 = hamiltonian(x, rvec4(pt, offset));
  const real hPlus = hamiltonian(x, rvec4(pt, offset + dirPart));
  const real hMinus = hamiltonian(x, rvec4(pt, offset - dirPart));
  const real qa = R(0.5) * (hPlus + hMinus) - h0;
  const real qb = R(0.5) * (hPlus - hMinus);
  const real disc = max(qb * qb - R(4.0) * qa * h0, R(0.0));
  const real k = qa != R(0.0) ? (-qb + sqrt(disc)) / (R(2.0) * qa) : -h0 / qb;
  p = rvec4(pt, offset + k * dirPart);
}
