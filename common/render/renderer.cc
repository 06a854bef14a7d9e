#include "common/render/renderer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

namespace law::render {
namespace {

using core::Status;

struct Frame {
  // Constant for one frame.
  float org[3];
  float rot[9];  // camera-to-world, row-major
  float u0, du;  // camera-space x of pixel column c: u0 + c * du
  float v0, dv;  // camera-space y of pixel row r: v0 + r * dv
  int width, height;
  float min_depth, max_depth;
  float* depth;
  uint8_t* rgb;
  int32_t* category;
  int32_t* room;

  // Camera-space direction (u, v, -1) of pixel (x, y), rotated into the world.
  void Dir(int x, int y, float* d) const {
    float u = u0 + x * du;
    float v = v0 + y * dv;
    d[0] = rot[0] * u + rot[1] * v - rot[2];
    d[1] = rot[3] * u + rot[4] * v - rot[5];
    d[2] = rot[6] * u + rot[7] * v - rot[8];
  }
};

}  // namespace

struct Renderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  TraceMode native = TraceMode::kPacket8;
  std::vector<uint32_t> color;    // per triangle, 0x00BBGGRR
  std::vector<int32_t> category;  // per triangle
  std::vector<int32_t> room;      // per triangle
  std::vector<float> normal;      // per triangle, unit, 3 floats
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  // Writes one pixel from a hit (t = tfar, z-depth because dir has unit forward).
  inline void Shade(const Frame& f, int x, int y, bool hit, unsigned prim, float t, const float* dir) const {
    const size_t i = static_cast<size_t>(y) * f.width + x;
    if (f.depth) {
      float d = hit ? std::clamp(t, f.min_depth, f.max_depth) : f.max_depth;
      f.depth[i] = (d - f.min_depth) / (f.max_depth - f.min_depth);
    }
    if (f.category) f.category[i] = hit ? category[prim] : -1;
    if (f.room) f.room[i] = hit ? room[prim] : -1;
    if (!f.rgb) return;
    uint8_t* out = f.rgb + i * 3;
    if (!hit) {
      out[0] = out[1] = out[2] = 0;
      return;
    }
    const float* n = &normal[3 * prim];
    float dn = dir[0] * n[0] + dir[1] * n[1] + dir[2] * n[2];
    float cosang = std::fabs(dn) / std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    // Headlight plus a little distance falloff, so walls at different depths differ.
    float shade = (0.35f + 0.65f * cosang) * (1.0f - 0.025f * std::min(t, 10.0f));
    uint32_t c = color[prim];
    out[0] = static_cast<uint8_t>((c & 0xFF) * shade);
    out[1] = static_cast<uint8_t>(((c >> 8) & 0xFF) * shade);
    out[2] = static_cast<uint8_t>(((c >> 16) & 0xFF) * shade);
  }

  void TraceSingle(const Frame& f) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        RTCRayHit rh;
        float d[3];
        f.Dir(x, y, d);
        rh.ray.org_x = f.org[0];
        rh.ray.org_y = f.org[1];
        rh.ray.org_z = f.org[2];
        rh.ray.dir_x = d[0];
        rh.ray.dir_y = d[1];
        rh.ray.dir_z = d[2];
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = INFINITY;
        rh.ray.mask = 0xFFFFFFFF;
        rh.ray.flags = 0;
        rh.ray.time = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        Shade(f, x, y, rh.hit.geomID != RTC_INVALID_GEOMETRY_ID, rh.hit.primID, rh.ray.tfar, d);
      }
  }

  // N-ray packets over TW x TH pixel tiles.
  template <int N, int TW, typename RayHitN, typename IntersectFn>
  void TracePackets(const Frame& f, IntersectFn intersect) const {
    static_assert(TW * (N / TW) == N, "tile must hold N rays");
    constexpr int TH = N / TW;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RayHitN rh;
    alignas(64) int valid[N];
    float dirs[N][3];
    for (int ty = 0; ty < f.height; ty += TH)
      for (int tx = 0; tx < f.width; tx += TW) {
        for (int k = 0; k < N; ++k) {
          int x = tx + k % TW, y = ty + k / TW;
          bool in = x < f.width && y < f.height;
          valid[k] = in ? -1 : 0;
          f.Dir(std::min(x, f.width - 1), std::min(y, f.height - 1), dirs[k]);
          rh.ray.org_x[k] = f.org[0];
          rh.ray.org_y[k] = f.org[1];
          rh.ray.org_z[k] = f.org[2];
          rh.ray.dir_x[k] = dirs[k][0];
          rh.ray.dir_y[k] = dirs[k][1];
          rh.ray.dir_z[k] = dirs[k][2];
          rh.ray.tnear[k] = 0.0f;
          rh.ray.tfar[k] = INFINITY;
          rh.ray.mask[k] = 0xFFFFFFFF;
          rh.ray.flags[k] = 0;
          rh.ray.time[k] = 0;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        }
        intersect(valid, scene, &ctx, &rh);
        for (int k = 0; k < N; ++k) {
          if (!valid[k]) continue;
          Shade(f, tx + k % TW, ty + k / TW, rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID, rh.hit.primID[k],
                rh.ray.tfar[k], dirs[k]);
        }
      }
  }
};

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

