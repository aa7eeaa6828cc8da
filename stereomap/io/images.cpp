#include "stereomap/io/images.h"

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/files.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

// PNG and PNM headers state the image size before any pixel is decoded: refuse sizes over the
// limit there, before OpenCV allocates for them. Other formats rely on OpenCV's own limit.
Status check_header_size(const fs::path& path, const std::string& bytes) {
  long long w = -1, h = -1;
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (bytes.size() >= 24 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) {
    w = (static_cast<long long>(byte(16)) << 24) | (byte(17) << 16) | (byte(18) << 8) | byte(19);
    h = (static_cast<long long>(byte(20)) << 24) | (byte(21) << 16) | (byte(22) << 8) | byte(23);
  } else if (bytes.size() >= 3 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '6') {
    // "P5 <w> <h> ...", with comments (#…\n) and any whitespace between the fields.
    std::size_t i = 2;
    long long field[2] = {-1, -1};
    for (long long& f : field) {
      while (i < bytes.size() && (std::isspace(byte(i)) || bytes[i] == '#')) {
        if (bytes[i] == '#') {
          while (i < bytes.size() && bytes[i] != '\n') ++i;
        } else {
          ++i;
        }
      }
      if (i >= bytes.size() || !std::isdigit(byte(i))) break;
      f = 0;
      while (i < bytes.size() && std::isdigit(byte(i)) && f <= kMaxImagePixels) {
        f = f * 10 + (bytes[i++] - '0');
      }
    }
    w = field[0];
    h = field[1];
  }
  if (w < 0 || h < 0) return Status::ok();
  if (w * h > kMaxImagePixels) {
    return Status::error(path.string() + ": image is " + std::to_string(w) + " x " +
                         std::to_string(h) + " pixels, more than the limit of " +
                         std::to_string(kMaxImagePixels) + " (docs/formats.md#limits)");
  }
  return Status::ok();
}

// Decodes with fd 2 redirected to a temporary file: libpng and libjpeg print their own
// warnings and errors on stderr (OpenCV installs no handlers for them), and the user must see
// one line, ours. What they printed becomes the detail of our message. Decodes are serialised
// by a lock; another thread's stderr output during a decode (a few milliseconds) would be
// captured too — stereomap prints from one thread, between frames.
cv::Mat decode_quietly(const std::string& bytes, int flags, std::string& said) {
  static std::mutex lock;
  const std::lock_guard guard(lock);
  std::fflush(stderr);
  std::FILE* capture = std::tmpfile();
  const int saved = capture ? ::dup(2) : -1;
  if (saved >= 0) ::dup2(::fileno(capture), 2);
  cv::Mat m;
  try {
    m = cv::imdecode(cv::_InputArray(bytes.data(), static_cast<int>(bytes.size())), flags);
  } catch (const cv::Exception& e) {
    m.release();
    said = e.err;
  }
  std::fflush(stderr);
  if (saved >= 0) {
    ::dup2(saved, 2);
    ::close(saved);
    std::rewind(capture);
    char line[256];
    while (std::fgets(line, sizeof line, capture)) {
      std::string text(line);
      while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
      if (!text.empty() && said.empty()) said = text;
    }
  }
  if (capture) std::fclose(capture);
  return m;
}

Expected<cv::Mat> read_with(const fs::path& path, int flags) {
  // A FIFO or a device in place of a frame would block the read for ever.
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  if (bytes->empty()) return Status::error(path.string() + ": empty file");
  if (bytes->size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return Status::error(path.string() + ": larger than 2 GiB");
  }
  STEREOMAP_RETURN_IF_ERROR(check_header_size(path, *bytes));
  std::string said;
  cv::Mat m = decode_quietly(*bytes, flags, said);
  if (m.empty()) {
    return Status::error(path.string() + ": cannot decode image (corrupt or unsupported format" +
                         (said.empty() ? std::string() : ": " + said) + ")");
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
