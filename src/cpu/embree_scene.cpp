// Scene geometry in Embree 3 (device -> scene -> geometry -> commit -> rtcIntersect1, as
// in Embree's tutorials/minimal) and the exact analytic primitives as user geometry.
//
// Precision: Embree traverses in float. Every query also carries its double ray in an
// extended RTCIntersectContext (Embree's documented way to pass per-ray data to
// callbacks), so analytic primitives intersect in double on the caller's exact ray, and
// a triangle hit is re-solved in double against its (float) vertices. docs/geometry.md.
#include "cpu/embree_scene.h"

#include "core/error.h"
#include "scene/mesh.h"

#include <shared/primitives.h>

#include <fmt/format.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <mutex>

namespace bendray {

enum class AnalyticKind { Sphere, Plane, ThinDisk, SdfDisk };

struct EmbreeScene::TriangleData {
  const float* vertices = nullptr;    // Embree's vertex buffer, xyz per vertex
  const unsigned* indices = nullptr;  // Embree's index buffer, 3 per triangle
  std::vector<vec3> normals;          // per vertex (same space as the vertices), or empty
  bool mirrored = false;              // world mesh with det(transform) < 0: flip the
                                      // winding normal so it stays M^-T n (outward)
};

struct EmbreeScene::InstanceTransform {
  dmat4 worldToObject{1.0};
  dmat3 normalToWorld{1.0};  // inverse transpose of the linear part
};

struct EmbreeScene::AnalyticData {
  AnalyticKind kind = AnalyticKind::Sphere;
  dvec3 center{0.0};         // sphere centre, plane point, disk centre (the mass's position)
  Frame frame;               // plane and disks: e3 is the normal / the mass's axis
  double radius = 1;         // sphere radius; disks: outer radius
  double inner = 0;          // disks: inner radius
  double halfThickness = 0;  // sdf disk
  RTCBounds bounds{};        // float bounds handed to Embree
};

struct EmbreeScene::NearEntry {
  AnalyticKind kind = AnalyticKind::Sphere;
  bool triangles = false;  // mesh: box test only
  Bounds3d box;
  dvec3 center{0.0};         // sphere centre, plane point, disk centre
  dvec3 normal{0.0};         // plane normal, disk axis
  double radius = 0;         // sphere radius
  double halfThickness = 0;  // disks (0 for a thin disk)
};

namespace {

// Per-query data behind Embree's context: the double ray the float RTCRay rounds.
// Embree passes the context pointer unchanged to user-geometry callbacks (Embree 3 API
// manual, "Extending the Ray Structure" / RTCIntersectContext).
struct QueryContext {
  RTCIntersectContext embree;
  dvec3 origin{0.0};
  dvec3 dir{0.0};
  double tMax = 0;    // the segment's exact end
  double bestT = -1;  // t of the last analytic hit written into the ray (double)
};
static_assert(offsetof(QueryContext, embree) == 0);

std::mutex& errorMutex() {
  static std::mutex m;
  return m;
}

const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "error";
}

// Records the first error; EmbreeScene::checkDevice turns it into a RuntimeError (an
// exception must not unwind through Embree's C frames).
void recordDeviceError(void* userPtr, RTCError code, const char* message) {
  auto* first = static_cast<std::string*>(userPtr);
  std::lock_guard lock(errorMutex());
  if (first->empty()) *first = fmt::format("{} ({})", message ? message : "", errorName(code));
}

bool boxesOverlap(const dvec3& lo1, const dvec3& hi1, const dvec3& lo2, const dvec3& hi2) {
  return lo1.x <= hi2.x && lo2.x <= hi1.x && lo1.y <= hi2.y && lo2.y <= hi1.y && lo1.z <= hi2.z &&
         lo2.z <= hi1.z;
}

// Float box enclosing [lower, upper] as seen by Embree's float traversal: rounded outward
// and padded by 1e-6 of the coordinates' magnitude, so a float ray whose origin and
// direction are rounded from the double ray still reaches every callback the double ray
// needs (float rounding moves the ray by ~6e-8 (|origin| + t)).
RTCBounds toEmbreeBounds(const dvec3& lower, const dvec3& upper) {
  const double magnitude =
      std::max({glm::length(lower), glm::length(upper), glm::length(upper - lower)});
  const double pad = 1e-6 * magnitude;
  const auto down = [](double x) {
    float f = static_cast<float>(x);
    return double(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
  };
  const auto up = [](double x) {
    float f = static_cast<float>(x);
    return double(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
  };
  RTCBounds b{};
  b.lower_x = down(lower.x - pad), b.lower_y = down(lower.y - pad), b.lower_z = down(lower.z - pad);
  b.upper_x = up(upper.x + pad), b.upper_y = up(upper.y + pad), b.upper_z = up(upper.z + pad);
  return b;
}

// sphereRoots, planeCrossing and sdfDisk: kernels/shared/primitives.h (the GPU's too).
using shared::planeCrossing;
using shared::sphereRoots;

struct AnalyticHit {
  double t = 0;
  dvec3 normal{0.0};  // unit, world, as stored (not flipped toward the ray)
  double u = 0, v = 0;
};

double azimuthFraction(const Frame& frame, const dvec3& offset) {
  const double phi = std::atan2(glm::dot(frame.e2, offset), glm::dot(frame.e1, offset));
  return phi < 0 ? phi / (2 * kPi) + 1 : phi / (2 * kPi);
}

bool intersectSphere(const EmbreeScene::AnalyticData& s, const dvec3& o, const dvec3& d,
                     double tNear, double tFar, AnalyticHit& hit) {
  double t0, t1;
  if (!sphereRoots(o, d, s.center, s.radius, t0, t1)) return false;
  double t;
  if (t0 > tNear && t0 <= tFar) t = t0;
  else if (t1 > tNear && t1 <= tFar)
    t = t1;  // the origin is inside (or t0 is before tnear): the far side
  else return false;
  hit.t = t;
  hit.normal = glm::normalize(o + t * d - s.center);  // outward
  hit.u = azimuthFraction(s.frame, hit.normal);
  hit.v = std::acos(std::clamp(glm::dot(s.frame.e3, hit.normal), -1.0, 1.0)) / kPi;
  return true;
}

bool intersectPlane(const EmbreeScene::AnalyticData& p, const dvec3& o, const dvec3& d,
                    double tNear, double tFar, AnalyticHit& hit) {
  double t;
  if (!planeCrossing(p.center, p.frame.e3, o, d, tNear, tFar, t)) return false;
  const dvec3 x = o + t * d;
  const double kExtent = shared::kPlaneExtent;
  if (std::abs(x.x) > kExtent || std::abs(x.y) > kExtent || std::abs(x.z) > kExtent) return false;
  hit.t = t;
  hit.normal = p.frame.e3;
  hit.u = glm::dot(p.frame.e1, x - p.center);
  hit.v = glm::dot(p.frame.e2, x - p.center);
  return true;
}

bool intersectThinDisk(const EmbreeScene::AnalyticData& disk, const dvec3& o, const dvec3& d,
                       double tNear, double tFar, AnalyticHit& hit) {
  double t;
  if (!planeCrossing(disk.center, disk.frame.e3, o, d, tNear, tFar, t)) return false;
  dvec3 offset = o + t * d - disk.center;
  offset -= disk.frame.e3 * glm::dot(disk.frame.e3, offset);  // exactly in the plane
  const double rho = glm::length(offset);
  if (rho < disk.inner || rho > disk.radius) return false;
  hit.t = t;
  hit.normal = disk.frame.e3;  // the mass's axis
  hit.u = disk.radius > disk.inner ? (rho - disk.inner) / (disk.radius - disk.inner) : 0;
  hit.v = azimuthFraction(disk.frame, offset);
  return true;
}

// The SDF disk of the seed paper (Marvil 2023, sec. 6; shared/primitives.h sdfDisk) at a
// point in the mass's frame.
struct SdfValue {
  double value;
  dvec3 normal;  // local gradient of the active term (outward unit normal)
};

SdfValue sdfDisk(const EmbreeScene::AnalyticData& disk, const dvec3& local) {
  SdfValue v;
  v.value = shared::sdfDisk(local, disk.radius, disk.inner, disk.halfThickness, v.normal);
  return v;
}

bool intersectSdfDisk(const EmbreeScene::AnalyticData& disk, const dvec3& o, const dvec3& d,
                      double tNear, double tFar, AnalyticHit& hit) {
  // The ray in the mass's frame; the solid lies inside ball and slab, so march only on
  // the part of the ray inside both (found exactly). That keeps the march short: the
  // slab is thin, and what is left to find by tracing is the surface itself.
  const dvec3 localOrigin = disk.frame.toLocal(o - disk.center);
  const dvec3 localDir = disk.frame.toLocal(d);
  double ball0, ball1;
  if (!sphereRoots(localOrigin, localDir, dvec3(0.0), disk.radius, ball0, ball1)) return false;
  double lo = std::max({tNear, ball0}), hi = std::min(tFar, ball1);
  if (localDir.z != 0) {
    double s0 = (-disk.halfThickness - localOrigin.z) / localDir.z;
    double s1 = (disk.halfThickness - localOrigin.z) / localDir.z;
    if (s0 > s1) std::swap(s0, s1);
    lo = std::max(lo, s0), hi = std::min(hi, s1);
  } else if (std::abs(localOrigin.z) > disk.halfThickness) {
    return false;
  }
  if (lo > hi) return false;

  const double tolerance = shared::kSdfTolerance * disk.radius;
  const double speed = glm::length(localDir);  // SDF distance per unit t
  const auto at = [&](double t) { return sdfDisk(disk, localOrigin + t * localDir); };
  double t = lo;
  SdfValue f = at(t);
  int steps = 1;
  if (lo <= tNear && std::abs(f.value) <= tolerance) {
    // The ray starts on the surface: that point is not a hit (t > tnear). Move off it
    // before deciding whether the march goes in or out.
    while (std::abs(f.value) <= tolerance) {
      t += tolerance / speed;
      if (t > hi || ++steps > shared::kSdfMaxSteps) return false;
      f = at(t);
    }
  }
  if (f.value < 0) {
    // Inside (the origin is in the solid): march to the exit; -f is a lower bound of the
    // distance to the boundary, so no step crosses it.
    while (f.value < -tolerance) {
      t += -f.value / speed;
      if (t > hi || ++steps > shared::kSdfMaxSteps) return false;
      f = at(t);
    }
  } else {
    while (f.value > tolerance) {
      t += f.value / speed;
      if (t > hi || ++steps > shared::kSdfMaxSteps) return false;
      f = at(t);
    }
  }
  if (!(t > tNear && t <= tFar)) return false;
  hit.t = t;
  hit.normal = glm::normalize(disk.frame.toWorld(f.normal));
  const dvec3 local = localOrigin + t * localDir;
  const double rho = std::hypot(local.x, local.y);
  hit.u = disk.radius > disk.inner ? (rho - disk.inner) / (disk.radius - disk.inner) : 0;
  hit.v = azimuthFraction(Frame{}, local);
  return true;
}

bool intersectAnalytic(const EmbreeScene::AnalyticData& data, const dvec3& o, const dvec3& d,
                       double tNear, double tFar, AnalyticHit& hit) {
  switch (data.kind) {
    case AnalyticKind::Sphere: return intersectSphere(data, o, d, tNear, tFar, hit);
    case AnalyticKind::Plane: return intersectPlane(data, o, d, tNear, tFar, hit);
    case AnalyticKind::ThinDisk: return intersectThinDisk(data, o, d, tNear, tFar, hit);
    case AnalyticKind::SdfDisk: return intersectSdfDisk(data, o, d, tNear, tFar, hit);
  }
  return false;
}

// The stored (outward / as-given) unit normal of an analytic primitive at a surface point.
dvec3 analyticNormal(const EmbreeScene::AnalyticData& data, const dvec3& point) {
  switch (data.kind) {
    case AnalyticKind::Sphere: return glm::normalize(point - data.center);
    case AnalyticKind::Plane:
    case AnalyticKind::ThinDisk: return data.frame.e3;
    case AnalyticKind::SdfDisk:
      return glm::normalize(
          data.frame.toWorld(sdfDisk(data, data.frame.toLocal(point - data.center)).normal));
  }
  return data.frame.e3;
}

void analyticBounds(const RTCBoundsFunctionArguments* args) {
  const auto* data = static_cast<const EmbreeScene::AnalyticData*>(args->geometryUserPtr);
  *args->bounds_o = data->bounds;
}

// Intersect callback of every analytic primitive. With the QueryContext of trace() (one
// ray, N == 1) it solves on the double ray; for any other caller it falls back to the
// float ray. Either way it honours the ray's [tnear, tfar].
void analyticIntersect(const RTCIntersectFunctionNArguments* args) {
  const auto* data = static_cast<const EmbreeScene::AnalyticData*>(args->geometryUserPtr);
  auto* query = reinterpret_cast<QueryContext*>(args->context);
  const unsigned n = args->N;
  RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    float& rayFar = RTCRayN_tfar(rays, n, i);
    const double tNear = RTCRayN_tnear(rays, n, i);
    dvec3 origin, dir;
    double tFar = rayFar;
    if (n == 1) {
      origin = query->origin, dir = query->dir;
      // The ray's tfar is float: where it still holds our last analytic hit, compare
      // against that hit's double t, and never past the segment's exact end.
      if (query->bestT >= 0 && static_cast<float>(query->bestT) == rayFar) tFar = query->bestT;
      tFar = std::min(tFar, query->tMax);
    } else {
      origin = {RTCRayN_org_x(rays, n, i), RTCRayN_org_y(rays, n, i), RTCRayN_org_z(rays, n, i)};
      dir = {RTCRayN_dir_x(rays, n, i), RTCRayN_dir_y(rays, n, i), RTCRayN_dir_z(rays, n, i)};
    }
    AnalyticHit hit;
    if (!intersectAnalytic(*data, origin, dir, tNear, tFar, hit)) continue;
    rayFar = static_cast<float>(hit.t);
    if (n == 1) query->bestT = hit.t;
    RTCHitN_Ng_x(hits, n, i) = static_cast<float>(hit.normal.x);
    RTCHitN_Ng_y(hits, n, i) = static_cast<float>(hit.normal.y);
    RTCHitN_Ng_z(hits, n, i) = static_cast<float>(hit.normal.z);
    RTCHitN_u(hits, n, i) = static_cast<float>(hit.u);
    RTCHitN_v(hits, n, i) = static_cast<float>(hit.v);
    RTCHitN_primID(hits, n, i) = args->primID;
    RTCHitN_geomID(hits, n, i) = args->geomID;
    RTCHitN_instID(hits, n, i, 0) = args->context->instID[0];
  }
}

// Half-extents of a disk of radius r with unit normal n, thickened by h along n:
// r sqrt(1 - n_i^2) + h |n_i| per axis (the rim's extent plus the slab's).
dvec3 diskHalfExtent(const dvec3& n, double r, double h) {
  dvec3 e;
  for (int i = 0; i < 3; ++i)
    e[i] = r * std::sqrt(std::max(0.0, 1.0 - n[i] * n[i])) + h * std::abs(n[i]);
  return e;
}

// An upper bound of the largest singular value of m: the square root of the largest
// Gershgorin row sum of m^T m (exact for rotations times a uniform scale).
double spectralNormBound(const dmat3& m) {
  const dmat3 gram = glm::transpose(m) * m;
  double bound = 0;
  for (int r = 0; r < 3; ++r)
    bound = std::max(bound, std::abs(gram[0][r]) + std::abs(gram[1][r]) + std::abs(gram[2][r]));
  return std::sqrt(bound);
}

double segmentPointDistance(const dvec3& a, const dvec3& b, const dvec3& p) {
  const dvec3 ab = b - a;
  const double length2 = glm::dot(ab, ab);
  const double s = length2 > 0 ? std::clamp(glm::dot(p - a, ab) / length2, 0.0, 1.0) : 0.0;
  return glm::length(a + s * ab - p);
}

// The segment's distance to a plane is at most `margin` (or it crosses it).
bool nearPlane(const dvec3& a, const dvec3& b, const dvec3& point, const dvec3& normal,
               double margin) {
  const double da = glm::dot(a - point, normal), db = glm::dot(b - point, normal);
  return (da <= margin && db >= -margin) || (db <= margin && da >= -margin);
}

// nearGeometry over instances: the instance boxes are the primitives of one user
// geometry in a scene of their own, and an Embree point query (rtcPointQuery) with the
// sphere around the segment's midpoint of radius |b - a| / 2 + margin (which holds every
// point within `margin` of the segment) visits the candidates; each is then tested
// against the margin-grown segment box and the instance's bounding sphere.
struct InstanceNearQuery {
  dvec3 a, b, lower, upper;
  double margin = 0;
  const std::vector<Bounds3d>* boxes = nullptr;
  const std::vector<dvec4>* spheres = nullptr;
  bool near = false;
};

void instanceBoxBounds(const RTCBoundsFunctionArguments* args) {
  const auto* boxes = static_cast<const std::vector<Bounds3d>*>(args->geometryUserPtr);
  const Bounds3d& box = (*boxes)[args->primID];
  *args->bounds_o = toEmbreeBounds(box.lower, box.upper);
}

bool instanceNearCandidate(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<InstanceNearQuery*>(args->userPtr);
  if (q->near) return false;
  const Bounds3d& box = (*q->boxes)[args->primID];
  if (!boxesOverlap(q->lower, q->upper, box.lower, box.upper)) return false;
  const dvec4& sphere = (*q->spheres)[args->primID];
  if (segmentPointDistance(q->a, q->b, dvec3(sphere)) > sphere.w + q->margin) return false;
  q->near = true;
  args->query->radius = 0;  // nothing more is needed: shrink the search to a point
  return true;
}

}  // namespace

void EmbreeScene::buildInstanceBounds() {
  if (instanceBoxes_.empty()) return;
  for (const Bounds3d& box : instanceBoxes_) instanceBounds_.extend(box);
  instanceBoundsScene_ = rtcNewScene(device_);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geometry, static_cast<unsigned>(instanceBoxes_.size()));
  rtcSetGeometryUserData(geometry, &instanceBoxes_);
  rtcSetGeometryBoundsFunction(geometry, instanceBoxBounds, nullptr);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(instanceBoundsScene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(instanceBoundsScene_);
  checkDevice("building the instance bounds");
}

void EmbreeScene::enableFlushToZero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

EmbreeScene::EmbreeScene(const Scene& scene) : deviceError_(std::make_unique<std::string>()) {
  enableFlushToZero();  // the building thread traces nothing, but Embree builds on it too
  try {
    device_ = rtcNewDevice(nullptr);
    if (!device_)
      throw RuntimeError(fmt::format("Embree: cannot create a device ({})",
                                     errorName(rtcGetDeviceError(nullptr))));
    rtcSetDeviceErrorFunction(device_, recordDeviceError, deviceError_.get());
    scene_ = rtcNewScene(device_);
    // Robust: watertight triangle tests, so a chord through a shared edge cannot slip
    // through the mesh. High quality: the reference renderer traces far more than it builds.
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    checkDevice("creating the scene");

    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      const ObjectSpec& spec = scene.objects[i];
      const int object = static_cast<int>(i);
      switch (spec.type) {
        case ObjectKind::Mesh: addMesh(object, spec); break;
        case ObjectKind::Instances: addInstances(object, spec); break;
        case ObjectKind::Sphere:
        case ObjectKind::Disk:
        case ObjectKind::Plane: addAnalytic(object, spec, scene); break;
      }
    }
    rtcCommitScene(scene_);
    checkDevice("building the scene");
    buildInstanceBounds();
  } catch (...) {
    if (instanceBoundsScene_) rtcReleaseScene(instanceBoundsScene_);
    for (RTCScene child : childScenes_) rtcReleaseScene(child);
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    throw;
  }
}

