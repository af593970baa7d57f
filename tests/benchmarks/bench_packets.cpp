// Embree packet and stream queries against one rtcIntersect1 per chord (issue 3: "try
// rtcIntersect4/8/16 and rtcIntersect1M on coherent ray groups; keep what is faster").
//
// The chords are the ones the CPU tracer really queries: every primary ray of the frame
// (full resolution, in 8x8 pixel blocks) is traced with the renderer's own options through
// a recording SegmentIntersector, which stores every segment query and straight finish and
// the accepted-step index it belongs to (the tracer calls nearGeometry(a, b, 0) once per
// accepted step). One pass intersects all of them, one thread, block after block, so the
// pass touches as much of the BVH as a frame does (a small sample of chords would stay in
// cache between passes and look several times cheaper than in a render). By
//
//   Production    EmbreeScene::intersectSegment / intersectRay, ray by ray (what runs today)
//   Single        rtcIntersect1 per chord, ray by ray           } on a copy of the scene
//   SingleGrouped rtcIntersect1 per chord, in 4x4-packet order  } built here (below)
//   Packet/W      rtcIntersect4/8/16 on W chords, lanes without one masked off (valid = 0)
//   Stream        rtcIntersect1M on the chords of one group
//
// Groups (second argument): 0 "lockstep", the chords of a 2x2, 4x2 or 4x4 pixel sub-block
// (streams: the 8x8 block) with the same accepted-step index (and order within the step),
// what a tracer stepping neighbouring rays together would batch; 1 "compact", the same
// pixels, by the chord's ordinal along its ray (denser, less coherent); 2 "along the ray",
// W consecutive chords of one ray (streams: 16), what a tracer integrating W steps ahead
// before querying would batch; its hit refinements stay single queries (each depends on
// the one before).
//
// The copy of the scene: the renderer's user-geometry callbacks read the double ray from
// a single-ray context and cannot serve packets, so the scene is rebuilt with the same
// flags (robust, high quality), the meshes as world-space triangles and thin disks as
// user geometry whose callback handles N lanes (in double, from the float ray). Hits are
// checked against the production path before timing (counter: mismatches).
//
// Run from the source root (or set BENDRAY_SOURCE_DIR); docs/benchmarks.md has the command.
#include "cpu/cpu_renderer.h"
#include "cpu/embree_scene.h"
#include "loader/scene_loader.h"
#include "scene/mesh.h"

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

using namespace bendray;

namespace {

struct Chord {
  dvec3 origin{0.0};
  dvec3 dir{0.0};  // unit
  double tMax = 0;
  bool segment = true;  // intersectSegment (else intersectRay)
  int step = 0;         // accepted steps before the query
  int sub = 0;          // order among the ray's queries at that step
  bool hit = false;     // the production answer
};

// Forwards to the renderer's intersector and records every query.
class Recorder final : public SegmentIntersector {
 public:
  explicit Recorder(const SegmentIntersector& inner) : inner_(inner) {}
  void start(std::vector<Chord>* out) { out_ = out, step_ = 0, sub_ = 0; }
  bool intersectSegment(const dvec3& a, const dvec3& b, SegmentHit& hit) const override {
    const bool r = inner_.intersectSegment(a, b, hit);
    const double length = glm::length(b - a);
    if (length > 0) out_->push_back({a, (b - a) / length, length, true, step_, sub_++, r});
    return r;
  }
  bool intersectRay(const dvec3& origin, const dvec3& dir, double tMax,
                    SegmentHit& hit) const override {
    const bool r = inner_.intersectRay(origin, dir, tMax, hit);
    out_->push_back({origin, dir, tMax, false, step_, sub_++, r});
    return r;
  }
  bool nearGeometry(const dvec3& a, const dvec3& b, double margin) const override {
    if (margin == 0.0)
      ++step_, sub_ = 0;  // the per-step chord test (sagitta tests have margin > 0)
    return inner_.nearGeometry(a, b, margin);
  }

