// Shading (src/cpu/cpu_renderer.cpp shade and lightVisible): the radiance along a camera
// ray, with mirror bounces and one shadow geodesic per light at a diffuse hit.

real surfaceOffset(rvec3 point) { return R(1e-6) * max(R(1.0), length(point)) + R(1e-9); }

// The next shadow ray of a diffuse hit that needs a geodesic (lightVisible in
// cpu_renderer.cpp).
struct ShadowRay {
  int light;          // -1: none left
  rvec4 x, p;         // its state at the surface
  real dist;          // its length (to the light)
  vec3 contribution;  // the light's radiance if it is visible
  vec3 straight;      // the lights passed over that needed no geodesic and are unblocked
};

// Shadow rays from light k on: lights that need no geodesic (straight where the bending is
// below 1e-9, as on the CPU) are tested at once and summed into `straight`; the first light
// that needs one is returned (light = -1 when none is left).
ShadowRay nextShadowRay(int k, rvec3 point, rvec3 n, vec3 albedo, vec3 throughput) {
  ShadowRay s;
  s.light = -1;
  s.x = rvec4(R(0.0));
  s.p = rvec4(R(0.0));
  s.dist = R(0.0);
  s.contribution = vec3(0.0);
  s.straight = vec3(0.0);
  for (; k < params.lightCount; ++k) {
    const rvec3 lightPos = rvec3(lights[k].position);
    const rvec3 toLight = lightPos - point;
    const real d2 = dot(toLight, toLight);
    const real cosTheta = dot(n, toLight) / sqrt(d2);
    if (cosTheta <= R(0.0)) continue;
    // Lambertian: (albedo / pi) I cos(theta) / d^2.
    const vec3 c = throughput * (albedo / kPi * lights[k].intensity * float(cosTheta / d2));
    const real distance = sqrt(d2);
    const rvec3 dir = toLight / distance;
    const real eps = surfaceOffset(point);
    const rvec3 origin = point + n * (dot(n, dir) >= R(0.0) ? eps : -eps);
    real bending = R(0.0);
    for (int i = 0; i < params.massCount; ++i) {
      rvec3 toward;
      bending += abs(straightTail(origin - massCenter(i), dir, massM(i), params.model == BR_MODEL_NEWTONIAN, toward));
    }
    if (params.massCount == 0 || bending < R(1e-9)) {
      Hit h;
      if (!intersectScene(origin, dir, distance * (R(1.0) - R(1e-9)), h)) s.straight += c;
      continue;
    }
    rvec4 x, p;
    if (!launchState(origin, dir, x, p)) continue;  // inside a horizon: not visible
    s.light = k;
    s.x = x;
    s.p = p;
    s.dist = distance;
    s.contribution = c;
    break;
  }
  return s;
}

// A camera ray's path (cpu_renderer.cpp shade), one traced ray at a time: mirrors
// followed up to render.max_bounces and, at a diffuse hit, one shadow geodesic per light.
// Its state between two rays, which the ray-state buffer keeps while a ray is suspended
// (ray_state.glsl).
struct Path {
  vec3 throughput;
  vec3 sum;
  real maxPath;  // of the ray in flight
  int depth;
  int light;  // >= 0: the ray in flight is the shadow ray toward this light
  int ray;    // rays traced so far (0: the camera ray is in flight)
  vec3 contribution;
  rvec3 surfacePoint, surfaceNormal;
  vec3 albedo;
  vec3 color;  // the radiance, once radiance returns false
};

// The path of a camera ray, before its first ray is traced.
Path startPath() {
  Path path;
  path.throughput = vec3(1.0);
  path.sum = vec3(0.0);
  path.maxPath = kInf;
  path.depth = 0;
  path.light = -1;
  path.ray = 0;
  path.contribution = vec3(0.0);
  path.surfacePoint = rvec3(R(0.0));
  path.surfaceNormal = rvec3(R(0.0));
  path.albedo = vec3(0.0);
  path.color = vec3(0.0);
  return path;
}
// The path's next shadow ray (its light's straight part added to the sum): true with
// its start state in (x, p), false when no light is left (the pixel's colour is the sum).
bool takeShadowRay(inout Path path, ShadowRay next, inout rvec4 x, inout rvec4 p) {
  path.sum += next.straight;
  if (next.light < 0) {
    path.color = path.sum;
    return false;
  }
  x = next.x;
  p = next.p;
  path.maxPath = next.dist;
  path.light = next.light;
  path.contribution = next.contribution;
  return true;
}


// Radiance along the path (cpu_renderer.cpp shade), given the trace tr of the ray it
// traced last: true with the next ray (x, p) to trace (path.maxPath its length), false
// with the radiance in path.color. Every ray goes through one walk (render.comp), so the
// kernel holds one copy of the tracer.
bool radiance(inout Path path, Trace tr, out rvec4 x, out rvec4 p) {
  ++path.ray;
  x = rvec4(R(0.0));
  p = rvec4(R(0.0));
  if (path.light >= 0) {
    if (tr.fate == BR_FATE_ESCAPED) path.sum += path.contribution;
    const ShadowRay next = nextShadowRay(path.light + 1, path.surfacePoint, path.surfaceNormal, path.albedo, path.throughput);
    return takeShadowRay(path, next, x, p);
  }
  const vec3 throughput = path.throughput;
  path.color = vec3(0.0);
  if (tr.fate == BR_FATE_ESCAPED) {
    path.color = throughput * background(tr.escape);
    return false;
  }
  if (tr.fate == BR_FATE_CAPTURED) return false;
  if (tr.fate == BR_FATE_BUDGET_EXHAUSTED) {
    path.color = throughput * vec3(0.0, 1.0, 1.0);
    return false;
  }
  if (tr.fate == BR_FATE_NUMERICAL_FAILURE) {
    path.color = throughput * vec3(1.0, 0.0, 1.0);
    return false;
  }
  const GpuMaterial mat = materials[tr.material];
  rvec3 n = tr.normal;
  if (dot(n, tr.direction) > R(0.0)) n = -n;
  const rvec3 point = tr.point;
  if (mat.type == BR_MAT_EMISSIVE) {
    path.color = throughput * mat.color * mat.emission;
    return false;
  }
  if (mat.type == BR_MAT_DIFFUSE) {
    path.surfacePoint = point;
    path.surfaceNormal = n;
    path.albedo = mat.color;
    const ShadowRay next = nextShadowRay(0, point, n, path.albedo, throughput);
    return takeShadowRay(path, next, x, p);
  }
  // Mirror.
  if (path.depth >= params.maxBounces) return false;
  ++path.depth;
  const rvec3 d = tr.direction;
  const rvec3 refl = d - R(2.0) * dot(d, n) * n;
  if (!launchState(point + n * surfaceOffset(point), refl, x, p)) return false;
  path.throughput *= mat.color;
  path.maxPath = kInf;
  return true;
}