core::Result<std::unique_ptr<Renderer>> Renderer::Create(const scene::Mesh& mesh) {
  if (mesh.triangles.empty()) return Status::InvalidArgument("cannot render a scene with no triangles");
  auto impl = std::make_unique<Impl>();
  impl->device = rtcNewDevice("verbose=0");
  if (!impl->device)
    return Status::Internal("rtcNewDevice failed (error {})", static_cast<int>(rtcGetDeviceError(nullptr)));
  impl->scene = rtcNewScene(impl->device);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), mesh.positions.size()));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), mesh.triangles.size()));
  if (!v || !idx) {
    rtcReleaseGeometry(geom);
    return Status::Internal("Embree could not allocate geometry buffers for {} triangles", mesh.triangles.size());
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!mesh.positions[i].allFinite()) {
      rtcReleaseGeometry(geom);
      return Status::InvalidArgument("vertex {} is not finite", i);
    }
    std::memcpy(v + 3 * i, mesh.positions[i].data(), 3 * sizeof(float));
  }
  impl->color.resize(mesh.triangles.size());
  impl->normal.reserve(mesh.triangles.size() * 3);
  impl->category.resize(mesh.triangles.size());
  impl->room.resize(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.triangles[t][k] >= mesh.positions.size()) {
        rtcReleaseGeometry(geom);
        return Status::InvalidArgument("triangle {} names vertex {} of {}", t, mesh.triangles[t][k],
                                       mesh.positions.size());
      }
      idx[3 * t + k] = mesh.triangles[t][k];
    }
    const auto& c = mesh.labels[t].color;
    impl->color[t] = c[0] | (c[1] << 8) | (c[2] << 16);
    const geometry::Vec3 n = mesh.TriangleNormal(t);
    impl->normal.insert(impl->normal.end(), {n.x(), n.y(), n.z()});
    impl->category[t] = mesh.labels[t].category;
    impl->room[t] = mesh.labels[t].room;
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl->scene);
  if (rtcGetDeviceProperty(impl->device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED))
    impl->native = TraceMode::kPacket16;
  else if (rtcGetDeviceProperty(impl->device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED))
    impl->native = TraceMode::kPacket8;
  else
    impl->native = TraceMode::kPacket4;
  if (auto err = rtcGetDeviceError(impl->device); err != RTC_ERROR_NONE)
    return Status::Internal("Embree scene build failed (error {})", static_cast<int>(err));
  return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

size_t Renderer::num_triangles() const { return impl_->color.size(); }
TraceMode Renderer::native_mode() const { return impl_->native; }

core::Status Renderer::Render(const geometry::Pose& agent, const CameraSpec& cam, float* depth, uint8_t* rgb,
                              int32_t* category, TraceMode mode, int32_t* room) const {
  if (!agent.position.allFinite() || !agent.rotation.coeffs().allFinite())
    return Status::InvalidArgument("render: pose is not finite (position {} {} {})", agent.position.x(),
                                   agent.position.y(), agent.position.z());
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 8192 || cam.height > 8192)
    return Status::InvalidArgument("render: resolution {}x{} out of range", cam.width, cam.height);
  if (!(cam.hfov_deg > 0 && cam.hfov_deg < 180))
    return Status::InvalidArgument("render: hfov {} must be in (0, 180)", cam.hfov_deg);
  if (!(cam.max_depth > cam.min_depth))
    return Status::InvalidArgument("render: max_depth {} must exceed min_depth {}", cam.max_depth, cam.min_depth);
  Frame f;
  Eigen::Matrix3f r = agent.rotation.normalized().toRotationMatrix();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f.rot[i * 3 + j] = r(i, j);
  f.org[0] = agent.position.x();
  f.org[1] = agent.position.y() + cam.sensor_height;
  f.org[2] = agent.position.z();
  // Pixel centres: u = (2 (x + 0.5) / W - 1) tan(hfov / 2), v = (1 - 2 (y + 0.5) / H) tan(vfov / 2).
  const float tx = std::tan(geometry::DegToRad(cam.hfov_deg) / 2);
  const float ty = tx * static_cast<float>(cam.height) / static_cast<float>(cam.width);
  f.du = 2.0f * tx / cam.width;
  f.u0 = -tx + 0.5f * f.du;
  f.dv = -2.0f * ty / cam.height;
  f.v0 = ty + 0.5f * f.dv;
  f.width = cam.width;
  f.height = cam.height;
  f.min_depth = cam.min_depth;
  f.max_depth = cam.max_depth;
  f.depth = depth;
  f.rgb = rgb;
  f.category = category;
  f.room = room;
  if (mode == TraceMode::kAuto) mode = impl_->native;
  switch (mode) {
    case TraceMode::kAuto:
      break;
    case TraceMode::kSingle:
      impl_->TraceSingle(f);
      break;
    case TraceMode::kPacket4:
      impl_->TracePackets<4, 2, RTCRayHit4>(
          f, [](const int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit4* r) { rtcIntersect4(v, s, c, r); });
      break;
    case TraceMode::kPacket8:
      impl_->TracePackets<8, 4, RTCRayHit8>(
          f, [](const int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit8* r) { rtcIntersect8(v, s, c, r); });
      break;
    case TraceMode::kPacket16:
      impl_->TracePackets<16, 4, RTCRayHit16>(
          f, [](const int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit16* r) { rtcIntersect16(v, s, c, r); });
      break;
  }
  return Status::Ok();
}

core::Status RenderRgbd(const Renderer& renderer, const geometry::Pose& agent, int depth_size, int rgb_size,
                        float hfov_deg, float* depth, uint8_t* rgb) {
  CameraSpec dcam, rcam;
  dcam.width = dcam.height = depth_size;
  rcam.width = rcam.height = rgb_size;
  dcam.hfov_deg = rcam.hfov_deg = hfov_deg;
  if (depth_size == rgb_size) return renderer.Render(agent, dcam, depth, rgb);
  LAW_RETURN_IF_ERROR(renderer.Render(agent, dcam, depth, nullptr));
  return renderer.Render(agent, rcam, nullptr, rgb);
}

}  // namespace law::render
