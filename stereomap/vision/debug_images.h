#pragma once
// Pictures of the vision stages for --debug-dir (the thesis's figures 3.4, 3.6, 3.8, 3.9, 5.1):
// returned as cv::Mat so that the caller decides where and whether to write them.

#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereomap/core/image.h"
#include "stereomap/core/plane.h"
#include "stereomap/vision/labelling.h"
#include "stereomap/vision/vision_stages.h"

namespace stereomap::vision {

/// A named picture; `name` has no extension (callers write "<name>.png").
struct DebugImage {
  std::string name;
  cv::Mat image;
};

/// 8-bit gray: level · 255 / max_disparity (0 stays black; levels above max_disparity are white).
[[nodiscard]] cv::Mat render_levels(ConstDisparityView disparity, int max_disparity);

/// BGR picture of what a stage changed: pixels it erased in red, pixels it set to a new non-zero
/// level in green, unchanged non-zero pixels in dark gray, empty pixels black. Both images must
/// have the same size.
[[nodiscard]] cv::Mat render_changes(ConstDisparityView before, ConstDisparityView after);

/// Which outline render_objects draws around each plane.
enum class PlaneOutline {
  kRectangle,  ///< the bounding box, white (fig. 3.8)
  kHull,       ///< the convex hull, yellow, for planes that have one (fig. 5.1)
};

/// BGR picture of the labelled objects in false colour (one colour per label) with each plane's
/// outline drawn over them.
[[nodiscard]] cv::Mat render_objects(const Labelling& labelling, std::span<const Plane> planes,
                                     PlaneOutline outline = PlaneOutline::kRectangle);

/// All pictures of one frame: with intermediates "0_input", "1_floor", "1_floor_removed",
/// "2_hss", "2_hss_removed", "3_meld", "3_meld_changed"; then always "4_objects"
/// (rectangles), and "5_hulls" when some plane has a hull.
[[nodiscard]] std::vector<DebugImage> render_debug_images(const VisionResult& result,
                                                          int max_disparity);

}  // namespace stereomap::vision
