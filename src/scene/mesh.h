// Triangle meshes from any format Assimp reads (OBJ, PLY, glTF/GLB, STL, FBX, OFF, ...).
#pragma once

#include "core/math.h"

#include <filesystem>
#include <vector>

namespace bendray {

struct TriangleMesh {
  std::vector<vec3> positions;
  std::vector<vec3> normals;          // per vertex; empty when the file has none
  std::vector<glm::uvec3> triangles;  // vertex indices
};

// Loads every mesh of the file into one triangle mesh (node transforms applied).
// Degenerate and non-finite triangles are dropped. Missing, unreadable or empty files
// are InputErrors naming the file.
TriangleMesh loadMesh(const std::filesystem::path& file);

// Midpoint subdivision: every triangle becomes four (edge midpoints shared between
// neighbours, so the mesh stays watertight); vertex normals, when present, are averaged
// and renormalized at the new vertices. Each level multiplies the triangle count by 4.
void subdivideMidpoint(TriangleMesh& mesh, int levels);

// The mesh of a mesh or instances object: loadMesh, then `subdivide` levels.
struct ObjectSpec;
TriangleMesh loadObjectMesh(const ObjectSpec& object);

}  // namespace bendray
