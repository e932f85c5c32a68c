#include "sim/ray_caster.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>
#include <string>

#include "sim/movers.hpp"

namespace rmgs::sim {

using Eigen::Vector3f;

struct RayCaster::Impl {
  const Scene& scene;
  const MovingWorld* movers = nullptr;  // null or empty: a static world
  RTCDevice device = nullptr;
  RTCScene rtc = nullptr;
  std::vector<Vector3f> normals;  // unit geometric normal per triangle (CCW)
  bool has_uvs = false;

  Impl(const Scene& s, const MovingWorld* m) : scene(s), movers(m && !m->empty() ? m : nullptr) {}
  ~Impl() {
    if (rtc) rtcReleaseScene(rtc);
    if (device) rtcReleaseDevice(device);
  }

  void fill(const RTCRay& ray, const RTCHit& h, Hit& out) const {
    out = Hit{};
    if (h.geomID == RTC_INVALID_GEOMETRY_ID) return;
    out.valid = true;
    out.distance = ray.tfar;
    const Vector3f o(ray.org_x, ray.org_y, ray.org_z), d(ray.dir_x, ray.dir_y, ray.dir_z);
    out.point = o + ray.tfar * d;
    out.triangle = h.primID;
    out.material = scene.triangle_material[h.primID];
    out.u = h.u;
    out.v = h.v;
    const Vector3f& n = normals[h.primID];
    out.normal = n.dot(d) > 0 ? Vector3f(-n) : n;
  }

  void cast_serial(const Ray* rays, std::size_t n, Hit* out, bool coherent) const;
};

namespace {

void check(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) {
    throw std::runtime_error(std::string("Embree error ") + std::to_string(static_cast<int>(e)) +
                             " in " + what);
  }
}

void to_rtc(const Ray& r, RTCRay& ray) {
  ray.org_x = r.origin.x();
  ray.org_y = r.origin.y();
  ray.org_z = r.origin.z();
  ray.tnear = 0.0f;
  ray.dir_x = r.direction.x();
  ray.dir_y = r.direction.y();
  ray.dir_z = r.direction.z();
  ray.time = 0.0f;
  ray.tfar = r.max_range;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
}

}  // namespace

RayCaster::RayCaster(const Scene& scene, const MovingWorld* movers)
    : impl_(std::make_unique<Impl>(scene, movers)) {
  const std::size_t nv = scene.vertices.size(), nt = scene.triangles.size();
  if (scene.triangle_material.size() != nt) {
    throw std::invalid_argument("Scene: triangle_material must have one entry per triangle");
  }
  for (std::size_t i = 0; i < nt; ++i) {
    const Eigen::Vector3i& t = scene.triangles[i];
    if (t.minCoeff() < 0 || static_cast<std::size_t>(t.maxCoeff()) >= nv) {
      throw std::invalid_argument("Scene: triangle " + std::to_string(i) +
                                  " has a bad vertex index");
    }
    if (scene.triangle_material[i] >= scene.materials.size()) {
      throw std::invalid_argument("Scene: triangle " + std::to_string(i) + " has a bad material");
    }
  }
  impl_->has_uvs = scene.uvs.size() == nv;
  impl_->normals.resize(nt);
  for (std::size_t i = 0; i < nt; ++i) {
    const Eigen::Vector3i& t = scene.triangles[i];
    const Vector3f& a = scene.vertices[t[0]];
    const Vector3f n = (scene.vertices[t[1]] - a).cross(scene.vertices[t[2]] - a);
    impl_->normals[i] = n.norm() > 0 ? Vector3f(n.normalized()) : Vector3f::UnitZ();
  }

  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw std::runtime_error("rtcNewDevice failed");
  impl_->rtc = rtcNewScene(impl_->device);
  // Robust mode keeps watertight edges (thin poles, shared box edges) at a small cost.
  rtcSetSceneFlags(impl_->rtc, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->rtc, RTC_BUILD_QUALITY_HIGH);
  if (nt > 0) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree-owned buffers: they carry the padding Embree's SIMD loads need.
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    check(impl_->device, "rtcSetNewGeometryBuffer");
    for (std::size_t i = 0; i < nv; ++i) {
      for (int k = 0; k < 3; ++k)
        vb[3 * i + k] = scene.vertices[i][k];
    }
    for (std::size_t i = 0; i < nt; ++i) {
      for (int k = 0; k < 3; ++k)
        ib[3 * i + k] = static_cast<unsigned>(scene.triangles[i][k]);
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl_->rtc, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl_->rtc);
  check(impl_->device, "rtcCommitScene");
}

RayCaster::~RayCaster() = default;

const Scene& RayCaster::scene() const {
  return impl_->scene;
}

