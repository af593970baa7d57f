// Mesh loading through Assimp: formats, merging, normals, dropped triangles, errors.
#include "scene/mesh.h"

#include "scene_test_util.h"

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace bendray {
namespace {

using test::expectInputError;
using test::TempDir;

struct Bounds {
  vec3 lo{std::numeric_limits<float>::max()};
  vec3 hi{-std::numeric_limits<float>::max()};
};

Bounds boundsOf(const TriangleMesh& mesh) {
  Bounds b;
  for (const vec3& p : mesh.positions) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  return b;
}

void expectBounds(const TriangleMesh& mesh, const vec3& lo, const vec3& hi) {
  const Bounds b = boundsOf(mesh);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(b.lo[c], lo[c], 1e-6) << "axis " << c;
    EXPECT_NEAR(b.hi[c], hi[c], 1e-6) << "axis " << c;
  }
}

// Every index addresses a vertex, and every normal (if any) is unit length.
void expectWellFormed(const TriangleMesh& mesh) {
  for (const glm::uvec3& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) EXPECT_LT(t[c], mesh.positions.size());
  if (!mesh.normals.empty()) {
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    for (const vec3& n : mesh.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
  }
}

// The unit cube [0, 1]^3 as 8 shared vertices and 6 quads (12 triangles).
constexpr const char* kCubeObj = R"(# unit cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 4 8 7 3
f 1 5 8 4
f 2 3 7 6
)";

TEST(Mesh, ObjCube) {
  TempDir dir;
  const TriangleMesh mesh = loadMesh(dir.write("cube.obj", kCubeObj));
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_EQ(mesh.positions.size(), 8u);  // identical vertices joined
  EXPECT_TRUE(mesh.normals.empty());     // the file has none, and none are generated
  expectBounds(mesh, vec3(0), vec3(1));
  expectWellFormed(mesh);
}

TEST(Mesh, ObjNormalsAreKept) {
  TempDir dir;
  const TriangleMesh mesh = loadMesh(dir.write("quad.obj",
                                               "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 0\n"
                                               "vn 0 0 1\n"
                                               "f 1//1 2//1 3//1 4//1\n"));
  EXPECT_EQ(mesh.triangles.size(), 2u);
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  for (const vec3& n : mesh.normals) EXPECT_EQ(n, vec3(0, 0, 1));
  expectBounds(mesh, vec3(0), vec3(2, 3, 0));
}

TEST(Mesh, ObjObjectsAreMerged) {
  TempDir dir;
  const TriangleMesh mesh = loadMesh(dir.write("two.obj",
                                               "o first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
                                               "o second\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf 4 5 6\n"));
  EXPECT_EQ(mesh.triangles.size(), 2u);
  expectBounds(mesh, vec3(0), vec3(6, 6, 5));
  expectWellFormed(mesh);
}

TEST(Mesh, DegenerateAndNonFiniteTrianglesAreDropped) {
  TempDir dir;
  // One good triangle; one with three collinear vertices; one with a repeated vertex;
  // one with a NaN coordinate. Only the good one stays, and only its vertices.
  const TriangleMesh mesh = loadMesh(dir.write("bad.obj",
                                               "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                               "v 2 0 0\nv 3 0 0\nv 4 0 0\n"
                                               "v 0 0 7\n"
                                               "v nan 0 9\n"
                                               "f 1 2 3\n"
                                               "f 4 5 6\n"
                                               "f 1 7 7\n"
                                               "f 1 2 8\n"));
  ASSERT_EQ(mesh.triangles.size(), 1u);
  EXPECT_EQ(mesh.positions.size(), 3u);
  expectBounds(mesh, vec3(0), vec3(1, 1, 0));
  expectWellFormed(mesh);
}

constexpr const char* kCubePlyHeader = R"(ply
format ascii 1.0
comment unit cube
element vertex 8
property float x
property float y
property float z
element face 6
property list uchar int vertex_indices
end_header
)";

