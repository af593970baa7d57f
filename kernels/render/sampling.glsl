// The sample jitter (src/cpu/cpu_renderer.cpp): sample s of pixel (i, j) lands at a point
// of the pixel hashed from render.seed, the pixel and s (its centre with one sample).

// splitmix64 (Steele, Lea & Flood 2014) and its top bits in [0, 1): shared/hash.h, as
// cpu_renderer.cpp.
#ifdef BR_FP32
float toUnit(uint64_t x) { return unitFromBits24(x); }
#else
double toUnit(uint64_t x) { return unitFromBits53(x); }
#endif

// The offset (jx, jy) in [0, 1)^2 of sample s of pixel (i, j) from the pixel's corner.
void sampleJitter(int i, int j, int s, out real jx, out real jy) {
  jx = R(0.5);
  jy = R(0.5);
  if (params.samples <= 1) return;
  const uint64_t seed = (uint64_t(uint(params.seedHi)) << 32) | uint64_t(uint(params.seedLo));
  const uint64_t key = splitmix64(seed ^ splitmix64(uint64_t(j) * 65536ul + uint64_t(i)) ^ (uint64_t(s) << 40));
  jx = real(toUnit(splitmix64(key)));
  jy = real(toUnit(splitmix64(key + 1ul)));
}
