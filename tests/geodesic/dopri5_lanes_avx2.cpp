// The lanes' dopri5 step and error norms built for AVX2 alone (no FMA), the clone CPUs
// without AVX-512 run, so that geodesic_test.cpp holds it to the one-ray step where the
// dispatcher picks the AVX-512 clone (called only where the CPU has AVX2).
#define BENDRAY_DOPRI5_LANES_FUNCTION kerrSchildDopri5LanesAvx2
#define BENDRAY_DOPRI5_LANES_NORMS dopri5LaneErrorNormsAvx2
#define BENDRAY_DOPRI5_LANES_TARGETS __attribute__((target("avx2")))
#include "geodesic/dopri5_lanes.cpp"
