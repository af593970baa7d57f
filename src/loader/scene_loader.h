// Scene files (TOML, docs/scenes.md) to Scene. Every problem is an InputError naming the
// file, line and key, what was expected and what was found.
#pragma once

#include "scene/scene.h"

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace bendray {

// Reads, overrides and validates a scene file. `overrides` are `section.key=value`
// strings from `--set`: the value is parsed as a TOML value, and a bare word that is not
// valid TOML is taken as a string.
Scene loadScene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// The same from text in memory; `file` names it in messages and anchors relative paths.
Scene parseScene(std::string_view text, const std::filesystem::path& file,
                 const std::vector<std::string>& overrides = {});

}  // namespace bendray
