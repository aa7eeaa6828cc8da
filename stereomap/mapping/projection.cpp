#include "stereomap/mapping/projection.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "stereomap/core/number_text.h"

namespace stereomap::mapping {

namespace {

Status range_error(const char* field, double v, const char* rule) {
  return Status::error(std::string("projection.") + field + " = " + number_text(v) + ": must be in " +
                       rule);
}

// Poses further than this from the origin are rejected: they are corrupt odometry, and cell
// indexes must stay far inside int range.
constexpr double kMaxPoseMm = 1e9;

}  // namespace

Status validate(const ProjectionOptions& o) {
  if (o.scaling != LateralScaling::kPinhole && o.scaling != LateralScaling::kThesis) {
    return Status::error("projection.scaling: must be pinhole or thesis");
  }
  if (!(o.thesis_half_sensor_mm > 0 && o.thesis_half_sensor_mm <= 100)) {
    return range_error("thesis_half_sensor_mm", o.thesis_half_sensor_mm, "(0, 100]");
  }
  if (!(o.thesis_focal_length_mm > 0 && o.thesis_focal_length_mm <= 1000)) {
    return range_error("thesis_focal_length_mm", o.thesis_focal_length_mm, "(0, 1000]");
  }
  if (!(o.max_range_mm > 0 && o.max_range_mm <= 1e6)) {
    return range_error("max_range_mm", o.max_range_mm, "(0, 1e6]");
  }
  if (!(o.min_range_mm >= 0 && o.min_range_mm < o.max_range_mm)) {
    return range_error("min_range_mm", o.min_range_mm, "[0, max_range_mm)");
  }
  if (!(o.free_range_mm >= 0 && o.free_range_mm <= o.max_range_mm)) {
    return range_error("free_range_mm", o.free_range_mm, "[0, max_range_mm]");
  }
  if (!(o.min_plane_height_mm >= 0 && o.min_plane_height_mm <= 10000)) {
    return range_error("min_plane_height_mm", o.min_plane_height_mm, "[0, 10000]");
  }
  if (!(o.free_ray_spacing_mm > 0 && o.free_ray_spacing_mm <= 1000)) {
    return range_error("free_ray_spacing_mm", o.free_ray_spacing_mm, "(0, 1000]");
  }
  return Status::ok();
}

Expected<Projector> Projector::create(const ProjectionOptions& options, const StereoRig& rig,
                                      const Mount& mount) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  const Intrinsics& in = rig.intrinsics;
  if (!(in.fx > 0 && std::isfinite(in.fx)) || !(in.fy > 0 && std::isfinite(in.fy))) {
    return Status::error("camera.fx/fy = " + number_text(in.fx) + "/" + number_text(in.fy) +
                         ": must be finite and > 0 pixels");
  }
  if (!std::isfinite(in.cx) || !std::isfinite(in.cy)) {
    return Status::error("camera.cx/cy: must be finite");
  }
  if (in.width <= 0 || in.height <= 0 || in.width > 20000 || in.height > 20000) {
    return Status::error("camera.width/height = " + std::to_string(in.width) + "x" +
                         std::to_string(in.height) + ": must be in [1, 20000]");
  }
  if (options.scaling == LateralScaling::kThesis &&
      !(rig.baseline_mm > 0 && std::isfinite(rig.baseline_mm))) {
    return Status::error("camera.baseline_mm = " + number_text(rig.baseline_mm) +
                         ": must be > 0 for scaling: thesis");
  }
  for (double v : {mount.yaw_rad, mount.offset_x_mm, mount.offset_y_mm, mount.height_mm,
                   mount.tilt_rad}) {
    if (!std::isfinite(v)) return Status::error("mount: values must be finite");
  }
  if (std::abs(mount.tilt_rad) >= kPi / 2) {
    return Status::error("mount.tilt_deg = " + number_text(rad_to_deg(mount.tilt_rad)) +
                         ": must be in (-90, 90)");
  }
  Projector p;
  p.options_ = options;
  p.rig_ = rig;
  p.mount_ = mount;
  p.thesis_tan_half_fov_ = options.thesis_half_sensor_mm / options.thesis_focal_length_mm;
  p.covered_.assign(static_cast<std::size_t>(in.width), 0);
  return p;
}

