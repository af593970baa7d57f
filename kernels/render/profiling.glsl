// The kernel's counters: the scene queries of an invocation and, in the timed variant
// (BR_CLOCK), the subgroup clock cycles of the invocation, of its scene queries and of
// its integration steps (docs/vulkan.md, "Where the time goes"; BR_CLOCK_START and
// BR_CLOCK_ADD cost nothing in the untimed variants); and the loop-cap probe.

int gQueries;
#ifdef BR_CLOCK
uint64_t gInvocationStart, gQueryCycles, gStepCycles;
#define BR_CLOCK_START(c) const uint64_t c = clockARB()
#define BR_CLOCK_ADD(total, c) total += clockARB() - c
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
  px.cycles += float(clockARB() - gInvocationStart);
  px.queryCycles += float(gQueryCycles);
  px.stepCycles += float(gStepCycles);
#endif
}

// The loop-cap probe. llvmpipe (lavapipe) bounds every shader invocation's loops: one
// counter per invocation's group of SIMD lanes, set to LP_MAX_TGSI_LOOP_ITERATIONS
// (65535) and decremented at every pass round any loop, ends all its loops once it runs
// out (Mesa, gallivm/lp_bld_ir_common.c, lp_exec_endloop). A ray cut short that way
// falls out of traceRay's loop as budget exhausted, whatever integrator.max_steps, and
// every later loop of the group (shadow rays, BVH traversals) stops after one pass. A
// loop of params.loopProbe (2, unknown to the compiler) passes that runs fewer tells
// that this happened to the group this pixel ran in; the host counts and reports these
// pixels. Elsewhere the probe always runs its two passes. Run after the pixel's samples.
void probeLoopCap(inout GpuPixel px) {
  int probePasses = 0;
  for (int q = 0; q < params.loopProbe; ++q) ++probePasses;
  if (probePasses < params.loopProbe && px.fate < float(BR_FATE_LOOP_CAP)) px.fate += float(BR_FATE_LOOP_CAP);
}
