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

/// One labelled object reduced to a fronto-parallel rectangle at one disparity level.
struct Plane {
  int level = 0;        ///< disparity level of the object's pixels, 1..D
  int min_x = 0;        ///< leftmost column, inclusive (left image)
  int max_x = 0;        ///< rightmost column, inclusive
  int min_y = 0;        ///< top row, inclusive
  int max_y = 0;        ///< bottom row, inclusive
  int pixel_count = 0;  ///< pixels of the object (not of the rectangle)
  std::vector<PixelPoint> hull;  ///< convex hull, counter-clockwise; empty unless requested
};

}  // namespace stereomap
