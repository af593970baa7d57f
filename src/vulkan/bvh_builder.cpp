#include "vulkan/bvh_builder.h"

#include "core/error.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

namespace bendray {

namespace {

// Nodes as rtcBuildBVH makes them, in its thread-local allocator's memory (freed by
// rtcReleaseBVH, so the tree is flattened before release).
struct BuildNode {
  RTCBounds bounds[2]{};
  BuildNode* children[2]{nullptr, nullptr};
  int count = 0;  // > 0: a leaf
  unsigned items[4]{};
};

// The callbacks run on Embree's TBB worker threads, where nothing may throw or abort
// through Embree's frames: a broken expectation is recorded here (the first message
// kept) and turned into a RuntimeError once rtcBuildBVH has returned.
struct BuildState {
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::string message;
  void fail(const char* what) noexcept {
    if (failed.exchange(true)) return;
    try {
      const std::lock_guard<std::mutex> lock(mutex);
      message = what;
    } catch (...) {
    }
  }
};

void* createNode(RTCThreadLocalAllocator alloc, unsigned int childCount, void* user) {
  if (childCount > 2)
    static_cast<BuildState*>(user)->fail("Embree made a node of more than 2 children");
  void* memory = rtcThreadLocalAlloc(alloc, sizeof(BuildNode), 16);
  return new (memory) BuildNode();
}

void setChildren(void* nodePtr, void** children, unsigned int childCount, void* user) {
  auto* node = static_cast<BuildNode*>(nodePtr);
  if (childCount != 2)
    static_cast<BuildState*>(user)->fail("Embree gave an inner node other than 2 children");
  for (unsigned i = 0; i < std::min(childCount, 2u); ++i)
    node->children[i] = static_cast<BuildNode*>(children[i]);
}

void setBounds(void* nodePtr, const RTCBounds** bounds, unsigned int childCount, void*) {
  auto* node = static_cast<BuildNode*>(nodePtr);
  for (unsigned i = 0; i < std::min(childCount, 2u); ++i) node->bounds[i] = *bounds[i];
}

void* createLeaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count,
                 void* user) {
  if (count < 1 || count > 4)
    static_cast<BuildState*>(user)->fail("Embree made a leaf of other than 1 to 4 items");
  void* memory = rtcThreadLocalAlloc(alloc, sizeof(BuildNode), 16);
  auto* node = new (memory) BuildNode();
  node->count = static_cast<int>(std::clamp<size_t>(count, 1, 4));
  for (int i = 0; i < node->count; ++i) node->items[i] = prims[i].primID;
  return node;
}

// Owners of the Embree device and BVH: released however buildBvh leaves.
struct DeviceRelease {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct BvhRelease {
  void operator()(RTCBVH b) const { rtcReleaseBVH(b); }
};

gpu::vec3 lowerOf(const RTCBounds& b) { return {b.lower_x, b.lower_y, b.lower_z}; }
gpu::vec3 upperOf(const RTCBounds& b) { return {b.upper_x, b.upper_y, b.upper_z}; }

}  // namespace

BvhRoot buildBvh(const std::vector<Bounds3f>& boxes, int itemOffset,
                 std::vector<gpu::GpuBvhNode>& nodes, std::vector<int>& order) {
  BENDRAY_CHECK(!boxes.empty(), "BVH over nothing");
  const std::unique_ptr<RTCDeviceTy, DeviceRelease> device(rtcNewDevice(nullptr));
  if (!device) throw RuntimeError("Embree: cannot create a device to build a GPU BVH");
  std::vector<RTCBuildPrimitive> prims(boxes.size());
  RTCBounds all{};
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    RTCBuildPrimitive& p = prims[i];
    p.lower_x = boxes[i].lower.x, p.lower_y = boxes[i].lower.y, p.lower_z = boxes[i].lower.z;
    p.upper_x = boxes[i].upper.x, p.upper_y = boxes[i].upper.y, p.upper_z = boxes[i].upper.z;
    p.geomID = 0;
    p.primID = static_cast<unsigned>(i);
  }
  // Declared after the device, so released before it.
  const std::unique_ptr<RTCBVHTy, BvhRelease> bvh(rtcNewBVH(device.get()));
  if (!bvh) throw RuntimeError("Embree: cannot create a BVH");
  BuildState state;
  RTCBuildArguments args = rtcDefaultBuildArguments();
  args.byteSize = sizeof(args);
  args.buildFlags = RTC_BUILD_FLAG_NONE;
  args.buildQuality = RTC_BUILD_QUALITY_MEDIUM;
  args.maxBranchingFactor = 2;
  args.maxDepth = BR_BVH_STACK / 2 - 2;
  args.sahBlockSize = 1;
  args.minLeafSize = 1;
  args.maxLeafSize = 4;
  args.traversalCost = 1.0f;
  args.intersectionCost = 1.0f;
  args.bvh = bvh.get();
  args.primitives = prims.data();
  args.primitiveCount = prims.size();
  args.primitiveArrayCapacity = prims.size();
  args.createNode = createNode;
  args.setNodeChildren = setChildren;
  args.setNodeBounds = setBounds;
  args.createLeaf = createLeaf;
  args.userPtr = &state;
  auto* root = static_cast<BuildNode*>(rtcBuildBVH(&args));
  if (!root)
    throw RuntimeError(fmt::format("Embree: rtcBuildBVH failed (error {})",
                                   static_cast<int>(rtcGetDeviceError(device.get()))));
  if (state.failed) throw RuntimeError(fmt::format("building a GPU BVH: {}", state.message));