TEST(Mesh, PlyAscii) {
  TempDir dir;
  const std::string ply = std::string(kCubePlyHeader) +
                          "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                          "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 3 7 6 2\n4 0 4 7 3\n4 1 2 6 5\n";
  const TriangleMesh mesh = loadMesh(dir.write("cube.ply", ply));
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_TRUE(mesh.normals.empty());
  expectBounds(mesh, vec3(0), vec3(1));
  expectWellFormed(mesh);
}

template <class T>
void append(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

TEST(Mesh, PlyBinaryWithNormals) {
  TempDir dir;
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "element face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  const float vertices[3][6] = {{0, 0, 0, 0, 0, 1}, {4, 0, 0, 0, 0, 1}, {0, 2, 0, 0, 0, 1}};
  for (const auto& v : vertices)
    for (float f : v) append(ply, f);
  append(ply, std::uint8_t{3});
  for (std::uint32_t i : {0u, 1u, 2u}) append(ply, i);
  const TriangleMesh mesh = loadMesh(dir.write("tri.ply", ply));
  EXPECT_EQ(mesh.triangles.size(), 1u);
  ASSERT_EQ(mesh.normals.size(), 3u);
  EXPECT_EQ(mesh.normals[0], vec3(0, 0, 1));
  expectBounds(mesh, vec3(0), vec3(4, 2, 0));
}

TEST(Mesh, StlAscii) {
  TempDir dir;
  const TriangleMesh mesh = loadMesh(dir.write("quad.stl",
                                               "solid quad\n"
                                               " facet normal 0 0 1\n  outer loop\n"
                                               "   vertex 0 0 0\n   vertex 1 0 0\n   vertex 1 1 0\n"
                                               "  endloop\n endfacet\n"
                                               " facet normal 0 0 1\n  outer loop\n"
                                               "   vertex 0 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n"
                                               "  endloop\n endfacet\n"
                                               "endsolid quad\n"));
  EXPECT_EQ(mesh.triangles.size(), 2u);
  // STL stores a normal per facet; Assimp hands it out per vertex.
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  for (const vec3& n : mesh.normals) EXPECT_NEAR(n.z, 1.0f, 1e-6f);
  expectBounds(mesh, vec3(0), vec3(1, 1, 0));
}

TEST(Mesh, StlBinaryDropsNanTriangle) {
  TempDir dir;
  std::string stl(80, ' ');
  append(stl, std::uint32_t{2});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float facets[2][12] = {
      {0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0},
      {0, 0, 1, 0, 0, 0, 2, 0, 0, nan, 2, 0},
  };
  for (const auto& facet : facets) {
    for (float f : facet) append(stl, f);
    append(stl, std::uint16_t{0});
  }
  const TriangleMesh mesh = loadMesh(dir.write("tri.stl", stl));
  EXPECT_EQ(mesh.triangles.size(), 1u);
  expectBounds(mesh, vec3(0), vec3(2, 2, 0));
  expectWellFormed(mesh);
}

TEST(Mesh, Off) {
  TempDir dir;
  const TriangleMesh mesh =
      loadMesh(dir.write("cube.off",
                         "OFF\n8 6 0\n"
                         "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                         "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 3 7 6 2\n4 0 4 7 3\n4 1 2 6 5\n"));
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_TRUE(mesh.normals.empty());
  expectBounds(mesh, vec3(0), vec3(1));
  expectWellFormed(mesh);
}

TEST(Mesh, GltfNodeTransformIsApplied) {
  TempDir dir;
  // One triangle, its positions and indices in tri.bin; the node moves it by +10 in x.
  std::string bin;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) append(bin, f);
  for (std::uint16_t i : {std::uint16_t{0}, std::uint16_t{1}, std::uint16_t{2}}) append(bin, i);
  append(bin, std::uint16_t{0});  // pad to 4 bytes
  dir.write("tri.bin", bin);
  const TriangleMesh mesh = loadMesh(dir.write("tri.gltf", R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0, "translation": [10, 0, 0]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"uri": "tri.bin", "byteLength": 44}],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 36},
    {"buffer": 0, "byteOffset": 36, "byteLength": 6}
  ],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
  ]
})"));
  EXPECT_EQ(mesh.triangles.size(), 1u);
  expectBounds(mesh, vec3(10, 0, 0), vec3(11, 1, 0));
}