double Projector::lateral_mm(double u, double z_mm) const {
  const Intrinsics& in = rig_.intrinsics;
  if (options_.scaling == LateralScaling::kPinhole) return (u - in.cx) * z_mm / in.fx;
  // Eq. 3.1–3.6: Θ = HFOV/2 = atan(3.84/f); one lens sees 2·Z·tanΘ at depth Z, the two lenses
  // overlap over that minus the baseline, and the image's W pixels span the overlap.
  const double overlap_mm = 2.0 * z_mm * thesis_tan_half_fov_ - rig_.baseline_mm;
  const double mm_per_pixel = overlap_mm / in.width;
  return (u - 0.5 * (in.width - 1)) * mm_per_pixel;
}

std::pair<Point2, Point2> Projector::camera_segment(const Plane& plane, double range_mm) const {
  // Pixel edges, not centres: a plane one column wide still has a width, and a plane covering
  // the whole image spans exactly the field of view.
  const double x_left = lateral_mm(plane.min_x - 0.5, range_mm);
  const double x_right = lateral_mm(plane.max_x + 0.5, range_mm);
  // A fronto-parallel plane at depth Z on a tilted camera: its centre row's point lies
  // Z·cos(t) + Y·sin(t) ahead on the floor (camera y points down, tilt up is positive).
  const Intrinsics& in = rig_.intrinsics;
  const double v_centre = 0.5 * (plane.min_y + plane.max_y);
  const double y_mm = (v_centre - in.cy) * range_mm / in.fy;
  const double forward = range_mm * std::cos(mount_.tilt_rad) + y_mm * std::sin(mount_.tilt_rad);
  // Camera floor frame: x forward, y left; camera x points right.
  return {Point2{forward, -x_left}, Point2{forward, -x_right}};
}

Status Projector::project(std::span<const Plane> planes, const DistanceModel& distance,
                          const Pose2D& robot, ProjectedFrame& out) {
  out.segments.clear();
  out.free_ends.clear();
  out.stats = {};
  if (!std::isfinite(robot.x_mm) || !std::isfinite(robot.y_mm) || !std::isfinite(robot.theta_rad) ||
      std::abs(robot.x_mm) > kMaxPoseMm || std::abs(robot.y_mm) > kMaxPoseMm) {
    return Status::error("robot pose (" + number_text(robot.x_mm) + ", " + number_text(robot.y_mm) + ", " +
                         number_text(robot.theta_rad) +
                         "): must be finite and within 1e9 mm of the origin");
  }
  out.camera = camera_pose(robot);
  const int width = rig_.intrinsics.width;
  std::fill(covered_.begin(), covered_.end(), 0);
  out.stats.planes = static_cast<int>(planes.size());
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const Plane& plane = planes[i];
    if (plane.min_x < 0 || plane.max_x >= width || plane.min_x > plane.max_x ||
        plane.min_y > plane.max_y) {
      ++out.stats.invalid;
      continue;
    }
    // Every plane shadows its columns from the no-plane free rays, even when it is not drawn:
    // something is there, only its range is not trusted.
    std::fill(covered_.begin() + plane.min_x, covered_.begin() + plane.max_x + 1, 1);
    const std::optional<double> range = distance.range_at_mm(plane.disparity_px);
    if (!range) {
      ++out.stats.no_range;
      continue;
    }
    if (*range < options_.min_range_mm || *range > options_.max_range_mm ||
        (options_.scaling == LateralScaling::kThesis &&
         2.0 * *range * thesis_tan_half_fov_ <= rig_.baseline_mm)) {
      ++out.stats.out_of_range;
      continue;
    }
    if (options_.min_plane_height_mm > 0 &&
        (plane.max_y - plane.min_y + 1) * *range / rig_.intrinsics.fy <
            options_.min_plane_height_mm) {
      ++out.stats.too_small;
      continue;
    }
    const auto [left, right] = camera_segment(plane, *range);
    out.segments.push_back(
        {out.camera.apply(left), out.camera.apply(right), *range, static_cast<int>(i)});
  }
  out.stats.projected = static_cast<int>(out.segments.size());

  const double free_range = options_.free_range_mm;
  if (free_range > 0) {
    const int step = std::max(
        1, static_cast<int>(options_.free_ray_spacing_mm * rig_.intrinsics.fx / free_range));
    for (int u = 0; u < width; u = (u == width - 1) ? width : std::min(u + step, width - 1)) {
      if (covered_[static_cast<std::size_t>(u)]) continue;
      const double slope = lateral_mm(u, free_range) / free_range;  // X / Z of the column's ray
      const double z = free_range / std::sqrt(1.0 + slope * slope);
      out.free_ends.push_back(out.camera.apply({z, -slope * z}));
    }
  }
  return Status::ok();
}

}  // namespace stereomap::mapping
