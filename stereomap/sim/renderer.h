#pragma once
// Ray casting of a rectified pinhole stereo pair with exact ground truth (docs/simulator.md).
// Each pixel is the box-filtered mean of n×n rays; textures are area-filtered to each ray's
// footprint; radiance = albedo · irradiance / π (Lambertian); the sensor turns radiance into
// electrons over the exposure, adds shot and read noise, applies gain and quantises to 8 bits.
// Ground truth (disparity fx·B/Z and depth Z of the left view) comes from one extra ray through
// each pixel's centre.

#include <cstdint>
#include <memory>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/image.h"
#include "stereomap/core/status.h"
#include "stereomap/sim/scene.h"
#include "stereomap/sim/world.h"

namespace stereomap::sim {

/// How rays find their first hit. All paths give identical bytes where they apply.
enum class RenderPath {
  kAuto,        ///< kColumns for a level camera, kPerSample when tilted
  kColumns,     ///< level camera only: the rays of one image column share their 2D ray, so the
                ///< floor plan is intersected once per column and each ray only walks that list
  kPerSample,   ///< any tilt: each ray tests the prisms of its angular bin, nearest first
  kBruteForce,  ///< the reference: each ray tests every prism (tests only: slow)
};

/// Whether the right view's ground-truth disparity is computed too (for occlusion masks).
enum class RightTruth { kOff, kOn };

struct RenderOptions {
  RenderPath path = RenderPath::kAuto;
  RightTruth right_truth = RightTruth::kOff;
};

/// Checks `options` against `camera` (kColumns needs tilt 0).
Status validate(const RenderOptions& options, const CameraRig& camera);

/// What the left camera's centre ray through a pixel hit, for the visibility map.
struct PixelHit {
  float x_mm = 0.0f;
  float y_mm = 0.0f;
  HitKind kind = HitKind::kNone;
  bool in_map = false;  ///< the hit prism is an obstacle on the floor plan (not a lintel)
};

/// One rendered frame. Buffers are sized on first use and reused.
struct StereoRender {
  Image<std::uint8_t> left, right;      ///< 8-bit images as the camera delivers them
  Image<float> left_radiance, right_radiance;  ///< cd/m² per pixel before the sensor
  Image<float> disparity;               ///< left view, px (fx·B/Z); 0 = nothing hit
  Image<float> depth_mm;                ///< left view Z along the optical axis; 0 = nothing hit
  Image<float> right_disparity;         ///< right view, px, when RightTruth::kOn
  std::vector<PixelHit> left_hits;      ///< left view centre-ray hits, row-major
  Pose2D left_camera;                   ///< the left camera's planar pose in the world
  double exposure_ms = 0.0;             ///< what auto exposure chose (or the manual setting)
  double gain = 0.0;
};

class Renderer {
 public:
  /// A renderer for `camera` in `world`; owns its scratch buffers.
  static Expected<Renderer> create(std::shared_ptr<const World> world, const CameraRig& camera,
                                   const RenderOptions& options = {});
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  ~Renderer();

  /// Renders the pair seen from `robot_pose`; noise is drawn from (seed, frame).
  void render(const Pose2D& robot_pose, std::uint64_t seed, std::int64_t frame,
              StereoRender& out);

  [[nodiscard]] const World& world() const { return *world_; }
  [[nodiscard]] const CameraRig& camera() const { return camera_; }
  [[nodiscard]] StereoRig rig() const { return camera_.rig(); }
  /// The path used when rendering (kAuto resolved).
  [[nodiscard]] RenderPath path() const { return path_; }

 private:
  Renderer();
  struct Scratch;  // the views and the per-frame buffers of the trace (renderer.cpp)

  std::shared_ptr<const World> world_;
  CameraRig camera_;
  RenderOptions options_;
  RenderPath path_ = RenderPath::kColumns;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace stereomap::sim
