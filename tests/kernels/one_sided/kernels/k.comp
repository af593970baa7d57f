// Fixture of the shared-header rule's test (not compiled).
#include "render/stage.glsl"
