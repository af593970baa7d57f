// Sky images and JPEG files are read and written by a module of the project's own,
// bendray_image_io.so (src/image/oiio/, linked to OpenImageIO), which the programs load
// with dlopen the first time they need it. OpenImageIO's Debian build brings in about 260
// shared libraries whose loading and relocation took 85 % of a command's start; a
// command that reads no sky and writes no JPEG never loads them (films, EXR and PNG, are
// written with OpenEXR and libpng, image_io.cpp; docs/benchmarks.md, "Start-up").
//
// The module is looked for, in this order, at $BENDRAY_IMAGE_MODULE, next to the running
// program (the build tree, or an install that puts it beside the binary), and at
// ../lib/bendray/ from the program's folder (an install into PREFIX/bin and
// PREFIX/lib/bendray).
#pragma once

#include "core/math.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace bendray {

// An image file's pixels as floats, interleaved.
struct ImagePixels {
  int width = 0, height = 0, channels = 0;
  bool floatingPoint = false;  // false: 8- or 16-bit integers (taken to be sRGB-encoded)
  std::vector<float> pixels;
};

// An opened sky (environment_map.h): radiance along a direction in the map's frame,
// filtered over a cone of angular radius `footprint`.
class EnvironmentLookup {
 public:
  virtual ~EnvironmentLookup() = default;
  virtual dvec3 radiance(const dvec3& mapDirection, double footprint) const = 0;
};

// What the module provides. Errors are thrown as InputError or RuntimeError (the module
// carries its own copy of core/error, whose exceptions the programs catch by type).
struct ImageModule {
  std::uint32_t abi = 0;  // kImageModuleAbi of the module's build
  // 8-bit sRGB RGB to .jpg (or any format OpenImageIO writes; atomically).
  void (*writeRgb8)(int width, int height, const std::uint8_t* rgb,
                    const std::filesystem::path& file) = nullptr;
  // The size of any image OpenImageIO reads, from its header. Returns "" or why the file
  // cannot be opened.
  std::string (*readSize)(const std::filesystem::path& file, int& width, int& height) = nullptr;
  // Any image OpenImageIO reads. Returns "" or why the file cannot be opened; throws
  // RuntimeError when its pixels cannot be read.
  std::string (*readPixels)(const std::filesystem::path& file, ImagePixels& out) = nullptr;
  // A sky for EnvironmentMap; errors name `sceneFile` and background.path.
  std::unique_ptr<EnvironmentLookup> (*openEnvironment)(
      const std::filesystem::path& image, const std::filesystem::path& sceneFile) = nullptr;
};

// Changes whenever ImageModule or a type it passes changes.
inline constexpr std::uint32_t kImageModuleAbi = 1;

// The module's entry point: extern "C" const ImageModule* bendray_image_module();
inline constexpr const char* kImageModuleEntry = "bendray_image_module";
inline constexpr const char* kImageModuleFile = "bendray_image_io.so";

// Loads the module on first use (thread-safe) and returns its functions. Throws
// RuntimeError naming every place it looked when it cannot be loaded.
const ImageModule& imageModule();

}  // namespace bendray
