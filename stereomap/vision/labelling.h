#pragma once
// Object labelling (thesis §3.6.3, fig. 3.7 and A.2): the pixels of each disparity level are split
// into 4-connected objects by a scanline flood fill, and each object's bounding box and pixel
// count are collected while it is filled (the input of rectangle fitting, §3.6.4).

#include <cstdint>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/core/plane.h"
#include "stereomap/core/status.h"

namespace stereomap::vision {

/// Options of object labelling.
struct LabelOptions {
  /// The lowest level labelled (the thesis examines the levels from the largest present down to
  /// its mask threshold m). Disparity levels; range [1, 255]; default 1 (every non-zero level).
  int min_level = 1;
};

/// One 4-connected set of pixels of one level.
struct LabelledObject {
  std::int32_t label = 0;  ///< its value in Labelling::labels (1, 2, ...)
  int level = 0;           ///< disparity level of all its pixels
  int min_x = 0;           ///< bounding box, inclusive, in pixels
  int max_x = 0;
  int min_y = 0;
  int max_y = 0;
  int pixel_count = 0;
  PixelPoint seed;  ///< the first pixel in raster order whose 4 neighbours share its level
  /// Sum and sum of squares of another image's values over the object's pixels, when
  /// label_objects was given one (the sub-pixel disparity the bins came from); else 0.
  double value_sum = 0.0;
  double value_squares = 0.0;
};

/// The result of labelling, kept between frames so that its buffers are reused.
struct Labelling {
  /// Per pixel: the object's label, or 0 for pixels in no object. 32-bit, so the number of
  /// objects is not limited (the thesis's byte labels stopped at 234).
  Image<std::int32_t> labels;
  /// Objects by level, largest first; within a level in raster order of their seeds.
  std::vector<LabelledObject> objects;
  /// Scratch of the flood fill (its stack of pending spans); reused between calls.
  std::vector<PixelPoint> fill_stack;
};

/// What labelling found.
struct LabelStats {
  int objects = 0;            ///< objects found
  int pixels_labelled = 0;    ///< pixels in some object
  int pixels_unlabelled = 0;  ///< pixels at levels >= min_level in no object (too thin)
  int max_level = 0;          ///< largest level present (0 when the image is all 0)
  int levels_examined = 0;    ///< max_level - min_level + 1, or 0
};

/// Checks every field; the message names field, value and rule.
[[nodiscard]] Status validate(const LabelOptions& options);

/// Labels the objects of `disparity` into `out` (resized to the image; previous contents
/// dropped). A seed is a pixel whose 4 neighbours, all inside the image, have its level, so
/// objects without such a pixel (thinner than 3 pixels everywhere) stay unlabelled. From each
/// seed, a scanline fill with an explicit stack (no recursion) labels every pixel of that level
/// 4-connected to it, including pixels on the image border. O(W·H) plus the objects' pixels.
LabelStats label_objects(const LabelOptions& options, ConstDisparityView disparity,
                         Labelling& out);
/// The same on disparity bins (DisparityBins): objects are of one bin, `level` is their bin,
/// and min_level may be up to 65535.
LabelStats label_objects(const LabelOptions& options, ImageView<const std::uint16_t> bins,
                         Labelling& out);
/// The same, also summing `values` (same size) over each object into value_sum and
/// value_squares while it is filled.
LabelStats label_objects(const LabelOptions& options, ImageView<const std::uint16_t> bins,
                         ImageView<const std::uint16_t> values, Labelling& out);

}  // namespace stereomap::vision
