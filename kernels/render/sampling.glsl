// The sample jitter (src/cpu/cpu_renderer.cpp): a pixel's sample s is jittered by a hash
// of the seed, the pixel and s.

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
