#pragma once
// Planar poses and the stereo camera's geometry. World frame: x, y on the floor, heading
// counter-clockwise from +x. Camera frame: x right, y down, z forward. Lengths in millimetres,
// angles in radians inside the library (files and options use degrees).

#include <cmath>
#include <numbers>

namespace stereomap {

inline constexpr double kPi = std::numbers::pi;
constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

/// Wraps an angle to (-pi, pi].
inline double wrap_angle(double rad) {
  double a = std::remainder(rad, 2.0 * kPi);
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

struct Point2 {
  double x = 0.0;
  double y = 0.0;
  friend Point2 operator+(Point2 a, Point2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Point2 operator*(double s, Point2 a) { return {s * a.x, s * a.y}; }
};

/// A rigid transform of the plane: rotate by `theta_rad`, then translate by (x_mm, y_mm).
/// As a robot pose it maps robot-frame points (x forward, y left) into the world.
struct Pose2D {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double theta_rad = 0.0;

  /// This transform applied to a point.
  [[nodiscard]] Point2 apply(Point2 p) const {
    const double c = std::cos(theta_rad), s = std::sin(theta_rad);
    return {x_mm + c * p.x - s * p.y, y_mm + s * p.x + c * p.y};
  }
  /// (*this) ∘ other: first `other`, then this.
  [[nodiscard]] Pose2D compose(const Pose2D& other) const {
    const Point2 t = apply({other.x_mm, other.y_mm});
    return {t.x, t.y, wrap_angle(theta_rad + other.theta_rad)};
  }
  [[nodiscard]] Pose2D inverse() const {
    const double c = std::cos(theta_rad), s = std::sin(theta_rad);
    return {-(c * x_mm + s * y_mm), s * x_mm - c * y_mm, wrap_angle(-theta_rad)};
  }
};

/// Pinhole intrinsics of a rectified camera, in pixels.
struct Intrinsics {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  int width = 0;
  int height = 0;
};

/// A rectified stereo pair: both cameras share `intrinsics`; the right camera sits `baseline_mm`
/// along the left camera's +x. A point at depth Z has disparity d = fx·B / Z.
struct StereoRig {
  Intrinsics intrinsics;
  double baseline_mm = 0.0;
  /// Z for disparity d (pixels); infinity for d <= 0.
  [[nodiscard]] double depth_mm(double disparity_px) const {
    return disparity_px > 0 ? intrinsics.fx * baseline_mm / disparity_px : INFINITY;
  }
  [[nodiscard]] double disparity_px(double depth_mm) const {
    return intrinsics.fx * baseline_mm / depth_mm;
  }
};

/// The camera's field of view on the floor plan, as the viewer draws it (a wedge at the current
/// pose): summary.json's `fov` and the live channel's `fov` event (pipeline::field_of_view).
struct CameraFov {
  double mount_yaw_deg = 0.0;  ///< camera yaw on the robot: 0 forward, 90 left, 270 right
  double hfov_deg = 60.0;      ///< horizontal field of view, degrees, (0, 180)
  double range_mm = 3000.0;    ///< how far the wedge is drawn, mm, > 0
};

/// Where the stereo head sits on the robot. Yaw as the thesis's camera "pose": 0 forward,
/// 90 left, 270 right; offset from the robot's centre in the robot frame (x forward, y left);
/// height of the optical centre above the floor; tilt up positive.
struct Mount {
  double yaw_rad = 0.0;
  double offset_x_mm = 0.0;
  double offset_y_mm = 0.0;
  double height_mm = 0.0;
  double tilt_rad = 0.0;
  /// The camera's planar pose in the robot frame.
  [[nodiscard]] Pose2D planar() const { return {offset_x_mm, offset_y_mm, yaw_rad}; }
};

}  // namespace stereomap