 private:
  const SegmentIntersector& inner_;
  std::vector<Chord>* out_ = nullptr;
  mutable int step_ = 0, sub_ = 0;
};

// Thin disk (annulus around `center`, normal `axis`) as user geometry for any N.
struct LocalDisk {
  dvec3 center{0.0}, axis{0, 1, 0};
  double inner = 0, outer = 1;
  RTCBounds bounds{};
};

void diskBounds(const RTCBoundsFunctionArguments* args) {
  *args->bounds_o = static_cast<const LocalDisk*>(args->geometryUserPtr)->bounds;
}

void diskIntersect(const RTCIntersectFunctionNArguments* args) {
  const auto* disk = static_cast<const LocalDisk*>(args->geometryUserPtr);
  const unsigned n = args->N;
  RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const dvec3 o(RTCRayN_org_x(rays, n, i), RTCRayN_org_y(rays, n, i), RTCRayN_org_z(rays, n, i));
    const dvec3 d(RTCRayN_dir_x(rays, n, i), RTCRayN_dir_y(rays, n, i), RTCRayN_dir_z(rays, n, i));
    float& tfar = RTCRayN_tfar(rays, n, i);
    const double denominator = glm::dot(disk->axis, d);
    if (denominator == 0) continue;
    const double t = glm::dot(disk->axis, disk->center - o) / denominator;
    if (!(t > RTCRayN_tnear(rays, n, i) && t <= tfar)) continue;
    dvec3 offset = o + t * d - disk->center;
    offset -= disk->axis * glm::dot(disk->axis, offset);
    const double rho = glm::length(offset);
    if (rho < disk->inner || rho > disk->outer) continue;
    tfar = static_cast<float>(t);
    RTCHitN_Ng_x(hits, n, i) = static_cast<float>(disk->axis.x);
    RTCHitN_Ng_y(hits, n, i) = static_cast<float>(disk->axis.y);
    RTCHitN_Ng_z(hits, n, i) = static_cast<float>(disk->axis.z);
    RTCHitN_u(hits, n, i) = 0.0f;
    RTCHitN_v(hits, n, i) = 0.0f;
    RTCHitN_primID(hits, n, i) = args->primID;
    RTCHitN_geomID(hits, n, i) = args->geomID;
    RTCHitN_instID(hits, n, i, 0) = args->context->instID[0];
  }
}

RTCBounds paddedBounds(const dvec3& lo, const dvec3& hi) {
  const double pad = 1e-5 * std::max({glm::length(lo), glm::length(hi), 1.0});
  RTCBounds b{};
  b.lower_x = static_cast<float>(lo.x - pad), b.lower_y = static_cast<float>(lo.y - pad);
  b.lower_z = static_cast<float>(lo.z - pad);
  b.upper_x = static_cast<float>(hi.x + pad), b.upper_y = static_cast<float>(hi.y + pad);
  b.upper_z = static_cast<float>(hi.z + pad);
  return b;
}

constexpr int kBlock = 8;  // pixel block of one stream

struct Fixture {
  std::string error;
  std::unique_ptr<CpuRenderer> renderer;
  std::vector<std::vector<Chord>> rays;  // per primary ray of the sampled blocks
  std::vector<int> blockOf;              // block index of each ray
  std::vector<int> laneOf;               // position in its block, row-major 0..63
  int blocks = 0;
  std::size_t queries = 0, refinements = 0, straight = 0;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::unique_ptr<LocalDisk>> disks;
  bool native4 = false, native8 = false, native16 = false, streams = false;

