#include "render/scene_bounds.h"

#include <algorithm>
#include <limits>

namespace bendray {

GeometryBounds analyticBounds(const Scene& scene) {
  GeometryBounds g;
  for (const ObjectSpec& spec : scene.objects) {
    switch (spec.type) {
      case ObjectKind::Sphere:
        g.finite.extend(spec.center - spec.radius);
        g.finite.extend(spec.center + spec.radius);
        break;
      case ObjectKind::Plane: g.planes = true; break;
      case ObjectKind::Disk:
        if (spec.around >= 0 && spec.around < static_cast<int>(scene.spacetime.masses.size())) {
          const dvec3 c = scene.spacetime.masses[static_cast<std::size_t>(spec.around)].position;
          g.finite.extend(c - spec.outer);
          g.finite.extend(c + spec.outer);
        }
        break;
      case ObjectKind::Mesh:
      case ObjectKind::Instances: break;
    }
  }
  return g;
}

Bounds3f placementBounds(const Bounds3f& objectBox, const dmat4& placement) {
  const Bounds3d box =
      transformBounds(placement, Bounds3d(dvec3(objectBox.lower), dvec3(objectBox.upper)));
  const double pad = 1e-6 * std::max({glm::length(box.lower), glm::length(box.upper), 1.0});
  return Bounds3f(vec3(box.lower - pad), vec3(box.upper + pad));
}

Bounds3f vertexBounds(const TriangleMesh& mesh, const dmat4& toSpace) {
  Bounds3f box;
  for (const auto& v : mesh.positions) box.extend(vec3(dvec3(toSpace * dvec4(dvec3(v), 1.0))));
  return box;
}

GeometryBounds sceneGeometryBounds(const Scene& scene) {
  GeometryBounds g = analyticBounds(scene);
  for (const ObjectSpec& spec : scene.objects) {
    if (spec.type != ObjectKind::Mesh && spec.type != ObjectKind::Instances) continue;
    const bool plain = spec.type == ObjectKind::Mesh;
    if (!plain && spec.instances.empty()) continue;
    const Bounds3f objectBox =
        vertexBounds(loadObjectMesh(spec), plain ? spec.transform : dmat4(1.0));
    for (const dmat4& m : plain ? std::vector<dmat4>{dmat4(1.0)} : spec.instances) {
      const Bounds3f box = placementBounds(objectBox, m);
      g.finite.extend(dvec3(box.lower));
      g.finite.extend(dvec3(box.upper));
    }
  }
  return g;
}

}  // namespace bendray
