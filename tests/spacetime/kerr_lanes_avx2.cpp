// The lanes' right-hand side built for AVX2 alone (no FMA), the clone CPUs without
// AVX-512 run, so that spacetime_test.cpp holds it to the one-ray code where the
// dispatcher picks the AVX-512 clone (called only where the CPU has AVX2).
#define BENDRAY_LANES_FUNCTION kerrSchildDerivativesLanesAvx2
#define BENDRAY_LANES_TARGETS __attribute__((target("avx2")))
#include "spacetime/kerr_schild_lanes.cpp"
