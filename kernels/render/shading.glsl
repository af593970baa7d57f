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
    for (int i = 0; i < sceneMassCount(); ++i) {
      rvec3 toward;
      bending += abs(straightTail(origin - massCenter(i), dir, massM(i), sceneModel() == BR_MODEL_NEWTONIAN, toward));
    }
    if (sceneMassCount() == 0 || bending < R(1e-9)) {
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

// p.u_obs of a camera ray's momentum p at the camera: the camera's 4-velocity is the
// contravariant basis column 0 (CpuRenderer::shade).
real observerDot(rvec4 p) { return dot(p, hiLo4(params.contravariantHi[0], params.contravariantLo[0])); }

// The disk primitive of scene object `object`, -1 when it is not a disk.
int diskPrimitive(int object) {
  for (int k = 0; k < params.primitiveCount; ++k) {
    const int kind = primitives[k].kind;
    if (primitives[k].object == object && (kind == BR_PRIM_THIN_DISK || kind == BR_PRIM_SDF_DISK)) return k;
  }
  return -1;
}

// p.u_em of the momentum at the hit with the emitter there (CpuRenderer::emitterMomentumDot):
// disk matter on its circular orbit (shared/emission.h), anything else static; 0 where no
// static observer exists (g_tt >= 0). diskRadius: the disk's Boyer-Lindquist radius there.
real emitterMomentumDot(Trace tr, int disk, out real diskRadius) {
  diskRadius = R(0.0);
  if (disk >= 0) {
    const int i = primitives[disk].diskMass;
    if (i >= 0) {
      const rvec3 x = toLocal(i, tr.curvePoint - massCenter(i));
      diskRadius = kerrSchildRadius(x, massA(i));
      return diskMatterMomentumDot(x, tr.p.x, toLocal(i, tr.p.yzw), massM(i), massA(i), real(primitives[disk].orbit));
    }
    diskRadius = length(tr.point - rvec3(primitives[disk].center));  // a = 0 without a metric
  }
  const real gtt = metricAt(tr.point)[0][0];
  return gtt < R(0.0) ? staticMomentumDot(tr.p.x, gtt) : R(0.0);
}

// The radiance of a page_thorne or blackbody material at a hit of redshift g on disk
// primitive `disk` (-1: not a disk) at Boyer-Lindquist radius r (CpuRenderer::shade).
vec3 matterRadiance(GpuMaterial mat, int disk, real g, real r) {
  if (mat.type == BR_MAT_PAGE_THORNE) {
    const GpuPrimitive prim = primitives[disk];
    const float flux = pageThorneFlux(float(r), prim.diskInner, prim.diskM, prim.diskSpin);
    const float g2 = float(g * g);
    return mat.color * (mat.emission * g2 * g2 * flux / kPi);
  }
  float kelvin = mat.temperature, reference = mat.temperature;
  if (disk >= 0) {
    const GpuPrimitive prim = primitives[disk];
    const float flux = pageThorneFlux(float(r), prim.diskInner, prim.diskM, prim.diskSpin);
    reference = mat.peakTemperature;
    kelvin = prim.fluxPeak > 0.0 ? reference * sqrt(sqrt(flux / prim.fluxPeak)) : 0.0;
  }
  const float observed = float(g) * kelvin;
  if (!(observed > 0.0)) return vec3(0.0);
  return mat.color * mat.emission * blackbodyColor(observed, reference);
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
  // p.u_obs / p_t of the ray in flight's launch: the camera's observer for the camera ray;
  // rays after a mirror start at unit energy for the static observer at the mirror, as on
  // the CPU.
  real observerRatio;
};

// The path of a camera ray of momentum p, before its first ray is traced.
Path startPath(rvec4 p) {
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
  path.observerRatio = observerDot(p) / p.x;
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
// kernel holds one copy of the tracer. The camera ray's trace receives the redshift g of
// what it met and the disk radius there (its AOVs, film.glsl addTrace).
bool radiance(inout Path path, inout Trace tr, out rvec4 x, out rvec4 p) {
  const int ray = path.ray++;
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
    // The sky's light comes from static observers at infinity: p.u_em = p_t.
    const real g = sceneModel() == BR_MODEL_NEWTONIAN ? R(1.0) : redshiftFactor(path.observerRatio, R(1.0), tr.p.x, tr.p.x);
    if (ray == 0) tr.redshift = g;
    path.color = throughput * skyDopplerShift(background(tr.escape), float(g), params.skyDoppler, params.skyTemperature, params.skyRestColor);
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
  // The redshift of what the ray met, once per hit: g = (p.u_obs) / (p.u_em).
  const bool matter = mat.type == BR_MAT_PAGE_THORNE || mat.type == BR_MAT_BLACKBODY;
  real g = R(0.0), diskRadius = R(0.0);
  const int disk = matter || ray == 0 ? diskPrimitive(tr.object) : -1;
  if (matter || ray == 0) {
    if (sceneModel() == BR_MODEL_NEWTONIAN) {
      g = R(1.0);
      if (disk >= 0) diskRadius = length(point - rvec3(primitives[disk].center));
    } else {
      const real emitterDot = emitterMomentumDot(tr, disk, diskRadius);
      g = emitterDot != R(0.0) ? redshiftFactor(path.observerRatio, R(1.0), emitterDot, tr.p.x) : R(0.0);
    }
    if (ray == 0) {
      tr.redshift = g;
      tr.diskRadius = disk >= 0 ? diskRadius : R(0.0);
    }
  }
  if (mat.type == BR_MAT_EMISSIVE) {
    path.color = throughput * mat.color * mat.emission;
    return false;
  }
  if (matter) {
    path.color = throughput * matterRadiance(mat, disk, g, diskRadius);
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
  path.observerRatio = R(1.0) / p.x;
  path.throughput *= mat.color;
  path.maxPath = kInf;
  return true;
}
