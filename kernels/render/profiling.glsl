// The kernel's counters: the scene queries of an invocation and, in the timed variant
// (BR_CLOCK), the subgroup clock cycles of the invocation, of its scene queries and of
// its integration steps (docs/vulkan.md, "Where the time goes"; BR_CLOCK_START and
// BR_CLOCK_ADD cost nothing in the untimed variants); and the loop-cap probe. The counters
// and clocks are of one dispatch: each adds its own to the pixel.

int gQueries;
#ifdef BR_CLOCK
uint64_t gInvocationStart, gQueryCycles, gStepCycles;
// The cycles since `start`, modulo 2^32: lavapipe's clock is a 32-bit counter widened
// with its sign, so that a 64-bit difference across its wrap or its sign change comes out
// near 2^64 (its kerr_disk profile at 320x180 summed 8 such lanes to 1.5e20 cycles); an
// invocation's intervals stay far below 2^32 cycles (2 s at 2 GHz) on the devices timed.
uint64_t cyclesSince(uint64_t start) { return uint64_t(uint(clockARB()) - uint(start)); }
#define BR_CLOCK_START(c) const uint64_t c = clockARB()
#define BR_CLOCK_ADD(total, c) total += cyclesSince(c)
#else
#define BR_CLOCK_START(c)
#define BR_CLOCK_ADD(total, c)
#endif

// The counters of an invocation start at zero (the clock at its start).
void startCounters() {
  gQueries = 0;
#ifdef BR_CLOCK
  gInvocationStart = clockARB();
  gQueryCycles = 0ul;
  gStepCycles = 0ul;
#endif
}

// The invocation's counters added to its pixel: its scene queries and, timed, its cycles.
void addCounters(inout GpuPixel px) {
  px.queries += float(gQueries);
#ifdef BR_CLOCK
  px.cycles += float(cyclesSince(gInvocationStart));
  px.queryCycles += float(gQueryCycles);
  px.stepCycles += float(gStepCycles);
#endif
}

// The loop-cap probe. llvmpipe (lavapipe) bounds every shader invocation's loops: one
// counter per invocation's group of SIMD lanes, set to LP_MAX_TGSI_LOOP_ITERATIONS
// (65535) and decremented at every pass round any loop, ends all its loops once it runs
// out (Mesa, gallivm/lp_bld_ir_common.c, lp_exec_endloop). A dispatch bounds the passes
// of its walks (GpuPush::passBudget, the rays resume in the next) so that this never
// happens; the probe tells whether it did: a loop of params.loopProbe (2, unknown to the
// compiler) passes that runs fewer says that this invocation's group ran out, and the
// pixel is flagged (loopCapFlag), which the host counts and reports. Elsewhere the probe
// always runs its two passes. Run at the end of every dispatch of the pixel.
bool loopCapRanOut() {
  int probePasses = 0;
  for (int q = 0; q < params.loopProbe; ++q) ++probePasses;
  return probePasses < params.loopProbe;
}

// The pixel flagged as cut short by the device.
void loopCapFlag(inout GpuPixel px) {
  if (px.fate < float(BR_FATE_LOOP_CAP)) px.fate += float(BR_FATE_LOOP_CAP);
}
