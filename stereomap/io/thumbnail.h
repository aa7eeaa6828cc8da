#pragma once
// Small images of a frame for people to look at: the live page's panels (LiveChannel's
// set_left_image_png and set_disparity_png) and a run's saved thumbnails (`run
// --save-thumbnails`, pipeline/thumbnails.h). A shrunken 8-bit image, optionally with its values
// stretched so that disparity levels 0..D are visible, encoded as PNG or JPEG.

#include <cstdint>
#include <string>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::io {

/// PNG keeps a disparity's levels exact; JPEG (quality 85) takes a seventh of PNG's bytes on the
/// simulated corridor's noisy camera images (docs/formats.md, "Thumbnails").
enum class ThumbnailFormat { kPng, kJpeg };

struct ThumbnailOptions {
  int max_width_px = 320;  ///< wider images are shrunk (area averaging) to this width; [16, 4096]
  double gain = 1.0;       ///< values are multiplied by this and saturated to 255, e.g. 255 / D
                           ///< for a disparity; (0, 255]
  ThumbnailFormat format = ThumbnailFormat::kPng;
  int jpeg_quality = 85;   ///< kJpeg only: OpenCV's IMWRITE_JPEG_QUALITY; [1, 100]
};

[[nodiscard]] Status validate(const ThumbnailOptions&);

/// Encodes `image` (8-bit, one channel) after shrinking and scaling it. Fails on an empty image
/// or bad options. Costs about 0.1 ms of CPU for a 320×240 PNG (docs/viewer.md).
Expected<std::string> encode_thumbnail(ImageView<const std::uint8_t> image,
                                       const ThumbnailOptions& options);

/// A disparity's thumbnail, the live page's panel and `run --save-thumbnails`' file alike:
/// levels 0..max_disparity (D) stretched to 0..255 by the gain 255 / D, so that D is white and
/// more is saturated, encoded as PNG, which keeps the levels exact. Fails as encode_thumbnail()
/// does, and for D < 1 (no gain in (0, 255]).
Expected<std::string> encode_disparity_thumbnail(ConstDisparityView disparity, int max_disparity);

}  // namespace stereomap::io
