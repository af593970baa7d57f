// libFuzzer target for the scene loader (issue 7): any input text must either parse into
// a Scene or be refused with an InputError (every problem in a scene file is an error
// naming file, line and key: docs/conventions.md "Scene files"). Any other exception, a
// crash, a hang, a leak or undefined behaviour is a finding. Built by tools/fuzz.sh
// (clang, -fsanitize=fuzzer,address,undefined), or by CMake with -DBENDRAY_BUILD_FUZZERS=ON
// under clang.
#include "core/error.h"
#include "loader/scene_loader.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    bendray::Scene scene = bendray::parseScene(text, "fuzz.toml");
    (void)scene;
  } catch (const bendray::InputError&) {
    // The documented way to refuse a scene.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_scene_loader: unexpected exception: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz_scene_loader: unexpected non-std exception\n");
    std::abort();
  }
  return 0;
}
