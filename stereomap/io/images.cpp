#include "stereomap/io/images.h"

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/files.h"
#include "stereomap/core/stderr_lock.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

// The formats read, by their first bytes, with the image size their header states: PNG, JPEG,
// PNM (PBM/PGM/PPM), PFM and BMP. Anything else is refused before OpenCV sees it: OpenCV 4.6 as
// Debian builds it also decodes DICOM, GDAL rasters and more, and a 36-byte file of one of those
// made it allocate 690 MB (fuzz/image_fuzzer); its own cap is 2^30 pixels.
struct Header {
  bool known = false;
  long long width = -1;  // -1: the header did not say (cut short)
  long long height = -1;
  bool malformed = false;  // a header that cannot be a valid one of its format
};

Header read_header(std::string_view bytes) {
  Header h;
  const auto byte = [&](std::size_t i) -> long long {
    return i < bytes.size() ? static_cast<unsigned char>(bytes[i]) : 0;
  };
  const auto be16 = [&](std::size_t i) { return (byte(i) << 8) | byte(i + 1); };
  const auto be32 = [&](std::size_t i) { return (be16(i) << 16) | be16(i + 2); };
  const auto le32 = [&](std::size_t i) {
    return byte(i) | (byte(i + 1) << 8) | (byte(i + 2) << 16) | (byte(i + 3) << 24);
  };
  if (bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) {
    h.known = true;
    if (bytes.size() >= 24) {
      h.width = be32(16);
      h.height = be32(20);
    }
  } else if (bytes.size() >= 3 && byte(0) == 0xff && byte(1) == 0xd8 && byte(2) == 0xff) {
    // JPEG: the markers up to the first start-of-frame (SOFn but DHT C4, JPG C8, DAC CC).
    h.known = true;
    std::size_t i = 2;
    while (i + 9 < bytes.size() && byte(i) == 0xff) {
      const long long marker = byte(i + 1);
      if (marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc) {
        h.height = be16(i + 5);
        h.width = be16(i + 7);
        break;
      }
      i += 2 + static_cast<std::size_t>(be16(i + 2));
    }
  } else if (bytes.size() >= 2 && bytes[0] == 'P' &&
             ((bytes[1] >= '1' && bytes[1] <= '6') || bytes[1] == 'F' || bytes[1] == 'f')) {
    // "P5 <w> <h> ...", with comments (#…\n) and any whitespace between the fields.
    h.known = true;
    std::size_t i = 2;
    long long field[2] = {-1, -1};
    for (long long& f : field) {
      while (i < bytes.size() && (std::isspace(static_cast<unsigned char>(bytes[i])) || bytes[i] == '#')) {
        if (bytes[i] == '#') {
          while (i < bytes.size() && bytes[i] != '\n') ++i;
        } else {
          ++i;
        }
      }
      if (i >= bytes.size() || !std::isdigit(static_cast<unsigned char>(bytes[i]))) break;
      f = 0;
      while (i < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[i])) &&
             f <= kMaxImagePixels) {
        f = f * 10 + (bytes[i++] - '0');
      }
    }
    h.width = field[0];
    h.height = field[1];
    // Both sides must be there: OpenCV's own PNM parser reads on past what ours stopped at
    // ("P5\n400&000999999" made it allocate over 256 MB: fuzz/image, finding 16).
    h.malformed = field[0] < 0 || field[1] < 0;
  } else if (bytes.compare(0, 2, "BM") == 0) {
    h.known = true;
    if (bytes.size() >= 26) {
      // Negative heights mean top-down rows; as long long, so that -2^31 has an absolute value.
      h.width = std::abs(static_cast<long long>(static_cast<std::int32_t>(le32(18))));
      h.height = std::abs(static_cast<long long>(static_cast<std::int32_t>(le32(22))));
    }
  }
  return h;
}

Status check_header(const std::string& name, std::string_view bytes) {
  const Header h = read_header(bytes);
  if (!h.known) {
    return Status::error(name +
                         ": not an image format stereomap reads (PNG, JPEG, PNM, PFM, BMP)");
  }
  if (h.malformed) {
    return Status::error(name + ": not a valid PNM image (its header has no width and height)");
  }
  // Each side first: two 32-bit PNG sides overflow a 64-bit product (fuzz/map_yaml, finding 13).
  if (h.width >= 0 && h.height >= 0 &&
      (h.width > kMaxImagePixels || h.height > kMaxImagePixels ||
       h.width * h.height > kMaxImagePixels)) {
    return Status::error(name + ": image is " + std::to_string(h.width) + " x " +
                         std::to_string(h.height) + " pixels, more than the limit of " +
                         std::to_string(kMaxImagePixels) + " (docs/formats.md#limits)");
  }
  return Status::ok();
}

