// The lanes' step-end tests built for AVX2 alone (no FMA), the clone CPUs without AVX-512
// run, so that geodesic_test.cpp holds it to the one-ray tracer's tests where the
// dispatcher picks the AVX-512 clone (called only where the CPU has AVX2).
#define BENDRAY_STEP_END_LANES_FUNCTION kerrSchildStepEndLanesAvx2
#define BENDRAY_STEP_END_LANES_TARGETS __attribute__((target("avx2")))
#include "geodesic/tracer_lanes.cpp"
