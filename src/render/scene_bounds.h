// The box of a scene's finite geometry as both renderers see it: what the adaptive
// renderer's influence regions must reach (render/influence.h) and what `profile` charts
// (docs/vulkan.md, "The influence radius").
#pragma once

#include "core/bounds.h"
#include "scene/mesh.h"
#include "scene/scene.h"

namespace bendray {

struct GeometryBounds {
  Bounds3d finite;      // spheres, disks and every mesh placement; empty without them
  bool planes = false;  // the scene has infinite geometry
  bool any() const { return !finite.empty() || planes; }
};

// The analytic objects' part: spheres and disks (around their mass; a disk around a
// missing mass is left out, the loader refuses it), and whether planes exist.
GeometryBounds analyticBounds(const Scene& scene);

// One placement of a mesh whose (object- or world-space) vertex box is `objectBox`: the 8
// corners under `placement`, padded by 1e-6 of the box's size against the float rounding
// of a transformed ray (as the CPU's Embree bounds), in float as the GPU's BVH stores it.
Bounds3f placementBounds(const Bounds3f& objectBox, const dmat4& placement);

// The float box of `mesh`'s vertices mapped by `toSpace`, each vertex rounded to float as
// the GPU stores it.
Bounds3f vertexBounds(const TriangleMesh& mesh, const dmat4& toSpace);

// The whole scene's bounds: analyticBounds plus every mesh placement (meshes are loaded:
// plain meshes in world vertices, instanced meshes' object boxes under each matrix).
GeometryBounds sceneGeometryBounds(const Scene& scene);

}  // namespace bendray
