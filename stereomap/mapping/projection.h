#pragma once
// From planes in the image to segments on the floor of the world (thesis §3.6.6–3.6.7).
// Each plane's left and right image edges are back-projected at the plane's range into the
// camera's floor frame, then the camera mount (yaw, offset on the robot) and the robot's odometry
// pose carry them into the world: rotate, then translate, twice. The lateral scale is the pinhole
// model X = (u − cx)·Z / fx, or the thesis's own equations 3.1–3.6 (`LateralScaling::kThesis`).

#include <span>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/plane.h"
#include "stereomap/core/status.h"
#include "stereomap/mapping/distance.h"

namespace stereomap::mapping {

/// How image columns become lateral offsets at a plane's range.
enum class LateralScaling {
  /// X = (u − cx)·Z / fx from the calibration: exact for a rectified pinhole camera.
  kPinhole,
  /// Thesis eq. 3.1–3.6: HFOV = 2·atan(half_sensor/f), mm per pixel = (2·Z·tan(HFOV/2) − B) / W,
  /// X = (u − (W − 1)/2)·mm_per_pixel. It subtracts the baseline from the field width, so
  /// segments come out narrower by B·(columns / W) than the pinhole model (test in
  /// projection_test.cpp, figures in docs/accuracy.md).
  kThesis,
};

struct ProjectionOptions {
  LateralScaling scaling = LateralScaling::kPinhole;
  /// kThesis: half the sensor width in mm (eq. 3.1's 3.84 for the Videre head's 1/2" sensor);
  /// range (0, 100].
  double thesis_half_sensor_mm = 3.84;
  /// kThesis: lens focal length in mm (6 on the thesis's head); range (0, 1000].
  double thesis_focal_length_mm = 6.0;
  /// Planes nearer than this (range along the optical axis) are dropped; mm, [0, max_range_mm).
  double min_range_mm = 0.0;
  /// Planes further than this are dropped; mm, (0, 1e6]. The thesis trusted its table to 11 ft.
  double max_range_mm = 10000.0;
  /// Planes shorter than this at their range, (rows) · Z / fy, are dropped: too small for
  /// their range to be an obstacle worth drawing (specks of mismatches far away look as tall
  /// in pixels as a real box near by). mm, [0, 10000]; 0 = off.
  double min_plane_height_mm = 0.0;
  /// Image columns that no plane covers carve free space up to this distance from the camera
  /// (rays with no hit at the end), so a doorway with nothing behind it still opens while an
  /// undetected low-texture wall further away is left alone; mm, [0, max_range_mm]; 0 = off.
  double free_range_mm = 1000.0;
  /// Spacing of those free rays' end points at `free_range_mm`; mm, (0, 1000]. Half a cell
  /// leaves no cell between neighbouring rays uncarved.
  double free_ray_spacing_mm = 50.0;
};

/// Messages name the field: `projection.max_range_mm = 0: must be in (0, 1e6]`.
[[nodiscard]] Status validate(const ProjectionOptions& options);

/// A plane as a segment on the world's floor, mm.
struct WorldSegment {
  Point2 a_mm;             ///< the plane's left image edge
  Point2 b_mm;             ///< the plane's right image edge
  double range_mm = 0.0;   ///< the distance model's range for the plane's disparity_px
  int plane_index = 0;     ///< index of the plane in the frame's input
};

/// Why planes were not projected in one frame.
struct ProjectionStats {
  int planes = 0;          ///< planes given
  int projected = 0;       ///< segments produced
  int no_range = 0;        ///< the distance model has no range for the plane's disparity
  int out_of_range = 0;    ///< range outside [min_range_mm, max_range_mm]
  int too_small = 0;       ///< shorter than min_plane_height_mm at their range
  int invalid = 0;         ///< columns outside the image or min > max
};

/// One frame's projection: the camera's place and what it saw, in world millimetres.
struct ProjectedFrame {
  Pose2D camera;                     ///< camera on the floor: position and viewing direction
  std::vector<WorldSegment> segments;
  std::vector<Point2> free_ends;     ///< ends of free rays through columns with no plane
  ProjectionStats stats;
};

/// Projects planes with a fixed rig, mount and options; owns a scratch buffer, so one instance
/// per thread.
class Projector {
 public:
  /// Checks the options, the rig (fx, fy > 0, image size, baseline > 0 for kThesis) and the
  /// mount (finite values).
  [[nodiscard]] static Expected<Projector> create(const ProjectionOptions& options,
                                                  const StereoRig& rig, const Mount& mount);

  /// The camera's floor pose in the world for robot pose `robot` (robot ∘ mount).
  [[nodiscard]] Pose2D camera_pose(const Pose2D& robot) const {
    return robot.compose(mount_.planar());
  }

  /// A plane's edges in the camera's floor frame (x forward, y left), mm, at range `range_mm`:
  /// {left edge, right edge}. Tilt is taken into account through the plane's centre row.
  [[nodiscard]] std::pair<Point2, Point2> camera_segment(const Plane& plane,
                                                         double range_mm) const;

  /// Projects `planes` seen from robot pose `robot` into `out` (its vectors are reused). Fails
  /// only on a pose that is not finite or lies more than 1e9 mm from the origin.
  Status project(std::span<const Plane> planes, const DistanceModel& distance,
                 const Pose2D& robot, ProjectedFrame& out);

  /// The options, rig and mount this projector was made with.
  [[nodiscard]] const ProjectionOptions& options() const { return options_; }
  [[nodiscard]] const StereoRig& rig() const { return rig_; }
  [[nodiscard]] const Mount& mount() const { return mount_; }

 private:
  // Lateral offset X (camera x, right positive) of image column edge `u` at depth `z_mm`.
  [[nodiscard]] double lateral_mm(double u, double z_mm) const;

  ProjectionOptions options_;
  StereoRig rig_;
  Mount mount_;
  double thesis_tan_half_fov_ = 0;  // 3.84 / f
  std::vector<unsigned char> covered_;  // per column: covered by a plane this frame
};

}  // namespace stereomap::mapping
