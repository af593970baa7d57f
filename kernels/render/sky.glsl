// Backgrounds (src/image/background.cpp, environment_map.cpp, star_field.cpp), in float:
// the colour an escaped ray sees along its asymptotic direction.

// The checker's square wave and its box-filtered mean (meanSquareWave), the star spot's
// width and cut-off (kStarAngularSigma, kStarCutoff): shared/sky.h, as the CPU's.

vec3 skyTexel(int i, int j) {
  i = ((i % params.skyWidth) + params.skyWidth) % params.skyWidth;
  j = clamp(j, 0, params.skyHeight - 1);
  return texelFetch(skyImage, ivec2(i, j), 0).xyz;
}

// The procedural star field (src/image/star_field.cpp), uploaded by the renderer: sky[c]
// .x is the first star of cube-map cell c (kCellCount + 1 entries), then two texels per
// star, its direction and its tint x flux. params.skyWidth: cells per face edge;
// params.skyHeight: stars.
const vec3 kFaceNormal[6] = vec3[6](vec3(1, 0, 0), vec3(-1, 0, 0), vec3(0, 1, 0), vec3(0, -1, 0), vec3(0, 0, 1), vec3(0, 0, -1));
const vec3 kFaceU[6] = vec3[6](vec3(0, 0, -1), vec3(0, 0, 1), vec3(1, 0, 0), vec3(1, 0, 0), vec3(1, 0, 0), vec3(-1, 0, 0));
const vec3 kFaceV[6] = vec3[6](vec3(0, 1, 0), vec3(0, 1, 0), vec3(0, 0, -1), vec3(0, 0, 1), vec3(0, 1, 0), vec3(0, 1, 0));
const int kMaxStarCells = 81;

void starFace(vec3 d, out int face, out float u, out float v) {
  const vec3 a = abs(d);
  if (a.x >= a.y && a.x >= a.z) face = d.x >= 0.0 ? 0 : 1;
  else if (a.y >= a.z) face = d.y >= 0.0 ? 2 : 3;
  else face = d.z >= 0.0 ? 4 : 5;
  const float n = dot(d, kFaceNormal[face]);
  u = dot(d, kFaceU[face]) / n;
  v = dot(d, kFaceV[face]) / n;
}

int starCellIndex(float x, int cells) { return clamp(int(floor((x + 1.0) * 0.5 * float(cells))), 0, cells - 1); }

int starCellOf(vec3 d) {
  int face;
  float u, v;
  starFace(d, face, u, v);
  const int n = params.skyWidth;
  return (face * n + starCellIndex(v, n)) * n + starCellIndex(u, n);
}

vec3 starCellSum(int cell, vec3 d, float kappa, float normalization) {
  vec3 sum = vec3(0.0);
  const int cellCount = 6 * params.skyWidth * params.skyWidth;
  const int first = int(sky[cell].x), last = int(sky[cell + 1].x);
  for (int s = first; s < last; ++s) {
    const vec3 chord = d - sky[cellCount + 1 + 2 * s].xyz;
    const float exponent = kappa * 0.5 * dot(chord, chord);
    if (exponent <= kStarCutoff) sum += sky[cellCount + 2 + 2 * s].xyz * (normalization * exp(-exponent));
  }
  return sum;
}