EmbreeScene::~EmbreeScene() {
  if (instanceBoundsScene_) rtcReleaseScene(instanceBoundsScene_);
  rtcReleaseScene(scene_);
  for (RTCScene child : childScenes_) rtcReleaseScene(child);
  rtcReleaseDevice(device_);
}

void EmbreeScene::checkDevice(const char* what) const {
  std::string message;
  {
    std::lock_guard lock(errorMutex());
    message = *deviceError_;
  }
  if (message.empty()) {
    const RTCError code = rtcGetDeviceError(device_);
    if (code != RTC_ERROR_NONE) message = errorName(code);
  }
  if (!message.empty()) throw RuntimeError(fmt::format("Embree: {} failed: {}", what, message));
}

namespace {

// A triangle geometry holding `mesh` with every vertex mapped by `toSpace` (identity for
// the object space of instances); returns the geometry and fills `data`.
RTCGeometry newTriangleGeometry(RTCDevice device, const TriangleMesh& mesh, const dmat4& toSpace,
                                EmbreeScene::TriangleData& data, Bounds3d& box) {
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.positions.size()));
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  if (!vertices || !indices) return geometry;  // the error callback has the reason
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const dvec3 p = dvec3(toSpace * dvec4(dvec3(mesh.positions[v]), 1.0));
    for (int c = 0; c < 3; ++c) vertices[3 * v + c] = static_cast<float>(p[c]);
    box.extend(dvec3(vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]));
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) indices[3 * t + c] = mesh.triangles[t][c];
  const dmat3 linear(toSpace);
  const dmat3 normalMatrix = glm::transpose(glm::inverse(linear));
  data.vertices = vertices;
  data.indices = indices;
  data.mirrored = glm::determinant(linear) < 0;
  if (mesh.normals.size() == mesh.positions.size()) {
    data.normals.resize(mesh.normals.size());
    for (std::size_t v = 0; v < mesh.normals.size(); ++v) {
      const dvec3 n = normalMatrix * dvec3(mesh.normals[v]);
      const double length = glm::length(n);
      data.normals[v] = length > 0 ? vec3(n / length) : vec3(0.0f);  // zero: use Ng there
    }
  }
  rtcCommitGeometry(geometry);
  return geometry;
}

}  // namespace

