// Triangle meshes from any format Assimp reads (OBJ, PLY, glTF/GLB, STL, FBX, OFF, ...).
#pragma once

#include "core/math.h"

#include <filesystem>
#include <vector>

namespace bendray {

struct TriangleMesh {
  std::vector<vec3> positions;
  std::vector<vec3> normals;           // per vertex; empty when the file has none
  std::vector<glm::uvec3> triangles;   // vertex indices
};

// Loads every mesh of the file into one triangle mesh (node transforms applied).
// Degenerate and non-finite triangles are dropped. Missing, unreadable or empty files
// are InputErrors naming the file.
TriangleMesh loadMesh(const std::filesystem::path& file);

}  // namespace bendray
