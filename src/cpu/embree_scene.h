// The scene's geometry in Intel Embree 3, as the CPU reference renderer's segment
// intersector: every integration step's chord is one rtcIntersect1 against everything
// (docs/geometry.md describes precision, normals and bounds).
//
// * Meshes are world-space RTC_GEOMETRY_TYPE_TRIANGLE geometry (the transform baked in:
//   one placement traverses faster without an instance level).
// * Instances load their mesh once into a child RTCScene and add one
//   RTC_GEOMETRY_TYPE_INSTANCE per matrix; memory is one mesh plus about 2 KiB per
//   instance (measured in tests/cpu/embree_scene_test.cpp).
// * Spheres, planes, thin disks and SDF disks are RTC_GEOMETRY_TYPE_USER primitives with
//   exact callbacks that run in double precision on the caller's double ray.
#pragma once

#include "core/bounds.h"
#include "geodesic/segment_intersector.h"
#include "scene/scene.h"

#include <embree3/rtcore.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bendray {

class EmbreeScene final : public SegmentIntersector {
 public:
  // Builds every object of `scene.objects` (meshes through loadMesh). Bad objects
  // (a disk around a missing mass, a mesh file that cannot be read) are InputErrors;
  // Embree failures are RuntimeErrors carrying Embree's message.
  explicit EmbreeScene(const Scene& scene);
  ~EmbreeScene() override;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  // Embree needs flush-to-zero and denormals-are-zero on every thread that traces
  // (oneTBB workers included). It changes the thread's MXCSR, so it applies to the
  // thread's SSE double arithmetic too.
  static void enableFlushToZero();

  bool intersectSegment(const dvec3& a, const dvec3& b, SegmentHit& hit) const override;
  // tnear is 0: a caller continuing from a surface offsets `origin` itself.
  bool intersectRay(const dvec3& origin, const dvec3& dir, double tMax,
                    SegmentHit& hit) const override;
  bool nearGeometry(const dvec3& a, const dvec3& b, double margin) const override;

  // World bounds of all finite geometry (planes excluded); empty for a scene of planes.
  const Bounds3d& bounds() const { return bounds_; }
  // Triangles as traversed: a mesh counts once per instance.
  std::size_t triangleCount() const { return triangleCount_; }
  // Internal records the callbacks and hit reconstruction read; public only so that the
  // translation unit's free functions can name them.
  struct TriangleData;
  struct AnalyticData;
  struct NearEntry;
  struct InstanceTransform;

 private:
  bool trace(const dvec3& origin, const dvec3& dir, double tMax, SegmentHit& hit) const;
  void addMesh(int object, const ObjectSpec& spec);
  void addInstances(int object, const ObjectSpec& spec);
  void addAnalytic(int object, const ObjectSpec& spec, const Scene& scene);
  void buildInstanceBounds();
  void checkDevice(const char* what) const;

  struct GeometryRef {
    int object = -1;
    const TriangleData* triangles = nullptr;  // mesh or instanced mesh
    const AnalyticData* analytic = nullptr;   // user geometry
    int instance = -1;                        // instances: index into instanceTransforms_
  };

  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<RTCScene> childScenes_;
  std::unique_ptr<std::string> deviceError_;  // first Embree error (callback target)
  std::vector<GeometryRef> geometries_;       // indexed by top-level geomID
  std::vector<std::unique_ptr<TriangleData>> triangleData_;
  std::vector<std::unique_ptr<AnalyticData>> analyticData_;
  std::vector<NearEntry> nearEntries_;
  std::vector<InstanceTransform> instanceTransforms_;  // every instance, all objects
  std::vector<Bounds3d> instanceBoxes_;                // world box of every instance, same order
  std::vector<dvec4> instanceSpheres_;      // world bounding sphere (centre, radius), same order
  RTCScene instanceBoundsScene_ = nullptr;  // the instance boxes as user primitives, for
                                            // nearGeometry's point queries
  Bounds3d instanceBounds_;                 // union of all instance boxes
  Bounds3d bounds_;
  std::size_t triangleCount_ = 0;
};

}  // namespace bendray
