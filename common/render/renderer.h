// Embree 3 RGB-D pinhole camera. Depth is z-depth (along the optical axis) in
// metres clipped to [min_depth, max_depth] and normalised to [0, 1], as VLN-CE's
// depth sensor; RGB is the triangle's colour with simple headlight shading.
// Depth and RGB come from the same rays. Primary rays are traced in coherent
// packets (16 rays over 4x4 pixel tiles where the CPU has AVX-512, else 8 over 4x2) into caller-owned buffers:
// nothing is allocated per frame.
//
// Thread safety: a Renderer is immutable after Create; Render may be called from
// many threads at once.
#pragma once

#include <cstdint>
#include <memory>

#include "common/agent/agent.h"
#include "common/core/status.h"
#include "common/geometry/geometry.h"
#include "common/scene/mesh.h"

namespace law::render {

struct CameraSpec {
  int width = 128;
  int height = 128;
  float hfov_deg = agent::kHfovDeg;
  float sensor_height = agent::kSensorHeight;  // above the agent's base
  float min_depth = 0.0f;
  float max_depth = 10.0f;
};

enum class TraceMode {
  kAuto = -1,  // the widest packet Embree runs natively on this CPU (16 with AVX-512, else 8)
  kPacket4,    // rtcIntersect4 over 2x2 tiles
  kPacket8,    // rtcIntersect8 over 4x2 tiles
  kPacket16,   // rtcIntersect16 over 4x4 tiles
  kSingle,     // one rtcIntersect1 per ray: the baseline every mode must beat
};

class Renderer {
 public:
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  static core::Result<std::unique_ptr<Renderer>> Create(const scene::Mesh& mesh);

  // Renders the view of an agent standing at `agent` (camera sensor_height above
  // it). `depth` holds width*height floats, `rgb` width*height*3 bytes, row-major
  // from the top-left; either may be null. `category`, if not null, receives the
  // category id of each pixel's triangle (-1 for a miss or an unlabelled mesh),
  // `room` the triangle's room id (-1 likewise).
  core::Status Render(const geometry::Pose& agent, const CameraSpec& cam, float* depth, uint8_t* rgb,
                      int32_t* category = nullptr, TraceMode mode = TraceMode::kAuto, int32_t* room = nullptr) const;
  // What kAuto resolves to on this machine.
  TraceMode native_mode() const;

  size_t num_triangles() const;

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Square depth (depth_size^2) and RGB (rgb_size^2 * 3) views of one pose, as a
// policy consumes them: one pass when the sizes match, two otherwise.
core::Status RenderRgbd(const Renderer& renderer, const geometry::Pose& agent, int depth_size, int rgb_size,
                        float hfov_deg, float* depth, uint8_t* rgb);

}  // namespace law::render
