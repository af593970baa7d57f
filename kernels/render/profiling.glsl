// render.comp's counters: the scene queries of an invocation and, in the timed variant
// (BR_CLOCK), the subgroup clock cycles of its scene queries and its integration steps
// (docs/vulkan.md, "Where the time goes"). BR_CLOCK_START / BR_CLOCK_ADD cost nothing
// in the untimed variants.

int gQueries;
#ifdef BR_CLOCK
uint64_t gQueryCycles, gStepCycles;
#define BR_CLOCK_START(c) const uint64_t c = clockARB()
#define BR_CLOCK_ADD(total, c) total += clockARB() - c
#else
#define BR_CLOCK_START(c)
#define BR_CLOCK_ADD(total, c)
#endif
