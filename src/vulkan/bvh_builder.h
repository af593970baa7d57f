// BVHs for the GPU, built by Embree's rtcBuildBVH with our own node callbacks (Embree's
// tutorials/bvh_builder) and flattened to GpuBvhNode arrays for stack-based traversal in
// the kernel. Used for each mesh (over triangles) and for the top level (over instance
// boxes).
#pragma once

#include "core/math.h"

#include <shared/gpu_scene.h>

#include <bit>
#include <vector>

namespace bendray {

// The node's two integers (gpu_scene.h), as the bits of lower.w and upper.w.
inline void setBvhLinks(gpu::GpuBvhNode& node, int a, int b) {
  node.lower.w = std::bit_cast<float>(a);
  node.upper.w = std::bit_cast<float>(b);
}
inline int bvhLinkA(const gpu::GpuBvhNode& node) { return std::bit_cast<int>(node.lower.w); }
inline int bvhLinkB(const gpu::GpuBvhNode& node) { return std::bit_cast<int>(node.upper.w); }

struct BvhBox {
  vec3 lower{0.0f};
  vec3 upper{0.0f};
};

// Builds a binary BVH (RTC_BUILD_QUALITY_MEDIUM, leaves of at most 4 items) over
// `boxes`, appending its nodes to `nodes` (children indices absolute) and returning the
// root's index. `order` receives the item indices in leaf order: leaf items are
// order[first .. first + count) relative to `itemOffset` (the caller stores the items in
// that order, from itemOffset on). Depth is limited so the kernel's traversal stack
// (BR_BVH_STACK) cannot overflow. Throws RuntimeError when Embree fails.
int buildBvh(const std::vector<BvhBox>& boxes, int itemOffset, std::vector<gpu::GpuBvhNode>& nodes,
             std::vector<int>& order);

}  // namespace bendray
