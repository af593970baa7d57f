// The lanes' dopri5 step and error norms built for the baseline x86-64 target only, without the
// AVX2 and AVX-512 clones that the dispatcher picks on machines that have them, so that the test of
// geodesic_test.cpp holds the clone of older CPUs to the one-ray step too.
#define BENDRAY_DOPRI5_LANES_FUNCTION kerrSchildDopri5LanesBaseline
#define BENDRAY_DOPRI5_LANES_NORMS dopri5LaneErrorNormsBaseline
#define BENDRAY_DOPRI5_LANES_TARGETS
#include "geodesic/dopri5_lanes.cpp"
