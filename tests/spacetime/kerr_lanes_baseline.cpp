// The lanes' right-hand side built for the baseline x86-64 target only, without the AVX2
// and AVX-512 clones that the dispatcher picks on machines that have them, so that the test of
// spacetime_test.cpp holds the clone of older CPUs to the one-ray code too.
#define BENDRAY_LANES_FUNCTION kerrSchildDerivativesLanesBaseline
#define BENDRAY_LANES_TARGETS
#include "spacetime/kerr_schild_lanes.cpp"
