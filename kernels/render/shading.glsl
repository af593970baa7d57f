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

// Radiance along the camera ray (x, p) (cpu_renderer.cpp shade): the traced path with
// mirrors followed up to render.max_bounces and, at a diffuse hit, one shadow geodesic
// per light. Every ray goes through the one traceRay call below, so the kernel holds one
// copy of the tracer. `first`: the camera ray's trace (the pixel's fate and AOVs).
vec3 radiance(rvec4 x, rvec4 p, out Trace first) {
  vec3 throughput = vec3(1.0);
  vec3 sum = vec3(0.0);
  real maxPath = kInf;
  int depth = 0;
  int light = -1;  // >= 0: the ray in flight is the shadow ray toward this light
  vec3 contribution = vec3(0.0);
  rvec3 surfacePoint = rvec3(R(0.0)), surfaceNormal = rvec3(R(0.0));
  vec3 albedo = vec3(0.0);
  for (int ray = 0;; ++ray) {
    const Trace tr = traceRay(x, p, maxPath);
    if (ray == 0) first = tr;
    if (light >= 0) {
      if (tr.fate == BR_FATE_ESCAPED) sum += contribution;
      const ShadowRay next = nextShadowRay(light + 1, surfacePoint, surfaceNormal, albedo, throughput);
      sum += next.straight;
      if (next.light < 0) return sum;
      x = next.x;
      p = next.p;
      maxPath = next.dist;
      light = next.light;
      contribution = next.contribution;
      continue;
    }
    if (tr.fate == BR_FATE_ESCAPED) return throughput * background(tr.escape);
    if (tr.fate == BR_FATE_CAPTURED) return vec3(0.0);
    if (tr.fate == BR_FATE_BUDGET_EXHAUSTED) return throughput * vec3(0.0, 1.0, 1.0);
    if (tr.fate == BR_FATE_NUMERICAL_FAILURE) return throughput * vec3(1.0, 0.0, 1.0);
    const GpuMaterial mat = materials[tr.material];
    rvec3 n = tr.normal;
    if (dot(n, tr.direction) > R(0.0)) n = -n;
    const rvec3 point = tr.point;
    if (mat.type == BR_MAT_EMISSIVE) return throughput * mat.color * mat.emission;
    if (mat.type == BR_MAT_DIFFUSE) {
      surfacePoint = point;
      surfaceNormal = n;
      albedo = mat.color;
      const ShadowRay next = nextShadowRay(0, point, n, albedo, throughput);
      sum += next.straight;
      if (next.light < 0) return sum;
      x = next.x;
      p = next.p;
      maxPath = next.dist;
      light = next.light;
      contribution = next.contribution;
      continue;
    }
    // Mirror.
    if (depth >= params.maxBounces) return vec3(0.0);
    ++depth;
    const rvec3 d = tr.direction;
    const rvec3 refl = d - R(2.0) * dot(d, n) * n;
    if (!launchState(point + n * surfaceOffset(point), refl, x, p)) return vec3(0.0);
    throughput *= mat.color;
    maxPath = kInf;
  }
  return sum;
}