void EmbreeScene::addMesh(int object, const ObjectSpec& spec) {
  // Scenes are validated by the loader (docs/scenes.md); what follows relies on it.
  BENDRAY_CHECK(std::isfinite(glm::determinant(spec.transform)) &&
                    glm::determinant(dmat3(spec.transform)) != 0,
                "a mesh transform the loader would refuse");
  const TriangleMesh mesh = loadObjectMesh(spec);
  auto data = std::make_unique<TriangleData>();
  Bounds3d box;
  RTCGeometry geometry = newTriangleGeometry(device_, mesh, spec.transform, *data, box);
  const unsigned geomID = rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  checkDevice("adding a mesh");
  if (geometries_.size() <= geomID) geometries_.resize(geomID + 1);
  geometries_[geomID] = GeometryRef{object, data.get(), nullptr, -1};
  triangleData_.push_back(std::move(data));
  triangleCount_ += mesh.triangles.size();
  NearEntry entry;
  entry.triangles = true;
  entry.box = box;
  nearEntries_.push_back(entry);
  bounds_.extend(box);
}

void EmbreeScene::addInstances(int object, const ObjectSpec& spec) {
  if (spec.instances.empty()) return;
  for (const dmat4& m : spec.instances)
    BENDRAY_CHECK(std::isfinite(glm::determinant(m)) && glm::determinant(dmat3(m)) != 0,
                  "an instance matrix the loader would refuse");

  // The mesh once, in object space, in its own scene.
  const TriangleMesh mesh = loadObjectMesh(spec);
  RTCScene child = rtcNewScene(device_);
  childScenes_.push_back(child);
  rtcSetSceneFlags(child, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(child, RTC_BUILD_QUALITY_HIGH);
  auto data = std::make_unique<TriangleData>();
  Bounds3d objectBox;
  RTCGeometry geometry = newTriangleGeometry(device_, mesh, dmat4(1.0), *data, objectBox);
  // The mesh's bounding sphere about its box centre: rotated instances have loose boxes,
  // and nearGeometry tests both.
  const dvec3 objectCenter = 0.5 * (objectBox.lower + objectBox.upper);
  double objectRadius = 0;
  for (const vec3& p : mesh.positions)
    objectRadius = std::max(objectRadius, glm::length(dvec3(p) - objectCenter));
  rtcAttachGeometry(child, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(child);
  checkDevice("building an instanced mesh");

  Bounds3d objectBounds;
  for (const dmat4& m : spec.instances) {
    RTCGeometry instance = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(instance, child);
    rtcSetGeometryTimeStepCount(instance, 1);
    std::array<float, 12> columns{};  // 3x4 column-major: the linear part, then translation
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) columns[3 * c + r] = static_cast<float>(m[c][r]);
    rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, columns.data());
    rtcCommitGeometry(instance);
    const unsigned geomID = rtcAttachGeometry(scene_, instance);
    rtcReleaseGeometry(instance);
    if (geometries_.size() <= geomID) geometries_.resize(geomID + 1);
    geometries_[geomID] =
        GeometryRef{object, data.get(), nullptr, static_cast<int>(instanceTransforms_.size())};
    instanceTransforms_.push_back({glm::inverse(m), glm::transpose(glm::inverse(dmat3(m)))});
    Bounds3d box = transformBounds(m, objectBox);
    const dvec3 center = dvec3(m * dvec4(objectCenter, 1.0));
    const double radius =
        objectRadius * spectralNormBound(dmat3(m)) * (1 + 1e-6);  // float vertices
    box.lower = glm::max(box.lower, center - radius);
    box.upper = glm::min(box.upper, center + radius);
    instanceBoxes_.push_back(box);
    instanceSpheres_.emplace_back(center, radius);
    objectBounds.extend(box);
  }
  checkDevice("adding instances");
  triangleData_.push_back(std::move(data));
  triangleCount_ += mesh.triangles.size() * spec.instances.size();
  bounds_.extend(objectBounds);  // nearGeometry: buildInstanceBounds
}

