// Fixture of the shared-header rule's test (not compiled): a stage file a kernel includes.
#include "shared/both_sides.h"
#include "shared/kernel_only.h"