// StarField::radiance: every star's von Mises-Fisher spot of width
// sqrt(sigma_star^2 + footprint^2), over the cells that can hold a star within the kernel's
// cut-off. Angle never exceeds the gnomonic (u, v) distance and is at least a third of
// it (the projection's scale is 1/(1 + u^2 + v^2) >= 1/3), so a star within the cut-off
// angle rho lies within 3 rho in (u, v): the window of cells around d covers that,
// neighbours beyond a face edge found by stepping off the face's plane, as the CPU does.
vec3 starField(vec3 d, float footprint) {
  const float kappa = 1.0 / (kStarAngularSigma * kStarAngularSigma + footprint * footprint);
  const float chord = sqrt(2.0 * kStarCutoff / kappa);
  const float radius = chord >= 2.0 ? kPi : 2.0 * asin(chord / 2.0);
  const float normalization = kappa / (2.0 * kPi * (1.0 - exp(-2.0 * kappa)));
  const int n = params.skyWidth;
  const float width = 2.0 / float(n);
  int face;
  float u, v;
  starFace(d, face, u, v);
  const int i0 = starCellIndex(u, n), j0 = starCellIndex(v, n);
  const float reach = 3.0 * radius;
  const float u0 = -1.0 + width * float(i0), v0 = -1.0 + width * float(j0);
  if (min(min(u - u0, u0 + width - u), min(v - v0, v0 + width - v)) > reach)
    return starCellSum((face * n + j0) * n + i0, d, kappa, normalization);
  const int k = clamp(int(ceil(reach / width)), 1, 4);
  int seen[kMaxStarCells];
  int count = 0;
  vec3 sum = vec3(0.0);
  for (int dj = -k; dj <= k; ++dj)
    for (int di = -k; di <= k; ++di) {
      const int i = i0 + di, j = j0 + dj;
      int cell;
      if (i >= 0 && i < n && j >= 0 && j < n) {
        cell = (face * n + j) * n + i;
      } else {
        const float uc = -1.0 + width * (float(i) + 0.5), vc = -1.0 + width * (float(j) + 0.5);
        cell = starCellOf(kFaceNormal[face] + uc * kFaceU[face] + vc * kFaceV[face]);
      }
      bool duplicate = false;
      for (int q = 0; q < count; ++q) duplicate = duplicate || seen[q] == cell;
      if (duplicate) continue;
      seen[count++] = cell;
      sum += starCellSum(cell, d, kappa, normalization);
    }
  return sum;
}

vec3 background(rvec3 direction) {
  const vec3 d = normalize(vec3(direction));
  if (sceneBackground() == BR_BACKGROUND_STARS) return starField(d, max(params.skyFootprint, 0.0)) * params.skyIntensity;
  if (sceneBackground() == BR_BACKGROUND_COLOR) return params.backgroundColor;
  if (sceneBackground() == BR_BACKGROUND_CHECKER) {
    const float kDegrees = 180.0 / kPi;
    const float size = params.checkerSize;
    const float latitude = atan(d.y, length(d.xz)) * kDegrees;
    const float longitude = atan(d.x, d.z) * kDegrees;
    const float halfWidth = max(params.skyFootprint, 0.0) * kDegrees;
    const float cosLatitude = cos(latitude / kDegrees);
    const float lonHalfWidth = cosLatitude * 180.0 > halfWidth ? halfWidth / cosLatitude : 180.0;
    const float a = meanSquareWave(longitude, lonHalfWidth, size), b = meanSquareWave(latitude, halfWidth, size);
    const float odd = a + b - 2.0 * a * b;
    return params.backgroundColor * (1.0 - odd) + params.checkerColor2 * odd;
  }
  // Equirectangular image (environment_map.h): longitude 2 pi (0.5 - s), latitude
  // pi (0.5 - t); bilinear between texel centres, wrapping in longitude.
  const vec3 m = normalize(mat3(params.worldToSky) * d);
  const float longitude = atan(m.x, m.z);
  const float latitude = asin(clamp(m.y, -1.0, 1.0));
  const float s = 0.5 - longitude / (2.0 * kPi), t = 0.5 - latitude / kPi;
  const float fx = s * float(params.skyWidth) - 0.5, fy = t * float(params.skyHeight) - 0.5;
  const int x0 = int(floor(fx)), y0 = int(floor(fy));
  const float ax = fx - float(x0), ay = fy - float(y0);
  const vec3 c = mix(mix(skyTexel(x0, y0), skyTexel(x0 + 1, y0), ax), mix(skyTexel(x0, y0 + 1), skyTexel(x0 + 1, y0 + 1), ax), ay);
  return c * params.skyIntensity;
}