void EmbreeScene::addAnalytic(int object, const ObjectSpec& spec, const Scene& scene) {
  auto data = std::make_unique<AnalyticData>();
  NearEntry entry;
  Bounds3d box;
  switch (spec.type) {
    case ObjectKind::Sphere: {
      BENDRAY_CHECK(spec.radius > 0, "a sphere radius the loader would refuse");
      data->kind = AnalyticKind::Sphere;
      data->center = spec.center;
      data->radius = spec.radius;
      box = {spec.center - spec.radius, spec.center + spec.radius};
      break;
    }
    case ObjectKind::Plane: {
      const double length = glm::length(spec.normal);
      BENDRAY_CHECK(length > 0, "a plane normal the loader would refuse");
      data->kind = AnalyticKind::Plane;
      data->center = spec.point;
      data->frame = Frame::fromAxis(spec.normal / length);
      // The plane within the cube |x_i| <= kPlaneExtent: thin along an axis it is
      // perpendicular to, the cube's full width along the others.
      const dvec3 n = data->frame.e3;
      box = {dvec3(-shared::kPlaneExtent), dvec3(shared::kPlaneExtent)};
      for (int i = 0; i < 3; ++i)
        if (std::abs(n[i]) == 1.0) box.lower[i] = box.upper[i] = spec.point[i];
      break;
    }
    case ObjectKind::Disk: {
      BENDRAY_CHECK(
          spec.around >= 0 && spec.around < static_cast<int>(scene.spacetime.masses.size()),
          "a disk around a mass the scene lacks (the loader refuses it)");
      BENDRAY_CHECK(spec.outer > spec.inner && spec.inner >= 0,
                    "disk radii the loader would refuse");
      const MassSpec& mass = scene.spacetime.masses[spec.around];
      data->kind = spec.shape == DiskShape::Sdf ? AnalyticKind::SdfDisk : AnalyticKind::ThinDisk;
      data->center = mass.position;
      data->frame = Frame::fromAxis(mass.axis);
      data->radius = spec.outer;
      data->inner = spec.inner;
      if (spec.shape == DiskShape::Sdf) {
        BENDRAY_CHECK(spec.thickness > 0, "an sdf disk thickness the loader would refuse");
        data->halfThickness = 0.5 * spec.thickness;
      }
      const dvec3 extent = diskHalfExtent(data->frame.e3, data->radius, data->halfThickness);
      box = {mass.position - extent, mass.position + extent};
      break;
    }
    case ObjectKind::Mesh:
    case ObjectKind::Instances: return;
  }
  data->bounds = toEmbreeBounds(box.lower, box.upper);

  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geometry, 1);
  rtcSetGeometryUserData(geometry, data.get());
  rtcSetGeometryBoundsFunction(geometry, analyticBounds, nullptr);
  rtcSetGeometryIntersectFunction(geometry, analyticIntersect);
  rtcCommitGeometry(geometry);
  const unsigned geomID = rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  checkDevice("adding an analytic primitive");
  if (geometries_.size() <= geomID) geometries_.resize(geomID + 1);
  geometries_[geomID] = GeometryRef{object, nullptr, data.get(), -1};

  entry.kind = data->kind;
  entry.box = box;
  entry.center = data->center;
  entry.normal = data->frame.e3;
  entry.radius = data->radius;
  entry.halfThickness = data->halfThickness;
  nearEntries_.push_back(entry);
  if (data->kind != AnalyticKind::Plane) bounds_.extend(box);
  analyticData_.push_back(std::move(data));
}

