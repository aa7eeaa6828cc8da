#include "stereomap/io/opencv_calib.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <yaml-cpp/yaml.h>

#include "stereomap/io/calib_checks.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

// A baseline this short is not a stereo rig but T written in metres or centimetres.
constexpr double kMinBaselineMm = 1.0;

// The largest rows or cols of a matrix in a calibration file: P is 3×4, Q 4×4, and OpenCV's
// longest distortion model has 14 coefficients.
constexpr int kMaxMatrixSide = 16;

// A matrix node as doubles; an empty Mat when the key is absent.
Expected<cv::Mat> read_matrix(const cv::FileStorage& fs, const char* key) {
  const cv::FileNode n = fs[key];
  if (n.empty() || n.isNone()) return cv::Mat();
  // cv::read allocates rows × cols before it looks at the data, so a hand-edited `rows: 100000`
  // would cost gigabytes (found by fuzz/calib_fuzzer): the size is checked first.
  if (n.isMap()) {
    for (const char* side : {"rows", "cols"}) {
      const cv::FileNode v = n[side];
      if (v.empty()) continue;
      if (!v.isInt() || static_cast<int>(v) < 0 || static_cast<int>(v) > kMaxMatrixSide) {
        return Status::error(std::string(key) + "." + side + ": must be a whole number in [0, " +
                             std::to_string(kMaxMatrixSide) + "]");
      }
    }
  }
  cv::Mat m;
  try {
    n >> m;
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty() || m.channels() != 1) {
    return Status::error(std::string(key) + ": not a matrix (an opencv-matrix with rows, cols, "
                                            "dt and data)");
  }
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return d;
}

Expected<int> read_whole_number(const cv::FileNode& n, const std::string& key) {
  if (n.isInt()) return static_cast<int>(n);
  if (n.isReal()) {
    const double v = static_cast<double>(n);
    if (v == std::floor(v) && std::abs(v) < 1e9) return static_cast<int>(v);
  }
  return Status::error(key + ": must be a whole number of pixels");
}

// The size under the keys scripts commonly use; stereo_calib.cpp itself writes none.
Expected<cv::Size> read_image_size(const cv::FileStorage& fs) {
  if (!fs["image_width"].empty() || !fs["image_height"].empty()) {
    auto w = read_whole_number(fs["image_width"], "image_width");
    if (!w) return w.status();
    auto h = read_whole_number(fs["image_height"], "image_height");
    if (!h) return h.status();
    return cv::Size(*w, *h);
  }
  for (const char* key : {"imageSize", "image_size"}) {
    const cv::FileNode n = fs[key];
    if (n.empty()) continue;
    if (!n.isSeq() || n.size() != 2) {
      return Status::error(std::string(key) + ": must be [width, height]");
    }
    auto w = read_whole_number(n[0], std::string(key) + "[0]");
    if (!w) return w.status();
    auto h = read_whole_number(n[1], std::string(key) + "[1]");
    if (!h) return h.status();
    return cv::Size(*w, *h);
  }
  return Status::error(
      "no image size: add image_width and image_height (or imageSize: [width, height])");
}

// Millimetres per unit of T.
Expected<double> read_t_unit(const cv::FileStorage& fs) {
  const cv::FileNode n = fs["T_unit"];
  if (n.empty()) return 1.0;
  const std::string unit = n.isString() ? static_cast<std::string>(n) : std::string();
  if (unit == "mm") return 1.0;
  if (unit == "cm") return 10.0;
  if (unit == "m") return 1000.0;
  return Status::error("T_unit = '" + unit + "': must be mm, cm or m");
}

Status check_camera(const cv::Mat& k, const cv::Mat& d, const char* k_name, const char* d_name) {
  if (k.empty()) return Status::error(std::string(k_name) + ": missing");
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(k, 3, 3, k_name));
  STEREOMAP_RETURN_IF_ERROR(detail::check_camera_matrix(k, k_name));
  if (d.empty()) return Status::error(std::string(d_name) + ": missing");
  return detail::check_distortion(d, d_name);
}

