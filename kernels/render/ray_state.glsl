// Rays that resume (docs/vulkan.md, "Rays that resume"): the whole state of a pixel whose
// walk is suspended between two dispatches, in the ray-state buffers (gpu_scene.h,
// BR_BINDING_RAY_REALS and BR_BINDING_RAY_WORDS): the walk (state, rate, path length,
// controller memory, pass count and the trace so far: fate, counts, end point), the path
// (throughput, the sum of the lights seen, the bounce and shadow-ray state, the observer
// ratio of the redshift), the sample in flight and the pixel's sums of its finished
// samples. The momentum and curve point at a hit, and the camera ray's redshift and disk
// radius, are set and used in the pass where its walk ends: they are not kept. What a walk recomputes at the
// start of every pass (begin, attemptAllowed) and its settings (walkSettings) are not kept.
// One column per field (structure of arrays, so the lanes of a subgroup touch adjacent
// words); saveRay and loadRay visit the fields in the same order, BR_RAY_REALS reals and
// BR_RAY_WORDS words.

uint gRaySlot;
int gRealField, gWordField;

void putReal(real v) { rayReals[uint(gRealField++) * uint(tile.rayCapacity) + gRaySlot] = v; }
real getReal() { return rayReals[uint(gRealField++) * uint(tile.rayCapacity) + gRaySlot]; }
void putWord(uint v) { rayWords[uint(gWordField++) * uint(tile.rayCapacity) + gRaySlot] = v; }
uint getWord() { return rayWords[uint(gWordField++) * uint(tile.rayCapacity) + gRaySlot]; }
void putInt(int v) { putWord(uint(v)); }
int getInt() { return int(getWord()); }
void putBool(bool v) { putWord(v ? 1u : 0u); }
bool getBool() { return getWord() != 0u; }
void putFloat(float v) { putWord(floatBitsToUint(v)); }
float getFloat() { return uintBitsToFloat(getWord()); }
void putVec3(vec3 v) {
  putFloat(v.x);
  putFloat(v.y);
  putFloat(v.z);
}
vec3 getVec3() {
  const float x = getFloat(), y = getFloat(), z = getFloat();
  return vec3(x, y, z);
}
void putRvec3(rvec3 v) {
  putReal(v.x);
  putReal(v.y);
  putReal(v.z);
}
rvec3 getRvec3() {
  const real x = getReal(), y = getReal(), z = getReal();
  return rvec3(x, y, z);
}
void putRvec4(rvec4 v) {
  putRvec3(v.xyz);
  putReal(v.w);
}
rvec4 getRvec4() {
  const rvec3 xyz = getRvec3();
  return rvec4(xyz, getReal());
}

// The pixel's ray saved in slot k: 42 reals, 32 words.
void saveRay(uint k, Walk w, Path path, PixelSamples f, int s, bool cut) {
  gRaySlot = k;
  gRealField = 0;
  gWordField = 0;
  // The walk: 21 reals, 4 words; its trace: 13 reals, 6 words.
  putRvec4(w.x);
  putRvec4(w.p);
  putRvec4(w.fx);
  putRvec4(w.fp);
  putReal(w.path);
  putReal(w.maxPath);
  putReal(w.relativeStep);
  putReal(w.logErrPrev);
  putReal(w.hRetry);
  putBool(w.marching);
  putBool(w.lastRejected);
  putInt(w.attempts);
  putInt(w.passes);
  putRvec3(w.tr.point);
  putRvec3(w.tr.normal);
  putRvec3(w.tr.direction);
  putRvec3(w.tr.escape);
  putReal(w.tr.constraint);
  putInt(w.tr.fate);
  putInt(w.tr.object);
  putInt(w.tr.material);
  putInt(w.tr.steps);
  putInt(w.tr.stepsInside);
  putInt(w.tr.rejected);
  // The path: 8 reals, 15 words.
  putReal(path.maxPath);
  putReal(path.observerRatio);
  putRvec3(path.surfacePoint);
  putRvec3(path.surfaceNormal);
  putVec3(path.throughput);
  putVec3(path.sum);
  putVec3(path.contribution);
  putVec3(path.albedo);
  putInt(path.depth);
  putInt(path.light);
  putInt(path.ray);
  // The pixel's sums and the sample in flight: 7 words.
  putVec3(f.color);
  putFloat(f.stepsInside);
  putFloat(f.rejected);
  putInt(s);
  putBool(cut);
}