  ~Fixture() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

void buildLocalScene(Fixture& fx, const Scene& scene) {
  fx.device = rtcNewDevice(nullptr);
  fx.native4 = rtcGetDeviceProperty(fx.device, RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED) != 0;
  fx.native8 = rtcGetDeviceProperty(fx.device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) != 0;
  fx.native16 = rtcGetDeviceProperty(fx.device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
  fx.streams = rtcGetDeviceProperty(fx.device, RTC_DEVICE_PROPERTY_RAY_STREAM_SUPPORTED) != 0;
  fx.scene = rtcNewScene(fx.device);
  rtcSetSceneFlags(fx.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(fx.scene, RTC_BUILD_QUALITY_HIGH);
  for (const ObjectSpec& spec : scene.objects) {
    if (spec.type == ObjectKind::Mesh) {
      const TriangleMesh mesh = loadObjectMesh(spec);
      RTCGeometry g = rtcNewGeometry(fx.device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            mesh.positions.size()));
      auto* t = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(unsigned), mesh.triangles.size()));
      for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        const dvec3 p = dvec3(spec.transform * dvec4(dvec3(mesh.positions[i]), 1.0));
        for (int c = 0; c < 3; ++c) v[3 * i + c] = static_cast<float>(p[c]);
      }
      for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
        for (int c = 0; c < 3; ++c) t[3 * i + c] = mesh.triangles[i][c];
      rtcCommitGeometry(g);
      rtcAttachGeometry(fx.scene, g);
      rtcReleaseGeometry(g);
    } else if (spec.type == ObjectKind::Disk && spec.shape == DiskShape::Thin) {
      const MassSpec& m = scene.spacetime.masses.at(static_cast<std::size_t>(spec.around));
      auto disk = std::make_unique<LocalDisk>();
      disk->center = m.position;
      disk->axis = glm::normalize(m.axis);
      disk->inner = spec.inner;
      disk->outer = spec.outer;
      disk->bounds = paddedBounds(m.position - spec.outer, m.position + spec.outer);
      RTCGeometry g = rtcNewGeometry(fx.device, RTC_GEOMETRY_TYPE_USER);
      rtcSetGeometryUserPrimitiveCount(g, 1);
      rtcSetGeometryUserData(g, disk.get());
      rtcSetGeometryBoundsFunction(g, diskBounds, nullptr);
      rtcSetGeometryIntersectFunction(g, diskIntersect);
      rtcCommitGeometry(g);
      rtcAttachGeometry(fx.scene, g);
      rtcReleaseGeometry(g);
      fx.disks.push_back(std::move(disk));
    } else {
      fx.error = "the packet benchmark rebuilds meshes and thin disks only";
      return;
    }
  }
  rtcCommitScene(fx.scene);
  if (rtcGetDeviceError(fx.device) != RTC_ERROR_NONE)
    fx.error = "Embree failed to build the benchmark scene";
}

Fixture& fixture(int which) {
  static std::map<int, std::unique_ptr<Fixture>> cache;
  auto& slot = cache[which];
  if (slot) return *slot;
  slot = std::make_unique<Fixture>();
  Fixture& fx = *slot;
  const char* root = std::getenv("BENDRAY_SOURCE_DIR");
  const std::filesystem::path file = std::filesystem::path(root ? root : ".") / "scenes" / "bench" /
                                     (which == 0 ? "dragon_gpu.toml" : "kerr_disk.toml");
  try {
    const Scene scene = loadScene(file);
    fx.renderer = std::make_unique<CpuRenderer>(scene);
    EmbreeScene::enableFlushToZero();
    Recorder recorder(*fx.renderer->traceOptions().intersector);
    TraceOptions opt = fx.renderer->traceOptions();
    opt.intersector = &recorder;
    const int w = fx.renderer->scene().render.width, h = fx.renderer->scene().render.height;
    const int bw = w / kBlock, bh = h / kBlock;  // whole blocks only
    fx.blocks = bw * bh;
    fx.rays.resize(static_cast<std::size_t>(fx.blocks * kBlock * kBlock));
    tbb::parallel_for(0, fx.blocks, [&](int b) {
      EmbreeScene::enableFlushToZero();
      Recorder recorder(*fx.renderer->traceOptions().intersector);
      TraceOptions opt = fx.renderer->traceOptions();
      opt.intersector = &recorder;
      const int bx = (b % bw) * kBlock, by = (b / bw) * kBlock;
      for (int lane = 0; lane < kBlock * kBlock; ++lane) {
        recorder.start(&fx.rays[static_cast<std::size_t>(b * kBlock * kBlock + lane)]);
        traceGeodesic(fx.renderer->spacetime(),
                      fx.renderer->camera().ray(bx + lane % kBlock + 0.5, by + lane / kBlock + 0.5),
                      opt);
      }
    });
    for (int b = 0; b < fx.blocks; ++b)
      for (int lane = 0; lane < kBlock * kBlock; ++lane) {
        fx.blockOf.push_back(b);
        fx.laneOf.push_back(lane);
      }
    for (const auto& ray : fx.rays)
      for (const Chord& c : ray) {
        ++fx.queries;
        if (c.sub > 0) ++fx.refinements;
        if (!c.segment) ++fx.straight;
      }
    buildLocalScene(fx, fx.renderer->scene());
  } catch (const std::exception& e) {
    fx.error = e.what();
  }
  return fx;
}

// A group of chords handled by one packet or stream call: (ray, chord) pairs, or ray -1
// for a masked-off lane.
struct Lane {
  int ray = -1, chord = -1;
};
using Group = std::vector<Lane>;

