#include "stereomap/io/images.h"

#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/files.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

Expected<cv::Mat> read_with(const fs::path& path, int flags) {
  // A FIFO or a device in place of a frame would block imread for ever.
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  cv::Mat m;
  try {
    m = cv::imread(path.string(), flags);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) {
    return Status::error(path.string() + ": cannot decode image (corrupt or unsupported format)");
  }
  return m;
}

}  // namespace

Expected<cv::Mat> read_gray(const fs::path& path) { return read_with(path, cv::IMREAD_GRAYSCALE); }

Expected<cv::Mat> read_unchanged(const fs::path& path) {
  return read_with(path, cv::IMREAD_UNCHANGED);
}

Status write_image(const fs::path& path, const cv::Mat& image) {
  std::string ext = path.extension().string();
  if (ext.empty()) return Status::error(path.string() + ": needs an extension (.png, .pgm, ...)");
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(ext, image, bytes)) {
      return Status::error(path.string() + ": cannot encode image as " + ext);
    }
  } catch (const cv::Exception& e) {
    return Status::error(path.string() + ": cannot encode image as " + ext);
  }
  return write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

Status write_disparity_png(const fs::path& path, ConstDisparityView disparity) {
  cv::Mat out(disparity.height(), disparity.width(), CV_16UC1);
  for (int y = 0; y < disparity.height(); ++y) {
    const std::uint8_t* s = disparity.row(y);
    auto* d = out.ptr<std::uint16_t>(y);
    for (int x = 0; x < disparity.width(); ++x) d[x] = static_cast<std::uint16_t>(s[x] * 256);
  }
  return write_image(path, out);
}

Status write_disparity_png(const fs::path& path, const cv::Mat& disparity_f32) {
  CV_Assert(disparity_f32.type() == CV_32FC1);
  cv::Mat out(disparity_f32.size(), CV_16UC1);
  for (int y = 0; y < out.rows; ++y) {
    const float* s = disparity_f32.ptr<float>(y);
    auto* d = out.ptr<std::uint16_t>(y);
    for (int x = 0; x < out.cols; ++x) {
      const float v = s[x];
      d[x] = (std::isfinite(v) && v > 0)
                 ? static_cast<std::uint16_t>(std::min(65535.0f, std::round(v * 256.0f)))
                 : std::uint16_t{0};
    }
  }
  return write_image(path, out);
}

Expected<cv::Mat> read_disparity(const fs::path& path, double scale) {
  auto img = read_unchanged(path);
  if (!img) return img.status();
  cv::Mat m = *img;
  if (m.channels() != 1) {
    return Status::error(path.string() + ": disparity image must have one channel, has " +
                         std::to_string(m.channels()));
  }
  cv::Mat out;
  if (m.depth() == CV_16U) {
    m.convertTo(out, CV_32F, 1.0 / (256.0 * scale));
  } else if (m.depth() == CV_8U) {
    m.convertTo(out, CV_32F, 1.0 / scale);
  } else {
    return Status::error(path.string() + ": disparity image must be 8- or 16-bit");
  }
  return out;
}

cv::Mat disparity_view(ConstDisparityView disparity, int max_disparity) {
  cv::Mat out;
  as_mat(disparity).convertTo(out, CV_8U, 255.0 / std::max(1, max_disparity));
  return out;
}

}  // namespace stereomap::io
