// Fixture of the shared-header rule's test (cmake/check_shared_kernels.cmake): included by
// both sides.