// Groups of `width` lanes, by `mode` (0 lockstep, 1 compact, 2 along the ray; see the
// top of the file). Width 4, 8, 16: packets of 2x2, 4x2, 4x4 pixels; 64: the 8x8 block.
std::vector<Group> makeGroups(const Fixture& fx, int width, int mode) {
  std::vector<Group> groups;
  if (mode == 2) {
    for (std::size_t r = 0; r < fx.rays.size(); ++r) {
      const std::vector<Chord>& chords = fx.rays[r];
      Group g;
      const auto flush = [&] {
        if (g.empty()) return;
        g.resize(static_cast<std::size_t>(width));
        groups.push_back(std::move(g));
        g.clear();
      };
      for (std::size_t c = 0; c < chords.size(); ++c) {
        if (chords[c].sub > 0) {  // a refinement: alone
          flush();
          g.push_back({static_cast<int>(r), static_cast<int>(c)});
          flush();
          continue;
        }
        g.push_back({static_cast<int>(r), static_cast<int>(c)});
        if (static_cast<int>(g.size()) == width) flush();
      }
      flush();
    }
    return groups;
  }
  const bool lockstep = mode == 0;
  const int cols = width == 4 ? 2 : width == 64 ? 8 : 4;
  const int rows = width / cols;
  const int perBlock = (kBlock / cols) * (kBlock / rows);
  // Per block, sub-block: rays by lane; then every key present, in order.
  std::vector<std::vector<int>> members(static_cast<std::size_t>(fx.blocks * perBlock));
  for (std::size_t r = 0; r < fx.rays.size(); ++r) {
    const int lane = fx.laneOf[r], x = lane % kBlock, y = lane / kBlock;
    const int sub = (y / rows) * (kBlock / cols) + x / cols;
    members[static_cast<std::size_t>(fx.blockOf[r] * perBlock + sub)].push_back(
        static_cast<int>(r));
  }
  for (const std::vector<int>& m : members) {
    std::map<std::pair<int, int>, Group> byKey;
    for (std::size_t k = 0; k < m.size(); ++k) {
      const std::vector<Chord>& chords = fx.rays[static_cast<std::size_t>(m[k])];
      for (std::size_t c = 0; c < chords.size(); ++c) {
        const std::pair<int, int> key =
            lockstep ? std::pair{chords[c].step, chords[c].sub} : std::pair{static_cast<int>(c), 0};
        Group& g = byKey[key];
        if (g.empty()) g.resize(static_cast<std::size_t>(width));
        g[k] = {m[k], static_cast<int>(c)};
      }
    }
    for (auto& [key, g] : byKey) groups.push_back(std::move(g));
  }
  return groups;
}

// Groups laid out for the timed loops: the valid lanes' chords copied contiguously in group
// order (so every variant reads memory as sequentially as the ray-by-ray loop does), a lane
// mask and the first chord of each group, and where each chord came from (for checking).
struct Batches {
  int width = 0;
  std::vector<Chord> chords;
  std::vector<std::uint64_t> mask;
  std::vector<std::uint32_t> first;
  std::vector<Lane> from;
};

Batches layout(const Fixture& fx, int width, int mode) {
  Batches b;
  b.width = width;
  for (const Group& g : makeGroups(fx, width, mode)) {
    std::uint64_t m = 0;
    b.first.push_back(static_cast<std::uint32_t>(b.chords.size()));
    for (std::size_t i = 0; i < g.size(); ++i)
      if (g[i].ray >= 0) {
        m |= std::uint64_t{1} << i;
        b.chords.push_back(
            fx.rays[static_cast<std::size_t>(g[i].ray)][static_cast<std::size_t>(g[i].chord)]);
        b.from.push_back(g[i]);
      }
    b.mask.push_back(m);
  }
  return b;
}

// Every chord in ray order, contiguous.
Batches rayOrder(const Fixture& fx) {
  Batches b;
  b.width = 1;
  for (std::size_t r = 0; r < fx.rays.size(); ++r)
    for (std::size_t c = 0; c < fx.rays[r].size(); ++c) {
      b.chords.push_back(fx.rays[r][c]);
      b.from.push_back({static_cast<int>(r), static_cast<int>(c)});
    }
  return b;
}

const char* kModeNames[] = {"lockstep", "compact", "along the ray"};

float farOf(const Chord& c) {
  return std::isfinite(c.tMax) ? static_cast<float>(c.tMax)
                               : std::numeric_limits<float>::infinity();
}