bool EmbreeScene::intersectSegment(const dvec3& a, const dvec3& b, SegmentHit& hit) const {
  const double length = glm::length(b - a);
  if (!(length > 0) || !std::isfinite(length)) return false;
  return trace(a, (b - a) / length, length, hit);
}

bool EmbreeScene::intersectRay(const dvec3& origin, const dvec3& dir, double tMax,
                               SegmentHit& hit) const {
  if (!(tMax > 0)) return false;
  return trace(origin, dir, tMax, hit);
}

bool EmbreeScene::trace(const dvec3& origin, const dvec3& dir, double tMax, SegmentHit& hit) const {
  QueryContext query;
  rtcInitIntersectContext(&query.embree);
  query.embree.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  query.origin = origin;
  query.dir = dir;
  query.tMax = tMax;

  RTCRayHit rayHit{};
  rayHit.ray.org_x = static_cast<float>(origin.x);
  rayHit.ray.org_y = static_cast<float>(origin.y);
  rayHit.ray.org_z = static_cast<float>(origin.z);
  rayHit.ray.dir_x = static_cast<float>(dir.x);
  rayHit.ray.dir_y = static_cast<float>(dir.y);
  rayHit.ray.dir_z = static_cast<float>(dir.z);
  rayHit.ray.tnear = 0.0f;
  rayHit.ray.tfar =
      std::isfinite(tMax) ? static_cast<float>(tMax) : std::numeric_limits<float>::infinity();
  rayHit.ray.mask = ~0u;
  rayHit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayHit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &query.embree, &rayHit);
  if (rayHit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;

  const unsigned top =
      rayHit.hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rayHit.hit.instID[0] : rayHit.hit.geomID;
  const GeometryRef& ref = geometries_[top];
  hit.object = ref.object;
  hit.primitive = static_cast<int>(rayHit.hit.primID);

  if (ref.analytic) {
    // The callback solved on the double ray; the normal again in double at the point.
    hit.t = query.bestT;
    hit.point = origin + hit.t * dir;
    hit.normal = analyticNormal(*ref.analytic, hit.point);
    return true;
  }

  // Triangle: re-solve t in double against the triangle's plane (Embree's t carries the
  // float rounding of the whole ray); barycentrics from Embree pick the shading normal.
  const TriangleData& mesh = *ref.triangles;
  const unsigned* tri = mesh.indices + 3 * rayHit.hit.primID;
  const auto vertex = [&](unsigned v) {
    return dvec3(mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]);
  };
  const dvec3 v0 = vertex(tri[0]), v1 = vertex(tri[1]), v2 = vertex(tri[2]);
  dvec3 localOrigin = origin, localDir = dir;
  if (ref.instance >= 0) {
    const dmat4& toObject = instanceTransforms_[ref.instance].worldToObject;
    localOrigin = dvec3(toObject * dvec4(origin, 1.0));
    localDir = dmat3(toObject) * dir;  // not renormalized: t stays the world distance
  }
  const dvec3 winding = glm::cross(v1 - v0, v2 - v0);
  double t = rayHit.ray.tfar;
  const double denominator = glm::dot(winding, localDir);
  if (denominator != 0) {
    const double exact = glm::dot(winding, v0 - localOrigin) / denominator;
    if (exact > 0 && exact <= tMax) t = exact;
  }
  hit.t = t;
  hit.point = origin + t * dir;

  const double u = rayHit.hit.u, v = rayHit.hit.v;
  dvec3 normal = mesh.mirrored ? -winding : winding;
  if (!mesh.normals.empty()) {
    const dvec3 shading = (1 - u - v) * dvec3(mesh.normals[tri[0]]) +
                          u * dvec3(mesh.normals[tri[1]]) + v * dvec3(mesh.normals[tri[2]]);
    if (glm::dot(shading, shading) > 1e-12) normal = shading;
  }
  if (ref.instance >= 0) normal = instanceTransforms_[ref.instance].normalToWorld * normal;
  hit.normal = glm::normalize(normal);
  return true;
}

