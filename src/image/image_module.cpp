#include "image/image_module.h"

#include "core/error.h"

#include <fmt/format.h>

#include <cstdlib>
#include <system_error>

#include <dlfcn.h>

namespace bendray {

namespace {

const ImageModule* load() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("BENDRAY_IMAGE_MODULE"); env && *env)
    candidates.emplace_back(env);
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    candidates.push_back(self.parent_path() / kImageModuleFile);
    candidates.push_back(
        (self.parent_path() / ".." / "lib" / "bendray" / kImageModuleFile).lexically_normal());
  }
  std::string tried;
  for (const std::filesystem::path& path : candidates) {
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = ::dlerror();
      tried += fmt::format("\n  {}: {}", path.string(), why ? why : "cannot be loaded");
      continue;
    }
    // The module stays loaded for the process's life: its objects (skies) may outlive
    // any caller.
    using Entry = const ImageModule* (*)();
    const auto entry = reinterpret_cast<Entry>(::dlsym(handle, kImageModuleEntry));
    const ImageModule* module = entry ? entry() : nullptr;
    if (!module || module->abi != kImageModuleAbi) {
      tried +=
          fmt::format("\n  {}: {}", path.string(),
                      !entry ? "no entry point"
                             : fmt::format("built for another bendray (interface {}, expected {})",
                                           module ? module->abi : 0, kImageModuleAbi));
      continue;
    }
    return module;
  }
  throw RuntimeError(fmt::format(
      "cannot load the image module {} (it reads and writes every image file); "
      "looked at:{}",
      kImageModuleFile, tried.empty() ? std::string("\n  (nowhere: no program path)") : tried));
}

}  // namespace

const ImageModule& imageModule() {
  static const ImageModule* module = load();
  return *module;
}

}  // namespace bendray
