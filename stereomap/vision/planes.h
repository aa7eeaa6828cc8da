#pragma once
// Rectangle fitting (thesis §3.6.4, fig. 3.8) and, as its suggested extension §5.2.4, convex
// hulls: each labelled object becomes a stereomap::Plane for the mapping stages.

#include <cstdint>
#include <string_view>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/core/plane.h"
#include "stereomap/core/status.h"
#include "stereomap/vision/labelling.h"

namespace stereomap::vision {

/// The outline each plane carries besides its rectangle.
enum class PlaneShape {
  kRectangle,         ///< bounding box only (the thesis)
  kRectangleAndHull,  ///< also the convex hull of the object's pixels (thesis §5.2.4)
};

/// "rectangle" or "hull", as in statistics and configuration.
[[nodiscard]] std::string_view plane_shape_name(PlaneShape shape);

/// Options of plane fitting.
struct PlaneOptions {
  PlaneShape shape = PlaneShape::kRectangle;
  /// Objects with fewer pixels are dropped (specks). Pixels; range [0, 2^31 - 1]; default 0
  /// (keep all: labelling already requires a 3×3 cross per object).
  int min_pixels = 0;
  /// Planes whose pixels' disparities spread (standard deviation) more than this are dropped:
  /// not one fronto-parallel surface. Only on sub-pixel bins (whole levels have no spread).
  /// Pixels of disparity; range [0, 255]; default 0 (off).
  double max_spread_px = 0.0;
};

/// What plane fitting produced.
struct PlaneStats {
  int planes = 0;           ///< planes returned
  int objects_dropped = 0;  ///< objects below min_pixels
  int spread_dropped = 0;   ///< objects whose disparity spread exceeds max_spread_px
  int hull_points = 0;      ///< vertices of all hulls
};

/// Checks every field; the message names field, value and rule.
[[nodiscard]] Status validate(const PlaneOptions& options);

/// One Plane per object of `labelling` with at least `min_pixels` pixels, in the objects' order,
/// into `planes` (cleared first). Hulls are over pixel centres, without collinear points, and
/// run counter-clockwise with y pointing up, as the thesis lists its rectangle's corners (so
/// clockwise as drawn on the screen, where y points down).
PlaneStats fit_planes(const PlaneOptions& options, const Labelling& labelling,
                      std::vector<Plane>& planes);
/// The same for objects labelled on bins with their sub-pixel disparities summed
/// (label_objects with `values` = disparity × 16): each plane's disparity_px and
/// disparity_spread_px are the mean and standard deviation of its pixels' disparities.
PlaneStats fit_subpixel_planes(const PlaneOptions& options, const Labelling& labelling,
                               std::vector<Plane>& planes);

}  // namespace stereomap::vision