bool is_pfm(std::string_view bytes) {
  return bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == 'F' || bytes[1] == 'f');
}

// OpenCV 4.6 decodes PFM only from a file: imdecode writes the bytes to a temporary file of its
// own and, when the decoder throws (a header promising more than the file holds), never removes
// it (finding 18). So PFM bytes go to a temporary file of ours, removed on every path, and are
// read with imread. Throws what imread throws; `said` gets a failure to make the file.
cv::Mat decode_pfm(std::string_view bytes, int flags, std::string& said) {
  std::error_code ec;
  fs::path dir = fs::temp_directory_path(ec);
  if (ec) dir = "/tmp";
  std::string name = (dir / "stereomap-pfm-XXXXXX").string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    said = "cannot make a temporary file in " + dir.string() + " to decode PFM";
    return {};
  }
  struct Remove {
    const std::string& path;
    ~Remove() { ::unlink(path.c_str()); }
  } remove{name};
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (done != bytes.size()) {
    said = "cannot write a temporary file in " + dir.string() + " to decode PFM";
    return {};
  }
  return cv::imread(name, flags);
}

// Decodes with fd 2 redirected to a temporary file: libpng and libjpeg print their own
// warnings and errors on stderr (OpenCV installs no handlers for them), and the user must see
// one line, ours. What they printed becomes the detail of our message. Decodes are serialised
// by stderr_mutex(), which every stereomap writer to stderr holds, so that another thread's line
// cannot land in the capture (run reads frames ahead on a thread of its own).
cv::Mat decode_quietly(std::string_view bytes, int flags, std::string& said) {
  // Held by every writer to stderr too (core/stderr_lock.h): their lines must not land here.
  const std::lock_guard guard(stderr_mutex());
  // One capture file for the process, emptied before each decode: this runs for every frame.
  static std::FILE* const capture = std::tmpfile();
  std::fflush(stderr);
  int saved = capture ? ::dup(2) : -1;
  if (capture) std::rewind(capture);  // the offset back to 0 too: fd 2 will write there
  if (saved >= 0 &&
      (::ftruncate(::fileno(capture), 0) != 0 || ::dup2(::fileno(capture), 2) < 0)) {
    ::close(saved);  // decode without the capture rather than not at all
    saved = -1;
  }
  cv::Mat m;
  try {
    m = is_pfm(bytes) ? decode_pfm(bytes, flags, said)
                      : cv::imdecode(cv::_InputArray(bytes.data(), static_cast<int>(bytes.size())),
                                     flags);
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
    while (said.empty() && std::fgets(line, sizeof line, capture)) {
      std::string text(line);
      while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
      said = text;
    }
  }
  return m;
}

// Checks and decodes an image file's bytes; `name` is what the messages call it.
Expected<cv::Mat> decode_with(std::string_view bytes, const std::string& name, int flags) {
  if (bytes.empty()) return Status::error(name + ": empty file");
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return Status::error(name + ": larger than 2 GiB");
  }
  STEREOMAP_RETURN_IF_ERROR(check_header(name, bytes));
  std::string said;
  cv::Mat m = decode_quietly(bytes, flags, said);
  if (m.empty()) {
    return Status::error(name + ": cannot decode image (corrupt or unsupported format" +
                         (said.empty() ? std::string() : ": " + said) + ")");
  }
  return m;
}

Expected<cv::Mat> read_with(const fs::path& path, int flags) {
  // A FIFO or a device in place of a frame would block the read for ever.
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  return decode_with(*bytes, path.string(), flags);
}

}  // namespace

Expected<cv::Mat> read_gray(const fs::path& path) { return read_with(path, cv::IMREAD_GRAYSCALE); }

Expected<cv::Mat> decode_gray(std::string_view bytes, const std::string& name) {
  return decode_with(bytes, name, cv::IMREAD_GRAYSCALE);
}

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
