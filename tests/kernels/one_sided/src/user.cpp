// Fixture of the shared-header rule's test (not compiled).
#include <shared/both_sides.h>
#include <shared/cpp_only.h>
