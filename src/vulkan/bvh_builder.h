// BVHs for the GPU, built by Embree's rtcBuildBVH with our own node callbacks (Embree's
// tutorials/bvh_builder) and flattened to GpuBvhNode arrays (each node holding both
// children's boxes) for ordered stack-based traversal in the kernel. Used for each mesh (over
// triangles) and for the top level (over instance boxes).
#pragma once

#include "core/bounds.h"
#include "core/math.h"

#include <shared/gpu_scene.h>

#include <vector>

namespace bendray {

// A child reference (gpu_scene.h): an inner node's index (>= 0), or a leaf of `count`
// (1..4) items from `first`, as -(first * 4 + count - 1) - 1.
// Items a leaf reference can address (its first item in 28 bits).
inline constexpr std::size_t kMaxBvhItems = std::size_t{1} << 28;
inline int bvhLeafRef(int first, int count) { return -(first * 4 + count - 1) - 1; }
inline int bvhLeafFirst(int ref) { return (-ref - 1) >> 2; }
inline int bvhLeafCount(int ref) { return ((-ref - 1) & 3) + 1; }
// The child references of a node.
inline int bvhChild(const gpu::GpuBvhNode& node, int c) {
  return c == 0 ? node.child0 : node.child1;
}

struct BvhRoot {
  int ref = 0;   // child reference of the root: a node, or a leaf where the tree is one leaf
  Bounds3f box;  // bounds of all items
};

// Builds a binary BVH (RTC_BUILD_QUALITY_MEDIUM, leaves of at most 4 items) over
// `boxes`, appending its nodes to `nodes` (child indices absolute) and returning the
// root. `order` receives the item indices in leaf order: leaf items are
// order[first .. first + count) relative to `itemOffset` (the caller stores the items in
// that order, from itemOffset on). Depth is limited so the kernel's traversal stack
// (BR_BVH_STACK) cannot overflow. Throws RuntimeError when Embree fails, when its
// callbacks broke an expectation (recorded on its threads, thrown after the build), or
// when the items reach past kMaxBvhItems; Embree's device and BVH are released either way.
BvhRoot buildBvh(const std::vector<Bounds3f>& boxes, int itemOffset,
                 std::vector<gpu::GpuBvhNode>& nodes, std::vector<int>& order);

}  // namespace bendray
