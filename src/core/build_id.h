// What this build was compiled from: a hash of its sources, generated at build time
// (cmake/build_id.cmake). Caches of results that depend on the code (the sweep's
// references) are keyed on it, so a rebuilt tracer never reuses an old result.
#pragma once

namespace bendray {

// 16 hex digits; changes whenever a file under src/, kernels/ or cmake/, or the
// top-level CMakeLists.txt, changes.
const char* buildSourceHash();

}  // namespace bendray
