// The lanes' step-end tests built for the baseline x86-64 target only, without the AVX2
// and AVX-512 clones that the dispatcher picks on machines that have them, so that the test of
// geodesic_test.cpp holds the clone of older CPUs to the one-ray tracer's tests too.
#define BENDRAY_STEP_END_LANES_FUNCTION kerrSchildStepEndLanesBaseline
#define BENDRAY_STEP_END_LANES_TARGETS
#include "geodesic/tracer_lanes.cpp"
