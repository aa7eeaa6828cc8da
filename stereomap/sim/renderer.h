#pragma once
// Ray casting of a rectified pinhole stereo pair with exact ground truth (docs/simulator.md).
// Each pixel is the box-filtered mean of n×n rays; textures are area-filtered to each ray's
// footprint; radiance = albedo · irradiance / π (Lambertian); the sensor turns radiance into
// electrons over the exposure, adds shot and read noise, applies gain and quantises to 8 bits.
// Ground truth (disparity fx·B/Z and depth Z of the left view) comes from one extra ray through
// each pixel's centre.

#include <climits>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/image.h"
#include "stereomap/core/status.h"
#include "stereomap/sim/rng.h"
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
  /// kColumns shades runs of wall and floor rays four at a time where the CPU has AVX2; the
  /// bytes are the same either way (false: the scalar code only, for tests and comparisons).
  bool vectorise = true;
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

  /// Renders the pair seen from `robot_pose`; noise is drawn from (seed, frame).
  void render(const Pose2D& robot_pose, std::uint64_t seed, std::int64_t frame,
              StereoRender& out);

  [[nodiscard]] const World& world() const { return *world_; }
  [[nodiscard]] const CameraRig& camera() const { return camera_; }
  [[nodiscard]] StereoRig rig() const { return camera_.rig(); }
  /// The path used when rendering (kAuto resolved).
  [[nodiscard]] RenderPath path() const { return path_; }

  // One camera's geometry for one frame, plus the angular bins of prisms it can see.
  struct View {
    Point2 o;       // optical centre on the floor plan
    double h = 0;   // its height
    Point2 F, R;    // forward and right unit vectors on the floor plan
    double cphi = 1, sphi = 0;
    double tan_lo = 0, inv_bin = 1;
    int nbins = 1;
    std::vector<int> bin_start;      // nbins + 1
    std::vector<int> bin_items;      // prism indices, nearest-first within a bin
    std::vector<double> fwd_min;     // per prism: a lower bound on its forward distance
    std::vector<int> counts;         // scratch
  };
  // One ray: P(t) = (o + t·d, h + t·dz), with t the depth Z (make_ray in renderer.cpp).
  struct SampleRay {
    Ray2 r;
    double fwd = 1;
    double dz = 0;
    double inv_dz = 0;
  };
  // The nearest hit so far; floor and ceiling lose ties to prisms (a wall's foot wins).
  struct Best {
    double t = std::numeric_limits<double>::infinity();
    HitKind kind = HitKind::kNone;
    int prism = INT_MAX;
    int edge = 0;
  };
  struct ColumnHit {
    FootprintCrossing c;
    int prism;
  };
  // A column's crossing as the vectorised walk reads it: entry and exit, the prism's bottom and
  // top relative to the camera (a level ray misses it unless zb <= 0 <= zt), its index, and its
  // place in the column's list.
  struct WalkCrossing {
    double t_in, t_out, zb, zt, prism, index;
  };
  // One column's crossings for the vectorised walk: all of them, those a rising ray can enter
  // (top not below the camera) and those a falling one can (bottom not above it).
  struct WalkLists {
    const WalkCrossing* all;
    std::size_t n_all;
    const WalkCrossing* up;
    std::size_t n_up;
    const WalkCrossing* down;
    std::size_t n_down;
  };
  // Everything about a ray's hit on a vertical face that does not depend on its height.
  struct SideInfo {
    struct Band {
      double z0, z1;  // a baseboard or decal covering this u, later ones win
      int material;
    };
    static constexpr int kMaxBands = 6;
    const Surface* surface = nullptr;
    double u = 0;     // texture u, mm
    double du = 0;    // footprint along u of one sub-sample, mm
    double dz_a = 0;  // footprint along z: dz_a + |dz|·dz_b, mm
    double dz_b = 0;
    LightMap::UColumn light;
    LightMap::VCache light_rows;  // the light rows last used down this column
    std::size_t light_column = 0;  // kColumns: into Renderer::light_columns_
    // kColumns, vectorised: the texture column last interpolated along u for this face, into
    // Renderer::tex_columns_, with its material and level and that level's v scale and mask.
    std::size_t profile = 0;
    int profile_material = -1, profile_level = -1;
    double profile_scale_v = 1;
    std::int64_t profile_mask = 0;
    int nbands = 0;
    Band bands[kMaxBands];
    bool overflow = false;  // more bands than fit: look the material up per ray
    int wall = -1;
    bool ready = false;
    int cached_material = -1;  // the texture column below is for this material
    Texture::UColumn tex_column;
  };

 private:
  Renderer() = default;
  void setup_view(View& v, Point2 origin) const;
  // kShade: n×n rays per pixel into `radiance`; kTruth: one ray per pixel centre into
  // `disparity`, `depth` and `hits` (each may be null).
  enum class TraceMode { kShade, kTruth };
  void trace(const View& v, const std::vector<double>& xs, const std::vector<double>& ys,
             TraceMode mode, Image<float>* radiance, Image<float>* disparity,
             Image<float>* depth, std::vector<PixelHit>* hits);
  void apply_sensor(const Image<float>& radiance, double exposure_ms, double gain,
                    std::uint64_t seed, RngStream stream, std::int64_t frame,
                    Image<std::uint8_t>& out) const;

  std::shared_ptr<const World> world_;
  CameraRig camera_;
  RenderOptions options_;
  RenderPath path_ = RenderPath::kColumns;
  bool simd_ = false;  // RenderOptions::vectorise, and the CPU has AVX2
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  std::vector<double> sub_x_, sub_y_;     // xn, yn of the sub-pixel rays
  std::vector<double> centre_x_, centre_y_;
  std::vector<int> pixel_of_sub_x_, pixel_of_sub_y_, identity_x_, identity_y_;
  NormalTable normal_;
  View left_, right_;
  std::vector<ColumnHit> column_hits_;
  std::vector<int> column_start_;
  std::vector<SideInfo> memos_;
  std::vector<Ray2> column_rays_;
  std::vector<SampleRay> row_rays_;
  std::vector<Best> row_best_;
  std::vector<double> row_dz_, row_t_, row_inv_dz_;  // kColumns: per row, contiguous: slope,
                                                     // floor or ceiling t, 1 / slope
  std::vector<float> sub_;  // kColumns: each ray's weighted radiance, column-major
  std::vector<WalkCrossing> walk_crossings_;  // kColumns: per column, all, rising, falling
  std::vector<std::size_t> walk_start_;        // kColumns: 3 per column + 1, into the above
  std::vector<double> row_kind_;  // kColumns: each row's floor or ceiling kind, as a double
  std::vector<double> run_t_;     // kColumns: one column's walk: each row's t and hit key
  std::vector<int> run_keys_;
  std::vector<double> row_ax_, row_ay_, row_dtdy_, row_bx_, row_by_;  // kColumns: PlaneRows
  std::vector<float> light_columns_;  // kColumns: one column's light-map columns, per memo
  std::vector<float> tex_columns_;    // kColumns: one column's texture columns, per memo
};

}  // namespace stereomap::sim