void toRay(const Chord& c, RTCRayHit& rh) {
  rh.ray.org_x = static_cast<float>(c.origin.x);
  rh.ray.org_y = static_cast<float>(c.origin.y);
  rh.ray.org_z = static_cast<float>(c.origin.z);
  rh.ray.dir_x = static_cast<float>(c.dir.x);
  rh.ray.dir_y = static_cast<float>(c.dir.y);
  rh.ray.dir_z = static_cast<float>(c.dir.z);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = farOf(c);
  rh.ray.mask = ~0u;
  rh.ray.time = 0.0f;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

bool single(RTCScene scene, const Chord& c) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;  // as EmbreeScene::trace
  RTCRayHit rh;
  toRay(c, rh);
  rtcIntersect1(scene, &ctx, &rh);
  return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

// One packet call of width W on group g; with `hits`, each valid lane's answer in order.
template <int W>
void packet(RTCScene scene, const Batches& b, std::size_t g, std::vector<char>* hits) {
  using RH =
      std::conditional_t<W == 4, RTCRayHit4, std::conditional_t<W == 8, RTCRayHit8, RTCRayHit16>>;
  alignas(64) int valid[W];
  alignas(64) RH p;
  const std::uint64_t m = b.mask[g];
  const Chord* c = b.chords.data() + b.first[g];
  for (int i = 0; i < W; ++i) {
    valid[i] = (m >> i) & 1 ? -1 : 0;
    p.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    if (!valid[i]) continue;
    p.ray.org_x[i] = static_cast<float>(c->origin.x);
    p.ray.org_y[i] = static_cast<float>(c->origin.y);
    p.ray.org_z[i] = static_cast<float>(c->origin.z);
    p.ray.dir_x[i] = static_cast<float>(c->dir.x);
    p.ray.dir_y[i] = static_cast<float>(c->dir.y);
    p.ray.dir_z[i] = static_cast<float>(c->dir.z);
    p.ray.tnear[i] = 0.0f;
    p.ray.tfar[i] = farOf(*c);
    p.ray.mask[i] = ~0u;
    p.ray.time[i] = 0.0f;
    p.ray.flags[i] = 0;
    p.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    ++c;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  if constexpr (W == 4) rtcIntersect4(valid, scene, &ctx, &p);
  else if constexpr (W == 8) rtcIntersect8(valid, scene, &ctx, &p);
  else rtcIntersect16(valid, scene, &ctx, &p);
  if (hits)
    for (int i = 0; i < W; ++i)
      if (valid[i]) hits->push_back(p.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID);
  benchmark::DoNotOptimize(p.hit.geomID[0]);
}

void stream(RTCScene scene, const Batches& b, std::size_t g, bool coherent,
            std::vector<RTCRayHit>& buffer, std::vector<char>* hits) {
  const std::size_t begin = b.first[g],
                    end = g + 1 < b.first.size() ? b.first[g + 1] : b.chords.size();
  buffer.resize(end - begin);
  for (std::size_t k = begin; k < end; ++k) toRay(b.chords[k], buffer[k - begin]);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags =
      coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  rtcIntersect1M(scene, &ctx, buffer.data(), static_cast<unsigned>(buffer.size()),
                 sizeof(RTCRayHit));
  if (hits)
    for (const RTCRayHit& rh : buffer) hits->push_back(rh.hit.geomID != RTC_INVALID_GEOMETRY_ID);
  benchmark::DoNotOptimize(buffer.data());
}

// Chords whose hit flag (in the order of b.chords) differs from the production answer.
long mismatches(const Fixture& fx, const Batches& b, const std::vector<char>& hits) {
  long bad = hits.size() == b.from.size() ? 0 : static_cast<long>(b.from.size());
  for (std::size_t k = 0; k < std::min(hits.size(), b.from.size()); ++k) {
    const Lane& l = b.from[k];
    bad += (hits[k] != 0) !=
           fx.rays[static_cast<std::size_t>(l.ray)][static_cast<std::size_t>(l.chord)].hit;
  }
  return bad;
}

const char* kSceneNames[] = {"dragon_gpu", "kerr_disk"};

bool ready(benchmark::State& state, const Fixture& fx) {
  if (!fx.error.empty()) {
    state.SkipWithError(fx.error.c_str());
    return false;
  }
  EmbreeScene::enableFlushToZero();
  return true;
}

void finish(benchmark::State& state, const Fixture& fx, const std::string& label, long bad) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(fx.queries));
  state.counters["mismatches"] = static_cast<double>(bad);
  state.counters["chords"] = static_cast<double>(fx.queries);
  state.counters["refinements"] = static_cast<double>(fx.refinements);
  state.counters["straight"] = static_cast<double>(fx.straight);
  state.SetLabel(std::string(kSceneNames[state.range(0)]) + "/" + label);
}