TEST(Mesh, GlbBinaryContainer) {
  TempDir dir;
  // Two triangles (a unit quad in the xz-plane) in one GLB: a JSON chunk and a BIN chunk.
  std::string bin;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 0.f, 1.f, 0.f, 0.f, 1.f}) append(bin, f);
  for (int i : {0, 2, 1, 0, 3, 2}) append(bin, static_cast<std::uint16_t>(i));
  std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
"nodes": [{"mesh": 0}],
"meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
"buffers": [{"byteLength": 60}],
"bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
"accessors": [
 {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 0, 1]},
 {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}]})";
  while (json.size() % 4) json += ' ';
  ASSERT_EQ(bin.size() % 4, 0u);
  std::string glb;
  append(glb, std::uint32_t{0x46546C67});  // "glTF"
  append(glb, std::uint32_t{2});
  append(glb, static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  append(glb, static_cast<std::uint32_t>(json.size()));
  append(glb, std::uint32_t{0x4E4F534A});  // "JSON"
  glb += json;
  append(glb, static_cast<std::uint32_t>(bin.size()));
  append(glb, std::uint32_t{0x004E4942});  // "BIN\0"
  glb += bin;
  const TriangleMesh mesh = loadMesh(dir.write("quad.glb", glb));
  EXPECT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.positions.size(), 4u);
  expectBounds(mesh, vec3(0), vec3(1, 0, 1));
  expectWellFormed(mesh);
}

TEST(Mesh, MissingFile) {
  TempDir dir;
  const auto file = dir.path() / "nope.obj";
  const InputError e = expectInputError([&] { loadMesh(file); });
  EXPECT_EQ(e.file(), file.string());
  EXPECT_NE(e.detail().find("not found"), std::string::npos) << e.what();
}

TEST(Mesh, CorruptFile) {
  TempDir dir;
  // A binary PLY whose data stops after one of its 100 vertices.
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 100\n"
      "property float x\nproperty float y\nproperty float z\n"
      "element face 50\nproperty list uchar uint vertex_indices\nend_header\n";
  for (float f : {1.f, 2.f, 3.f}) append(ply, f);
  const auto truncated = dir.write("truncated.ply", ply);
  const InputError e = expectInputError([&] { loadMesh(truncated); });
  EXPECT_EQ(e.file(), truncated.string());

  const auto garbage =
      dir.write("garbage.glb", std::string("\x01\x02\x03 not a mesh at all \xff\xfe"));
  const InputError g = expectInputError([&] { loadMesh(garbage); });
  EXPECT_EQ(g.file(), garbage.string());
  EXPECT_NE(g.detail().find("cannot read"), std::string::npos) << g.what();
}

TEST(Mesh, NoTriangles) {
  TempDir dir;
  const auto points = dir.write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const InputError e = expectInputError([&] { loadMesh(points); });
  EXPECT_EQ(e.file(), points.string());

  // Only degenerate triangles: nothing usable left.
  const auto flat = dir.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  const InputError d = expectInputError([&] { loadMesh(flat); });
  EXPECT_NE(d.detail().find("no usable triangles"), std::string::npos) << d.what();
}

}  // namespace
}  // namespace bendray

TEST(MeshSubdivision, MidpointSubdivisionQuadruplesTrianglesAndKeepsTheSurfaceWatertight) {
  // A unit tetrahedron: 4 triangles, 6 edges.
  bendray::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  bendray::subdivideMidpoint(m, 2);
  EXPECT_EQ(m.triangles.size(), 64u);
  // Euler characteristic of a closed surface: V - E + F = 2, E = 3F/2 when watertight.
  EXPECT_EQ(static_cast<long>(m.positions.size()) - 3 * 64 / 2 + 64, 2);
  // Midpoints lie on the original faces: the area is unchanged.
  double area = 0;
  for (const auto& t : m.triangles)
    area += 0.5 * glm::length(glm::cross(glm::dvec3(m.positions[t.y] - m.positions[t.x]),
                                         glm::dvec3(m.positions[t.z] - m.positions[t.x])));
  EXPECT_NEAR(area, 1.5 + std::sqrt(3.0) / 2, 1e-6);
}