Hit RayCaster::cast(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  to_rtc(ray, rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->rtc, &ctx, &rh);
  Hit out;
  impl_->fill(rh.ray, rh.hit, out);
  if (impl_->movers) impl_->movers->intersect(&ray, 1, &out);
  return out;
}

bool RayCaster::occluded(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  to_rtc(ray, r);
  rtcOccluded1(impl_->rtc, &ctx, &r);
  if (r.tfar < 0.0f) return true;  // Embree sets tfar = -inf on an occlusion
  return impl_->movers && impl_->movers->occludes(ray);
}

namespace {

// Packs up to 16 rays (m of them active) into an SoA packet; lanes past m and rays with a
// negative max_range are masked off.
void load16(const Ray* rays, std::size_t m, RTCRay16& p, int* valid) {
  for (std::size_t k = 0; k < 16; ++k) {
    const Ray& r = rays[std::min(k, m - 1)];
    valid[k] = (k < m && r.max_range >= 0.0f) ? -1 : 0;
    p.org_x[k] = r.origin.x();
    p.org_y[k] = r.origin.y();
    p.org_z[k] = r.origin.z();
    p.dir_x[k] = r.direction.x();
    p.dir_y[k] = r.direction.y();
    p.dir_z[k] = r.direction.z();
    p.tnear[k] = 0.0f;
    p.tfar[k] = r.max_range;
    p.time[k] = 0.0f;
    p.mask[k] = 0xFFFFFFFFu;
    p.id[k] = static_cast<unsigned>(k);
    p.flags[k] = 0;
  }
}

}  // namespace

void RayCaster::Impl::cast_serial(const Ray* rays, std::size_t n, Hit* out, bool coherent) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  for (std::size_t base = 0; base < n; base += 16) {
    const std::size_t m = std::min<std::size_t>(16, n - base);
    load16(rays + base, m, rh.ray, valid);
    for (std::size_t k = 0; k < 16; ++k)
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect16(valid, rtc, &ctx, &rh);
    for (std::size_t k = 0; k < m; ++k) {
      RTCRay ray;
      to_rtc(rays[base + k], ray);
      ray.tfar = rh.ray.tfar[k];
      RTCHit h;
      h.geomID = rh.hit.geomID[k];
      h.primID = rh.hit.primID[k];
      h.u = rh.hit.u[k];
      h.v = rh.hit.v[k];
      fill(ray, h, out[base + k]);
    }
    if (movers) movers->intersect(rays + base, m, out + base);
  }
}

void RayCaster::occluded(const Ray* rays, std::size_t n, std::uint8_t* out) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  alignas(64) RTCRay16 p;
  alignas(64) int valid[16];
  for (std::size_t base = 0; base < n; base += 16) {
    const std::size_t m = std::min<std::size_t>(16, n - base);
    load16(rays + base, m, p, valid);
    rtcOccluded16(valid, impl_->rtc, &ctx, &p);
    for (std::size_t k = 0; k < m; ++k)
      out[base + k] = valid[k] && p.tfar[k] < 0.0f ? 1 : 0;
    if (impl_->movers) impl_->movers->occludes(rays + base, m, out + base);
  }
}

void RayCaster::cast(const Ray* rays, std::size_t n, Hit* out) const {
  cast(rays, n, out, false);
}

void RayCaster::cast(const Ray* rays, std::size_t n, Hit* out, bool coherent) const {
  constexpr std::size_t kParallelMin = 4096, kGrain = 1024;
  if (n < kParallelMin) {
    impl_->cast_serial(rays, n, out, coherent);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (n + kGrain - 1) / kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t b = r.begin(); b < r.end(); ++b) {
                        const std::size_t lo = b * kGrain, hi = std::min(n, lo + kGrain);
                        impl_->cast_serial(rays + lo, hi - lo, out + lo, coherent);
                      }
                    });
}

SurfaceSample RayCaster::surface(const Hit& hit, float footprint) const {
  const Scene& s = impl_->scene;
  if (hit.valid && hit.mover >= 0 && impl_->movers) return impl_->movers->surface(hit);
  if (!hit.valid || hit.triangle >= s.triangles.size()) return {};
  Eigen::Vector2f uv(hit.point.x(), hit.point.y());
  if (impl_->has_uvs) {
    const Eigen::Vector3i& t = s.triangles[hit.triangle];
    uv = (1.0f - hit.u - hit.v) * s.uvs[t[0]] + hit.u * s.uvs[t[1]] + hit.v * s.uvs[t[2]];
  }
  return sample_surface(s.materials[hit.material], uv, hit.normal, footprint);
}

Eigen::Vector3f RayCaster::albedo(const Hit& hit) const {
  return surface(hit).albedo;
}

float RayCaster::reflectivity(const Hit& hit) const {
  return surface(hit).reflectivity;
}

}  // namespace rmgs::sim
