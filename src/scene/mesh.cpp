// Mesh files through Assimp: every mesh of the file, node transforms baked in, merged
// into one indexed triangle mesh; triangles that no intersector can use are dropped.
#include "scene/mesh.h"

#include "core/error.h"
#include "scene/scene.h"

#include <unordered_map>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>

namespace bendray {

namespace {

bool isFinite(const aiVector3D& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Zero area, up to rounding: |e1 x e2| is twice the area; compare it with the squared
// length of the longest edge so the test does not depend on the mesh's scale.
bool isDegenerate(const vec3& a, const vec3& b, const vec3& c) {
  const dvec3 e1 = dvec3(b) - dvec3(a), e2 = dvec3(c) - dvec3(a), e3 = dvec3(c) - dvec3(b);
  const double twiceArea = glm::length(glm::cross(e1, e2));
  const double longest = std::max({glm::dot(e1, e1), glm::dot(e2, e2), glm::dot(e3, e3)});
  return !(twiceArea > 1e-12 * longest);
}

}  // namespace

TriangleMesh loadMesh(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(name, 0, "", "mesh file not found");

  Assimp::Importer importer;
  // Lines and points would come back as separate meshes (SortByPType); drop them.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Validate what the importer built before any post-processing step touches it: a
  // truncated file can leave indices out of range, on which the steps would crash.
  const aiScene* scene = importer.ReadFile(name, aiProcess_ValidateDataStructure);
  if (scene)
    scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                         aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene)
    throw InputError(name, 0, "",
                     fmt::format("cannot read the mesh file: {}", importer.GetErrorString()));

  // Normals are kept only when every mesh of the file has them, so that the merged mesh
  // has one normal per vertex or none.
  bool haveNormals = scene->mNumMeshes > 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if ((mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) && !mesh->HasNormals())
      haveNormals = false;
  }

  // Merge first (every vertex), then keep the valid triangles and only the vertices
  // they use.
  std::vector<vec3> positions, normals;
  std::vector<bool> vertexOk;
  std::vector<glm::uvec3> triangles;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    if (positions.size() + mesh->mNumVertices > std::numeric_limits<std::uint32_t>::max())
      throw InputError(name, 0, "", "mesh has more vertices than 32-bit indices can address");
    const auto base = static_cast<unsigned>(positions.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      positions.emplace_back(p.x, p.y, p.z);
      bool ok = isFinite(p);
      if (haveNormals) {
        const aiVector3D& n = mesh->mNormals[v];
        normals.emplace_back(n.x, n.y, n.z);
        ok = ok && isFinite(n);
      }
      vertexOk.push_back(ok);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      triangles.emplace_back(base + face.mIndices[0], base + face.mIndices[1],
                             base + face.mIndices[2]);
    }
  }

  TriangleMesh out;
  constexpr std::uint32_t kUnused = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> remap(positions.size(), kUnused);
  for (const glm::uvec3& t : triangles) {
    if (!vertexOk[t.x] || !vertexOk[t.y] || !vertexOk[t.z]) continue;
    if (isDegenerate(positions[t.x], positions[t.y], positions[t.z])) continue;
    glm::uvec3 kept;
    for (int c = 0; c < 3; ++c) {
      std::uint32_t& index = remap[t[c]];
      if (index == kUnused) {
        index = static_cast<std::uint32_t>(out.positions.size());
        out.positions.push_back(positions[t[c]]);
        if (haveNormals) out.normals.push_back(normals[t[c]]);
      }
      kept[c] = index;
    }
    out.triangles.push_back(kept);
  }
  if (out.triangles.empty())
    throw InputError(name, 0, "",
                     triangles.empty()
                         ? "mesh file has no triangles"
                         : fmt::format("mesh file has no usable triangles (all {} are "
                                       "degenerate or not finite)",
                                       triangles.size()));
  return out;
}

}  // namespace bendray

namespace bendray {

void subdivideMidpoint(TriangleMesh& mesh, int levels) {
  for (int level = 0; level < levels; ++level) {
    std::unordered_map<std::uint64_t, std::uint32_t> midpoints;
    midpoints.reserve(mesh.triangles.size() * 2);
    const bool hasNormals = !mesh.normals.empty();
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      const auto [it, inserted] =
          midpoints.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
      if (inserted) {
        mesh.positions.push_back(0.5f * (mesh.positions[a] + mesh.positions[b]));
        if (hasNormals) {
          const vec3 n = mesh.normals[a] + mesh.normals[b];
          const float len = glm::length(n);
          mesh.normals.push_back(len > 0 ? n / len : mesh.normals[a]);
        }
      }
      return it->second;
    };
    std::vector<glm::uvec3> next;
    next.reserve(mesh.triangles.size() * 4);
    for (const glm::uvec3& t : mesh.triangles) {
      const std::uint32_t ab = midpoint(t.x, t.y), bc = midpoint(t.y, t.z), ca = midpoint(t.z, t.x);
      next.emplace_back(t.x, ab, ca);
      next.emplace_back(ab, t.y, bc);
      next.emplace_back(ca, bc, t.z);
      next.emplace_back(ab, bc, ca);
    }
    mesh.triangles = std::move(next);
  }
}

TriangleMesh loadObjectMesh(const ObjectSpec& object) {
  TriangleMesh mesh = loadMesh(object.path);
  subdivideMidpoint(mesh, object.subdivide);
  return mesh;
}

}  // namespace bendray
