#include "stereomap/vision/planes.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

namespace stereomap::vision {

namespace {

// The convex hull of an object equals the hull of its leftmost and rightmost pixel in each row,
// so at most two points per row go to cv::convexHull instead of every pixel.
void object_hull(const Labelling& labelling, const LabelledObject& object,
                 std::vector<cv::Point>& points, std::vector<cv::Point>& hull,
                 std::vector<PixelPoint>& out) {
  points.clear();
  for (int y = object.min_y; y <= object.max_y; ++y) {
    const std::int32_t* l = labelling.labels.row(y);
    int first = object.max_x + 1;
    int last = object.min_x - 1;
    for (int x = object.min_x; x <= object.max_x; ++x) {
      if (l[x] != object.label) continue;
      if (first > object.max_x) first = x;
      last = x;
    }
    if (first > object.max_x) continue;
    points.emplace_back(first, y);
    if (last != first) points.emplace_back(last, y);
  }
  // OpenCV's orientation flag assumes y up; clockwise = false gives the order documented above.
  cv::convexHull(points, hull, /*clockwise=*/false, /*returnPoints=*/true);
  out.clear();
  out.reserve(hull.size());
  for (const cv::Point& p : hull) out.push_back({p.x, p.y});
}

}  // namespace

std::string_view plane_shape_name(PlaneShape shape) {
  switch (shape) {
    case PlaneShape::kRectangle: return "rectangle";
    case PlaneShape::kRectangleAndHull: return "hull";
  }
  return "?";
}

Status validate(const PlaneOptions& options) {
  if (!(options.max_spread_px >= 0 && options.max_spread_px <= 255)) {
    return Status::error("planes.max_spread_px = " + std::to_string(options.max_spread_px) +
                         ": must be in [0, 255]");
  }
  if (options.min_pixels < 0) {
    return Status::error("planes.min_pixels = " + std::to_string(options.min_pixels) +
                         ": must be >= 0");
  }
  if (options.shape != PlaneShape::kRectangle && options.shape != PlaneShape::kRectangleAndHull) {
    return Status::error("planes.shape = " + std::to_string(static_cast<int>(options.shape)) +
                         ": must be rectangle or hull");
  }
  return Status::ok();
}

namespace {

// One Plane per object kept; `finish(object, plane)` completes each.
template <typename Finish>
PlaneStats fit(const PlaneOptions& options, const Labelling& labelling,
               std::vector<Plane>& planes, Finish finish) {
  PlaneStats stats;
  planes.clear();
  std::vector<cv::Point> points;
  std::vector<cv::Point> hull;
  for (const LabelledObject& object : labelling.objects) {
    if (object.pixel_count < options.min_pixels) {
      ++stats.objects_dropped;
      continue;
    }
    Plane plane;
    plane.level = object.level;
    plane.min_x = object.min_x;
    plane.max_x = object.max_x;
    plane.min_y = object.min_y;
    plane.max_y = object.max_y;
    plane.pixel_count = object.pixel_count;
    finish(object, plane);
    if (options.max_spread_px > 0 && plane.disparity_spread_px > options.max_spread_px) {
      ++stats.spread_dropped;
      continue;
    }
    if (options.shape == PlaneShape::kRectangleAndHull) {
      object_hull(labelling, object, points, hull, plane.hull);
      stats.hull_points += static_cast<int>(plane.hull.size());
    }
    planes.push_back(std::move(plane));
  }
  stats.planes = static_cast<int>(planes.size());
  return stats;
}

}  // namespace

PlaneStats fit_planes(const PlaneOptions& options, const Labelling& labelling,
                      std::vector<Plane>& planes) {
  return fit(options, labelling, planes,
             [](const LabelledObject& object, Plane& plane) { plane.disparity_px = object.level; });
}

PlaneStats fit_subpixel_planes(const PlaneOptions& options, const Labelling& labelling,
                               std::vector<Plane>& planes) {
  return fit(options, labelling, planes, [&](const LabelledObject& object, Plane& plane) {
    const double n = object.pixel_count;
    const double mean = object.value_sum / n;
    const double var = std::max(0.0, object.value_squares / n - mean * mean);
    plane.disparity_px = mean / 16.0;
    plane.disparity_spread_px = std::sqrt(var) / 16.0;
  });
}

}  // namespace stereomap::vision