// The ray of slot k as saveRay left it; f.index must be set (the record is the pixel's).
void loadRay(uint k, out Walk w, out Path path, inout PixelSamples f, out int s, out bool cut) {
  gRaySlot = k;
  gRealField = 0;
  gWordField = 0;
  walkSettings(w);
  w.x = getRvec4();
  w.p = getRvec4();
  w.fx = getRvec4();
  w.fp = getRvec4();
  w.path = getReal();
  w.maxPath = getReal();
  w.relativeStep = getReal();
  w.logErrPrev = getReal();
  w.hRetry = getReal();
  w.marching = getBool();
  w.lastRejected = getBool();
  w.attempts = getInt();
  w.passes = getInt();
  w.tr.point = getRvec3();
  w.tr.normal = getRvec3();
  w.tr.direction = getRvec3();
  w.tr.escape = getRvec3();
  w.tr.constraint = getReal();
  w.tr.fate = getInt();
  w.tr.object = getInt();
  w.tr.material = getInt();
  w.tr.steps = getInt();
  w.tr.stepsInside = getInt();
  w.tr.rejected = getInt();
  path.maxPath = getReal();
  path.observerRatio = getReal();
  path.surfacePoint = getRvec3();
  path.surfaceNormal = getRvec3();
  path.throughput = getVec3();
  path.sum = getVec3();
  path.contribution = getVec3();
  path.albedo = getVec3();
  path.depth = getInt();
  path.light = getInt();
  path.ray = getInt();
  path.color = vec3(0.0);
  f.color = getVec3();
  f.stepsInside = getFloat();
  f.rejected = getFloat();
  s = getInt();
  cut = getBool();
  f.px = pixelAt(f.index);
}

// The invocation's ray: pixel (i, j) of the tile and its slot k. A first dispatch
// (resume = 0) runs one invocation per pixel of the tile; a resuming one, one per slot of
// live list liveIn, in one dimension of workgroups. False: the invocation has no ray.
bool rayOfDispatch(out int i, out int j, out uint k) {
  if (tile.resume == 0) {
    i = tile.tileX + int(gl_GlobalInvocationID.x);
    j = tile.tileY + int(gl_GlobalInvocationID.y);
    k = uint((j - tile.tileY) * tile.tileWidth + (i - tile.tileX));
    return pixelInFrame(i, j);
  }
  const uint n = gl_WorkGroupID.x * gl_WorkGroupSize.x * gl_WorkGroupSize.y + gl_LocalInvocationIndex;
  i = 0;
  j = 0;
  k = 0u;
  if (n >= liveHeader.liveCount[tile.liveIn]) return false;
  k = live[uint(tile.liveIn) * uint(tile.rayCapacity) + n];
  i = tile.tileX + int(k % uint(tile.tileWidth));
  j = tile.tileY + int(k / uint(tile.tileWidth));
  return true;
}

// The ray of slot k suspended: its state saved, its slot on the other live list, the
// pixel's record written as far as it got.
void suspendRay(uint k, Walk w, Path path, inout PixelSamples f, int s, bool cut) {
  saveRay(k, w, path, f, s, cut);
  const int other = 1 - tile.liveIn;
  const uint n = atomicAdd(liveHeader.liveCount[other], 1u);
  live[uint(other) * uint(tile.rayCapacity) + n] = k;
  suspendPixel(f);
}
