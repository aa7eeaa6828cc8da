#pragma once
// PNG bytes for the live page's image panels (LiveChannel::set_left_image_png and
// set_disparity_png): a shrunken 8-bit image, optionally with its values stretched so that
// disparity levels 0..D are visible.

#include <cstdint>
#include <string>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::viewer {

struct ThumbnailOptions {
  int max_width_px = 320;  ///< wider images are shrunk (area averaging) to this width; [16, 4096]
  double gain = 1.0;       ///< values are multiplied by this and saturated to 255, e.g. 255 / D
                           ///< for a disparity; (0, 255]
};

[[nodiscard]] Status validate(const ThumbnailOptions&);

/// Encodes `image` (8-bit, one channel) as PNG after shrinking and scaling it. Fails on an empty
/// image or bad options. Costs about 0.1 ms of CPU for a 320×240 image (docs/viewer.md); a few
/// times a second is all a page needs.
Expected<std::string> encode_png_thumbnail(ImageView<const std::uint8_t> image,
                                           const ThumbnailOptions& options);

}  // namespace stereomap::viewer