  BvhRoot result;
  all.lower_x = all.lower_y = all.lower_z = 1e30f;
  all.upper_x = all.upper_y = all.upper_z = -1e30f;
  for (const Bounds3f& b : boxes) {
    all.lower_x = std::min(all.lower_x, b.lower.x), all.lower_y = std::min(all.lower_y, b.lower.y);
    all.lower_z = std::min(all.lower_z, b.lower.z);
    all.upper_x = std::max(all.upper_x, b.upper.x), all.upper_y = std::max(all.upper_y, b.upper.y);
    all.upper_z = std::max(all.upper_z, b.upper.z);
  }
  result.box.lower = vec3(all.lower_x, all.lower_y, all.lower_z);
  result.box.upper = vec3(all.upper_x, all.upper_y, all.upper_z);
  // Flatten depth first: a leaf becomes a reference in its parent (no node of its own),
  // an inner node one GpuBvhNode with both children's boxes (Aila & Laine 2009), so one
  // fetch tests both children.
  std::function<int(const BuildNode*)> flatten = [&](const BuildNode* n) {
    if (n->count > 0) {
      // A leaf reference holds its first item in 28 bits (gpu_scene.h).
      if (static_cast<std::size_t>(itemOffset) + order.size() + static_cast<std::size_t>(n->count) >
          kMaxBvhItems)
        throw RuntimeError(
            fmt::format("the scene has more BVH items than a GPU leaf reference can address ({})",
                        kMaxBvhItems));
      const int ref = bvhLeafRef(itemOffset + static_cast<int>(order.size()), n->count);
      for (int i = 0; i < n->count; ++i) order.push_back(static_cast<int>(n->items[i]));
      return ref;
    }
    const int index = static_cast<int>(nodes.size());
    nodes.push_back({});
    const int left = flatten(n->children[0]);
    const int right = flatten(n->children[1]);
    gpu::GpuBvhNode& out = nodes[static_cast<std::size_t>(index)];
    out.child0Lower = lowerOf(n->bounds[0]);
    out.child0 = left;
    out.child0Upper = upperOf(n->bounds[0]);
    out.child1Lower = lowerOf(n->bounds[1]);
    out.child1 = right;
    out.child1Upper = upperOf(n->bounds[1]);
    return index;
  };
  result.ref = flatten(root);
  return result;
}

}  // namespace bendray