void BM_Chords_Production(benchmark::State& state) {
  Fixture& fx = fixture(static_cast<int>(state.range(0)));
  if (!ready(state, fx)) return;
  const auto& isect = *fx.renderer->traceOptions().intersector;
  const Batches b = rayOrder(fx);
  for (auto _ : state)
    for (const Chord& c : b.chords) {
      SegmentHit hit;
      benchmark::DoNotOptimize(
          c.segment ? isect.intersectSegment(c.origin, c.origin + c.tMax * c.dir, hit)
                    : isect.intersectRay(c.origin, c.dir, c.tMax, hit));
    }
  finish(state, fx, "EmbreeScene ray by ray", 0);
}

void BM_Chords_Single(benchmark::State& state) {
  Fixture& fx = fixture(static_cast<int>(state.range(0)));
  if (!ready(state, fx)) return;
  const Batches b = rayOrder(fx);
  std::vector<char> hits;
  for (const Chord& c : b.chords) hits.push_back(single(fx.scene, c));
  for (auto _ : state)
    for (const Chord& c : b.chords) benchmark::DoNotOptimize(single(fx.scene, c));
  finish(state, fx, "rtcIntersect1 ray by ray", mismatches(fx, b, hits));
}

void BM_Chords_SingleGrouped(benchmark::State& state) {
  Fixture& fx = fixture(static_cast<int>(state.range(0)));
  if (!ready(state, fx)) return;
  const int mode = static_cast<int>(state.range(1));
  const Batches b = layout(fx, 16, mode);
  for (auto _ : state)
    for (const Chord& c : b.chords) benchmark::DoNotOptimize(single(fx.scene, c));
  finish(state, fx,
         std::string("rtcIntersect1 in the order of 16-lane packets, ") + kModeNames[mode], 0);
}

template <int W>
void BM_Chords_Packet(benchmark::State& state) {
  Fixture& fx = fixture(static_cast<int>(state.range(0)));
  if (!ready(state, fx)) return;
  const int mode = static_cast<int>(state.range(1));
  const Batches b = layout(fx, W, mode);
  std::vector<char> hits;
  for (std::size_t g = 0; g < b.mask.size(); ++g) packet<W>(fx.scene, b, g, &hits);
  for (auto _ : state)
    for (std::size_t g = 0; g < b.mask.size(); ++g) packet<W>(fx.scene, b, g, nullptr);
  const bool native = W == 4 ? fx.native4 : W == 8 ? fx.native8 : fx.native16;
  state.counters["occupancy"] =
      static_cast<double>(fx.queries) / static_cast<double>(b.mask.size() * W);
  finish(state, fx,
         "rtcIntersect" + std::to_string(W) + (native ? " (native) " : " (emulated) ") +
             kModeNames[mode],
         mismatches(fx, b, hits));
}

void BM_Chords_Stream(benchmark::State& state) {
  Fixture& fx = fixture(static_cast<int>(state.range(0)));
  if (!ready(state, fx)) return;
  const int mode = static_cast<int>(state.range(1));
  const bool coherent = state.range(2) == 1;
  const Batches b = layout(fx, mode == 2 ? 16 : 64, mode);
  std::vector<RTCRayHit> buffer;
  buffer.reserve(64);
  std::vector<char> hits;
  for (std::size_t g = 0; g < b.mask.size(); ++g) stream(fx.scene, b, g, coherent, buffer, &hits);
  for (auto _ : state)
    for (std::size_t g = 0; g < b.mask.size(); ++g)
      stream(fx.scene, b, g, coherent, buffer, nullptr);
  state.counters["per_call"] = static_cast<double>(fx.queries) / static_cast<double>(b.mask.size());
  finish(state, fx,
         std::string("rtcIntersect1M ") + kModeNames[mode] +
             (coherent ? ", coherent" : ", incoherent") +
             (fx.streams ? "" : " (no stream support)"),
         mismatches(fx, b, hits));
}

BENCHMARK(BM_Chords_Production)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Chords_Single)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Chords_SingleGrouped)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Chords_Packet, 4)
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Chords_Packet, 8)
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Chords_Packet, 16)
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Chords_Stream)
    ->ArgsProduct({{0, 1}, {0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
