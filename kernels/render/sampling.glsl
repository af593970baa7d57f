// The sample jitter (src/cpu/cpu_renderer.cpp): sample s of pixel (i, j) lands at a point
// of the pixel hashed from render.seed, the pixel and s (its centre with one sample).

// splitmix64 (Steele, Lea & Flood 2014), as cpu_renderer.cpp, for the sample jitter.
uint64_t mixHash(uint64_t x) {
  x += 0x9E3779B97F4A7C15ul;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ul;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBul;
  return x ^ (x >> 31);
}
#ifdef BR_FP32
float toUnit(uint64_t x) { return float(uint(x >> 40)) * (1.0 / 16777216.0); }
#else
double toUnit(uint64_t x) { return double(x >> 11) * (1.0LF / 9007199254740992.0LF); }
#endif

// The offset (jx, jy) in [0, 1)^2 of sample s of pixel (i, j) from the pixel's corner.
void sampleJitter(int i, int j, int s, out real jx, out real jy) {
  jx = R(0.5);
  jy = R(0.5);
  if (params.samples <= 1) return;
  const uint64_t seed = (uint64_t(uint(params.seedHi)) << 32) | uint64_t(uint(params.seedLo));
  const uint64_t key = mixHash(seed ^ mixHash(uint64_t(j) * 65536ul + uint64_t(i)) ^ (uint64_t(s) << 40));
  jx = real(toUnit(mixHash(key)));
  jy = real(toUnit(mixHash(key + 1ul)));
}
