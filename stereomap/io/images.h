#pragma once
// Image files at the boundary: every failure names the file and the problem.

#include <filesystem>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::io {

/// The largest image read (width × height, 2^26 = 8192 × 8192): a PNG or PNM header that claims
/// more is refused before anything is decoded (docs/formats.md#limits). Maps exported as PGM stay
/// within it (mapping::kMaxMapCells is the same number).
inline constexpr long long kMaxImagePixels = 1LL << 26;

/// Reads an image as 8-bit gray (colour is converted). Fails on a missing, empty or corrupt file,
/// with one line: the libraries' own messages (libpng's, libjpeg's) are captured and become the
/// detail of it instead of reaching stderr.
Expected<cv::Mat> read_gray(const std::filesystem::path& path);

/// Decodes an image file held in memory (a ROS CompressedImage's bytes) as 8-bit gray, with
/// read_gray's checks and messages; `name` is what the messages call it.
Expected<cv::Mat> decode_gray(std::string_view bytes, const std::string& name);

/// Reads an image with its depth and channels as stored (e.g. 16-bit PNG).
Expected<cv::Mat> read_unchanged(const std::filesystem::path& path);

/// Writes an image atomically (temporary file, then rename); the format follows the extension.
Status write_image(const std::filesystem::path& path, const cv::Mat& image);

/// Disparity PNG, KITTI convention: 16-bit, value = disparity × 256, 0 = no estimate.
Status write_disparity_png(const std::filesystem::path& path, ConstDisparityView disparity);
/// Same for sub-pixel disparities (values <= 0 or NaN become 0 = no estimate).
Status write_disparity_png(const std::filesystem::path& path, const cv::Mat& disparity_f32);

/// Reads a disparity image as float pixels (0 = no estimate): a 16-bit PNG is divided by 256;
/// an 8-bit image is taken as raw levels. `scale` then divides the values (e.g. 3 for aloeGT.png
/// at one-third size).
Expected<cv::Mat> read_disparity(const std::filesystem::path& path, double scale = 1.0);

/// The 0..255 view image of a disparity (levels scaled so that `max_disparity` is 255).
cv::Mat disparity_view(ConstDisparityView disparity, int max_disparity);

}  // namespace stereomap::io
