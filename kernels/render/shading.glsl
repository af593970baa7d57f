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

// Radiance along the camera ray (x, p) (cpu_renderer.cpp shade): the traced path with
// mirrors followed up to render.max_bounces and, at a diffuse hit, one shadow geodesic
// per light. Every ray goes through the one traceRay call below, so the kernel holds one
// copy of the tracer. `first`: the camera ray's trace (the pixel's fate and AOVs).
vec3 radiance(rvec4 x, rvec4 p, out Trace first) {
  // p.u_obs / p_t of the camera ray; rays after a mirror start at unit energy for the
  // static observer at the mirror, as on the CPU.
  real observerRatio = observerDot(p) / p.x;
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
    if (tr.fate == BR_FATE_ESCAPED) {
      // The sky's light comes from static observers at infinity: p.u_em = p_t.
      if (ray == 0) first.redshift = params.model == BR_MODEL_NEWTONIAN ? R(1.0) : redshiftFactor(observerRatio, R(1.0), tr.p.x, tr.p.x);
      return throughput * background(tr.escape);
    }
    if (tr.fate == BR_FATE_CAPTURED) return vec3(0.0);
    if (tr.fate == BR_FATE_BUDGET_EXHAUSTED) return throughput * vec3(0.0, 1.0, 1.0);
    if (tr.fate == BR_FATE_NUMERICAL_FAILURE) return throughput * vec3(1.0, 0.0, 1.0);
    const GpuMaterial mat = materials[tr.material];
    rvec3 n = tr.normal;
    if (dot(n, tr.direction) > R(0.0)) n = -n;
    const rvec3 point = tr.point;
    // The redshift of what the ray met, once per hit: g = (p.u_obs) / (p.u_em).
    const bool matter = mat.type == BR_MAT_PAGE_THORNE || mat.type == BR_MAT_BLACKBODY;
    real g = R(0.0), diskRadius = R(0.0);
    const int disk = matter || ray == 0 ? diskPrimitive(tr.object) : -1;
    if (matter || ray == 0) {
      if (params.model == BR_MODEL_NEWTONIAN) {
        g = R(1.0);
        if (disk >= 0) diskRadius = length(point - rvec3(primitives[disk].center));
      } else {
        const real emitterDot = emitterMomentumDot(tr, disk, diskRadius);
        g = emitterDot != R(0.0) ? redshiftFactor(observerRatio, R(1.0), emitterDot, tr.p.x) : R(0.0);
      }
      if (ray == 0) {
        first.redshift = g;
        first.diskRadius = disk >= 0 ? diskRadius : R(0.0);
      }
    }
    if (mat.type == BR_MAT_EMISSIVE) return throughput * mat.color * mat.emission;
    if (matter) return throughput * matterRadiance(mat, disk, g, diskRadius);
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
    observerRatio = R(1.0) / p.x;
    throughput *= mat.color;
    maxPath = kInf;
  }
  return sum;
}
