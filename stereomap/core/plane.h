#pragma once
// A planar object found in a disparity image (the thesis's "planar assumption", §3.6.4): the
// product of the vision stages and the input of the mapping stages.

#include <vector>

namespace stereomap {

/// An image point in pixels.
struct PixelPoint {
  int x = 0;
  int y = 0;
  friend bool operator==(const PixelPoint&, const PixelPoint&) = default;
};

/// One labelled object reduced to a fronto-parallel rectangle at one disparity.
struct Plane {
  /// The object's step: its disparity level (thesis presets), or its bin (vision::DisparityBins)
  /// when the stages ran on sub-pixel bins.
  int level = 0;
  /// Its disparity in pixels, from which the mapping takes its range: the level itself on whole
  /// levels, the mean of its pixels' sub-pixel disparities on bins.
  double disparity_px = 0.0;
  /// Standard deviation of its pixels' disparities, px (0 on whole levels).
  double disparity_spread_px = 0.0;
  int min_x = 0;        ///< leftmost column, inclusive (left image)
  int max_x = 0;        ///< rightmost column, inclusive
  int min_y = 0;        ///< top row, inclusive
  int max_y = 0;        ///< bottom row, inclusive
  int pixel_count = 0;  ///< pixels of the object (not of the rectangle)
  std::vector<PixelPoint> hull;  ///< convex hull, counter-clockwise; empty unless requested
};

}  // namespace stereomap
