#include "stereomap/io/thumbnail.h"

#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/cv_interop.h"

namespace stereomap::io {

Status validate(const ThumbnailOptions& o) {
  if (o.max_width_px < 16 || o.max_width_px > 4096) {
    return Status::error("thumbnail.max_width_px = " + std::to_string(o.max_width_px) +
                         ": must be in [16, 4096]");
  }
  if (!(o.gain > 0.0 && o.gain <= 255.0)) {
    return Status::error("thumbnail.gain = " + std::to_string(o.gain) + ": must be in (0, 255]");
  }
  if (o.jpeg_quality < 1 || o.jpeg_quality > 100) {
    return Status::error("thumbnail.jpeg_quality = " + std::to_string(o.jpeg_quality) +
                         ": must be in [1, 100]");
  }
  return Status::ok();
}

Expected<std::string> encode_thumbnail(ImageView<const std::uint8_t> image,
                                       const ThumbnailOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  if (image.empty()) return Status::error("thumbnail: the image is empty");
  cv::Mat source = as_mat(image);
  cv::Mat small;
  if (image.width() > options.max_width_px) {
    const double scale = static_cast<double>(options.max_width_px) / image.width();
    const int height = std::max(1, static_cast<int>(image.height() * scale + 0.5));
    // INTER_NEAREST for a disparity would keep levels exact, but area averaging reads better
    // at thumbnail size and the panel is only a picture.
    cv::resize(source, small, cv::Size(options.max_width_px, height), 0, 0, cv::INTER_AREA);
  } else {
    small = source;
  }
  if (options.gain != 1.0) {
    cv::Mat scaled;
    small.convertTo(scaled, CV_8U, options.gain);
    small = scaled;
  }
  std::vector<unsigned char> bytes;
  const bool jpeg = options.format == ThumbnailFormat::kJpeg;
  const std::vector<int> params =
      jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality} : std::vector<int>{};
  if (!cv::imencode(jpeg ? ".jpg" : ".png", small, bytes, params)) {
    return Status::error(std::string("thumbnail: ") + (jpeg ? "JPEG" : "PNG") + " encoding failed");
  }
  return std::string(bytes.begin(), bytes.end());
}

Expected<std::string> encode_disparity_thumbnail(ConstDisparityView disparity, int max_disparity) {
  return encode_thumbnail(disparity, {.gain = 255.0 / max_disparity});
}

}  // namespace stereomap::io