Status read_into(const cv::FileStorage& fs, stereo::Calibration& c, double& unit_mm) {
  struct MatField { const char* key; cv::Mat* m; };
  for (MatField f : {MatField{"M1", &c.K1}, {"D1", &c.D1}, {"M2", &c.K2}, {"D2", &c.D2},
                     {"R", &c.R}, {"T", &c.T}, {"R1", &c.R1}, {"R2", &c.R2}, {"P1", &c.P1},
                     {"P2", &c.P2}, {"Q", &c.Q}}) {
    auto m = read_matrix(fs, f.key);
    if (!m) return m.status();
    *f.m = *m;
  }
  // OpenCV writes D as a row or a column and T as 3×1 or 1×3; ours are a row and a column.
  if (!c.D1.empty()) c.D1 = c.D1.reshape(1, 1);
  if (!c.D2.empty()) c.D2 = c.D2.reshape(1, 1);
  if (!c.T.empty() && c.T.total() == 3) c.T = c.T.reshape(1, 3);
  auto size = read_image_size(fs);
  if (!size) return size.status();
  c.image_width = size->width;
  c.image_height = size->height;
  auto unit = read_t_unit(fs);
  if (!unit) return unit.status();
  unit_mm = *unit;

  STEREOMAP_RETURN_IF_ERROR(check_camera(c.K1, c.D1, "M1", "D1"));
  STEREOMAP_RETURN_IF_ERROR(check_camera(c.K2, c.D2, "M2", "D2"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(c.R, 3, 3, "R"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_rotation(c.R, "R"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(c.T, 3, 1, "T"));
  c.T *= unit_mm;
  const double apart_mm = cv::norm(c.T);
  if (apart_mm < kMinBaselineMm) {
    return Status::error("T: the cameras are " + std::to_string(apart_mm) +
                         " mm apart; T is read in mm: add T_unit: m (or cm) if it is in metres");
  }
  return Status::ok();
}

// R1, R2, P1, P2 as the file has them (P's baseline column and Q in T's unit), or computed.
Status rectification(stereo::Calibration& c, double unit_mm) {
  const std::vector<std::pair<const char*, const cv::Mat*>> parts = {
      {"R1", &c.R1}, {"R2", &c.R2}, {"P1", &c.P1}, {"P2", &c.P2}};
  std::string missing;
  for (const auto& [key, m] : parts)
    if (m->empty()) missing += std::string(missing.empty() ? "" : ", ") + key;
  if (missing == "R1, R2, P1, P2") {
    try {
      cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, cv::Size(c.image_width, c.image_height), c.R,
                        c.T, c.R1, c.R2, c.P1, c.P2, c.Q, cv::CALIB_ZERO_DISPARITY, 0.0);
    } catch (const cv::Exception& e) {
      return Status::error(std::string("cannot rectify with M1..T: ") + e.err);
    }
    return Status::ok();
  }
  if (!missing.empty()) {
    return Status::error("R1, R2, P1, P2: give all four or none (" + missing + " missing)");
  }
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(c.P1, 3, 4, "P1"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(c.P2, 3, 4, "P2"));
  c.P1.col(3) *= unit_mm;
  c.P2.col(3) *= unit_mm;
  // Q's last row is (0, 0, -1/Tx, (cx1 - cx2)/Tx): it scales with 1/T.
  if (!c.Q.empty()) {
    STEREOMAP_RETURN_IF_ERROR(detail::check_mat(c.Q, 4, 4, "Q"));
    c.Q.row(3) /= unit_mm;
  }
  return Status::ok();
}

// --- YAML through yaml-cpp ---------------------------------------------------------------
// OpenCV 4.6's YAML parser has aborted the process on hostile files (fuzz/calib_fuzzer findings
// 14 and 15: a handler rethrows out of a noexcept frame, std::terminate) and cannot be made safe
// by looking at the text first. A YAML or JSON file is therefore read with yaml-cpp, only the
// keys below are taken, each checked for its shape, and written again by cv::FileStorage: what
// OpenCV's parser then reads is OpenCV's own output of checked numbers. XML stays with OpenCV.

const char* const kMatrixKeys[] = {"M1", "D1", "M2", "D2", "R", "T",
                                   "R1", "R2", "P1", "P2", "Q"};

Status not_a_matrix(const std::string& key) {
  return Status::error(key + ": not a matrix (an opencv-matrix with rows, cols, dt and data)");
}

// A whole number from a scalar written as an integer or as a real with no fraction.
bool whole_number(const YAML::Node& n, long long& out) {
  if (!n.IsScalar()) return false;
  try {
    out = n.as<long long>();
    return true;
  } catch (const YAML::Exception&) {
  }
  try {
    const double v = n.as<double>();
    if (!(std::abs(v) < 1e9) || v != std::floor(v)) return false;
    out = static_cast<long long>(v);
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

// An opencv-matrix node (rows, cols, a one-channel dt, rows × cols numbers) as doubles.
Expected<cv::Mat> yaml_matrix(const YAML::Node& n, const std::string& key) {
  if (!n.IsMap()) return not_a_matrix(key);
  int side[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const char* name = i == 0 ? "rows" : "cols";
    long long v = -1;
    if (!n[name]) return not_a_matrix(key);
    if (!whole_number(n[name], v) || n[name].as<std::string>().find('.') != std::string::npos ||
        v < 0 || v > kMaxMatrixSide) {
      return Status::error(key + "." + name + ": must be a whole number in [0, " +
                           std::to_string(kMaxMatrixSide) + "]");
    }
    side[i] = static_cast<int>(v);
  }
  const YAML::Node dt = n["dt"];
  const YAML::Node data = n["data"];
  // One-channel element types only ("3d" would be a 3-channel matrix): u c w s i f d h.
  if (!dt || !dt.IsScalar() || dt.Scalar().size() != 1 ||
      std::string("ucwsifdh").find(dt.Scalar()[0]) == std::string::npos || !data ||
      !data.IsSequence() || side[0] * side[1] == 0 ||
      data.size() != static_cast<std::size_t>(side[0] * side[1])) {
    return not_a_matrix(key);
  }
  cv::Mat m(side[0], side[1], CV_64F);
  for (int i = 0; i < side[0] * side[1]; ++i) {
    try {
      m.at<double>(i / side[1], i % side[1]) = data[static_cast<std::size_t>(i)].as<double>();
    } catch (const YAML::Exception&) {
      return not_a_matrix(key);
    }
  }
  return m;
}

Status yaml_pixels(const YAML::Node& n, const std::string& key, int& out) {
  long long v = 0;
  if (!whole_number(n, v) || v < INT_MIN || v > INT_MAX) {
    return Status::error(key + ": must be a whole number of pixels");
  }
  out = static_cast<int>(v);
  return Status::ok();
}

// The keys read_into() reads, taken from `root` and checked, as cv::FileStorage YAML text.
Expected<std::string> storage_from_yaml(const YAML::Node& root) {
  if (!root.IsMap()) return Status::error("not a valid OpenCV FileStorage file (not a map)");
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  for (const char* key : kMatrixKeys) {
    const YAML::Node n = root[key];
    if (!n || n.IsNull()) continue;
    auto m = yaml_matrix(n, key);
    if (!m) return m.status();
    out << key << *m;
  }
  for (const char* key : {"image_width", "image_height"}) {
    const YAML::Node n = root[key];
    if (!n) continue;
    int v = 0;
    STEREOMAP_RETURN_IF_ERROR(yaml_pixels(n, key, v));
    out << key << v;
  }
  for (const char* key : {"imageSize", "image_size"}) {
    const YAML::Node n = root[key];
    if (!n) continue;
    if (!n.IsSequence() || n.size() != 2) {
      return Status::error(std::string(key) + ": must be [width, height]");
    }
    int w = 0, h = 0;
    STEREOMAP_RETURN_IF_ERROR(yaml_pixels(n[0], std::string(key) + "[0]", w));
    STEREOMAP_RETURN_IF_ERROR(yaml_pixels(n[1], std::string(key) + "[1]", h));
    out << key << cv::Size(w, h);
  }
  if (const YAML::Node n = root["T_unit"]) {
    const std::string unit = n.IsScalar() ? n.Scalar() : std::string();
    if (unit != "mm" && unit != "cm" && unit != "m") {
      const bool printable = unit.size() <= 16 &&
                             std::all_of(unit.begin(), unit.end(), [](char ch) {
                               return std::isprint(static_cast<unsigned char>(ch)) != 0;
                             });
      return Status::error("T_unit = '" + (printable ? unit : std::string("...")) +
                           "': must be mm, cm or m");
    }
    out << "T_unit" << unit;
  }
  return out.releaseAndGetString();
}

}  // namespace

Expected<stereo::Calibration> read_opencv_calibration(const fs::path& path,
                                                      const std::string& text) {
  auto fail = [&](const Status& st) -> Expected<stereo::Calibration> {
    return Status::error(path.string() + ": " + st.message());
  };
  // OpenCV 4.6's parser dereferences null on some broken files (a lone `<?xml version=`, found
  // by fuzz/calib_fuzzer) and reads memory as a C string: such files are refused before it.
  if (text.find('\0') != std::string::npos) {
    return fail(Status::error("not a valid OpenCV FileStorage file (a NUL byte: not text)"));
  }
  if (const std::size_t first = text.find_first_not_of(" \t\r\n");
      first != std::string::npos && text[first] == '<') {
    const std::size_t open = text.find("<opencv_storage>");
    const std::size_t close = text.rfind("</opencv_storage>");
    const std::size_t declaration_end = text.compare(first, 5, "<?xml") == 0
                                            ? text.find("?>", first)
                                            : first;
    if (declaration_end == std::string::npos || open == std::string::npos ||
        close == std::string::npos || open < declaration_end || close < open) {
      return fail(Status::error("not a valid OpenCV FileStorage file (XML without a complete "
                                "<opencv_storage>...</opencv_storage>)"));
    }
  }
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    return fail(Status::error("not a valid OpenCV FileStorage file (" + e.err + ")"));
  }
  if (!fs.isOpened()) return fail(Status::error("not a valid OpenCV FileStorage file"));
  stereo::Calibration c;
  double unit_mm = 1.0;
  Status st = read_into(fs, c, unit_mm);
  if (!st) return fail(st);
  st = rectification(c, unit_mm);
  if (!st) return fail(st);
  st = stereo::derive_rectified_geometry(c);
  if (!st) return fail(st);
  st = stereo::validate(c);
  if (!st) return fail(st);
  return c;
}

Expected<stereo::Calibration> read_opencv_calibration(const fs::path& path,
                                                      const YAML::Node& root) {
  auto text = storage_from_yaml(root);
  if (!text) return Status::error(path.string() + ": " + text.status().message());
  return read_opencv_calibration(path, *text);
}

}  // namespace stereomap::io