bool EmbreeScene::nearGeometry(const dvec3& a, const dvec3& b, double margin) const {
  const dvec3 lo = glm::min(a, b) - margin, hi = glm::max(a, b) + margin;
  for (const NearEntry& e : nearEntries_) {
    if (e.triangles) {
      if (boxesOverlap(lo, hi, e.box.lower, e.box.upper)) return true;
      continue;
    }
    switch (e.kind) {
      case AnalyticKind::Plane:
        if (nearPlane(a, b, e.center, e.normal, margin)) return true;
        break;
      case AnalyticKind::Sphere:
        if (boxesOverlap(lo, hi, e.box.lower, e.box.upper) &&
            segmentPointDistance(a, b, e.center) <= e.radius + margin)
          return true;
        break;
      case AnalyticKind::ThinDisk:
      case AnalyticKind::SdfDisk:
        if (boxesOverlap(lo, hi, e.box.lower, e.box.upper) &&
            nearPlane(a, b, e.center, e.normal, margin + e.halfThickness))
          return true;
        break;
    }
  }
  if (!instanceBoundsScene_ || !boxesOverlap(lo, hi, instanceBounds_.lower, instanceBounds_.upper))
    return false;
  InstanceNearQuery query;
  query.a = a, query.b = b, query.lower = lo, query.upper = hi, query.margin = margin;
  query.boxes = &instanceBoxes_;
  query.spheres = &instanceSpheres_;
  const dvec3 middle = 0.5 * (a + b);
  RTCPointQuery point{};
  point.x = static_cast<float>(middle.x), point.y = static_cast<float>(middle.y),
  point.z = static_cast<float>(middle.z);
  // Float rounding of the centre is covered by the 1e-6 relative padding.
  point.radius = static_cast<float>((0.5 * glm::length(b - a) + margin) * (1 + 1e-6) +
                                    1e-6 * glm::length(middle));
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(instanceBoundsScene_, &point, &context, instanceNearCandidate, &query);
  return query.near;
}

}  // namespace bendray
