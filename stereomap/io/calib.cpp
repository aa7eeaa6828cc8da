#include "stereomap/io/calib.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "stereomap/core/files.h"
#include "stereomap/io/calib_checks.h"
#include "stereomap/io/camera_info.h"
#include "stereomap/io/opencv_calib.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "stereomap-calib/1";

using detail::check_camera_matrix;
using detail::check_distortion;
using detail::check_mat;
using detail::check_rotation;
using detail::finite_positive;

// What stereomap's matchers assume of a rectified pair: one camera matrix for both (rows
// aligned, equal cx so disparity is x_left - x_right), the right camera on the left one's +x.
Status check_rectified_projections(const cv::Mat& p1, const cv::Mat& p2) {
  const auto near = [](double a, double b) {
    return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
  };
  const bool left_ok = p1.at<double>(0, 0) > 0 && p1.at<double>(1, 1) > 0 &&
                       p1.at<double>(0, 3) == 0 && p1.at<double>(1, 3) == 0 &&
                       p1.at<double>(2, 2) == 1 && p1.at<double>(2, 3) == 0;
  if (!left_ok) {
    return Status::error("P1: not a rectified left projection [fx 0 cx 0; 0 fy cy 0; 0 0 1 0]");
  }
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col)
      if (!near(p2.at<double>(r, col), p1.at<double>(r, col))) {
        return Status::error("P2: its camera matrix differs from P1's (P2[" + std::to_string(r) +
                             "][" + std::to_string(col) + "] = " +
                             std::to_string(p2.at<double>(r, col)) +
                             "); rectify with zero disparity at infinity and side by side");
      }
  if (p2.at<double>(1, 3) != 0 || p2.at<double>(2, 3) != 0) {
    return Status::error("P2: the cameras are not side by side (P2[1][3] and P2[2][3] must be 0)");
  }
  if (!(p2.at<double>(0, 3) < 0)) {
    return Status::error("P2[0][3] = " + std::to_string(p2.at<double>(0, 3)) +
                         ": must be < 0 (-f * baseline); are left and right swapped?");
  }
  return Status::ok();
}

YAML::Node mat_node(const cv::Mat& m) {
  YAML::Node n(YAML::NodeType::Sequence);
  n.SetStyle(YAML::EmitterStyle::Flow);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) n.push_back(m.at<double>(r, c));
  return n;
}

// Reads a row-major list of rows*cols numbers (cols = 0: any length, one row).
Expected<cv::Mat> read_mat(const YAML::Node& parent, const char* key, int rows, int cols) {
  const YAML::Node n = parent[key];
  if (!n) return cv::Mat();
  if (!n.IsSequence()) return Status::error(std::string(key) + ": must be a list of numbers");
  const int count = static_cast<int>(n.size());
  if (cols == 0) {
    rows = 1;
    cols = count;
  }
  if (count != rows * cols) {
    return Status::error(std::string(key) + ": must have " + std::to_string(rows * cols) +
                         " numbers, has " + std::to_string(count));
  }
  cv::Mat m(rows, cols, CV_64F);
  for (int i = 0; i < count; ++i) {
    try {
      m.at<double>(i / cols, i % cols) = n[i].as<double>();
    } catch (const YAML::Exception&) {
      return Status::error(std::string(key) + "[" + std::to_string(i) + "]: not a number");
    }
  }
  return m;
}

template <typename T>
Expected<T> required(const YAML::Node& parent, const std::string& key) {
  const YAML::Node n = parent[key];
  if (!n) return Status::error(key + ": missing");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    return Status::error(key + ": has the wrong type");
  }
}

}  // namespace

Status validate(const Calibration& c) {
  if (c.image_width <= 0 || c.image_height <= 0 || c.image_width > 20000 ||
      c.image_height > 20000) {
    return Status::error("image_width/image_height = " + std::to_string(c.image_width) + "x" +
                         std::to_string(c.image_height) + ": must be in [1, 20000]");
  }
  const Intrinsics& in = c.rectified_intrinsics;
  if (!finite_positive(in.fx) || !finite_positive(in.fy)) {
    return Status::error("fx/fy: must be positive focal lengths in pixels");
  }
  if (!std::isfinite(in.cx) || !std::isfinite(in.cy)) {
    return Status::error("cx/cy: must be finite");
  }
  if (!finite_positive(c.baseline_mm)) {
    return Status::error("baseline_mm = " + std::to_string(c.baseline_mm) + ": must be > 0");
  }
  if (!c.rectified) {
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.K1, 3, 3, "K1"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.K2, 3, 3, "K2"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.R, 3, 3, "R"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.T, 3, 1, "T"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.R1, 3, 3, "R1"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.R2, 3, 3, "R2"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.P1, 3, 4, "P1"));
    STEREOMAP_RETURN_IF_ERROR(check_mat(c.P2, 3, 4, "P2"));
    if (!c.Q.empty()) STEREOMAP_RETURN_IF_ERROR(check_mat(c.Q, 4, 4, "Q"));
    STEREOMAP_RETURN_IF_ERROR(check_camera_matrix(c.K1, "K1"));
    STEREOMAP_RETURN_IF_ERROR(check_camera_matrix(c.K2, "K2"));
    STEREOMAP_RETURN_IF_ERROR(check_distortion(c.D1, "D1"));
    STEREOMAP_RETURN_IF_ERROR(check_distortion(c.D2, "D2"));
    STEREOMAP_RETURN_IF_ERROR(check_rotation(c.R, "R"));
    STEREOMAP_RETURN_IF_ERROR(check_rotation(c.R1, "R1"));
    STEREOMAP_RETURN_IF_ERROR(check_rotation(c.R2, "R2"));
    STEREOMAP_RETURN_IF_ERROR(check_rectified_projections(c.P1, c.P2));
    // The rectified geometry must agree with P1/P2 (a hand-edited file is caught here).
    const double fx = c.P1.at<double>(0, 0);
    const double b = -c.P2.at<double>(0, 3) / c.P2.at<double>(0, 0);
    const auto differs = [](double a, double ref) {
      return std::abs(a - ref) > 1e-6 * std::max(1.0, std::abs(ref));
    };
    if (differs(in.fx, fx) || differs(in.fy, c.P1.at<double>(1, 1)) ||
        differs(in.cx, c.P1.at<double>(0, 2)) || differs(in.cy, c.P1.at<double>(1, 2))) {
      return Status::error("fx/fy/cx/cy: disagree with P1");
    }
    if (std::abs(b - c.baseline_mm) > 1e-3) {
      return Status::error("baseline_mm = " + std::to_string(c.baseline_mm) +
                           ": disagrees with P2 (" + std::to_string(b) + ")");
    }
  }
  if (c.mount) {
    const Mount& m = *c.mount;
    for (double v : {m.yaw_rad, m.offset_x_mm, m.offset_y_mm, m.height_mm, m.tilt_rad}) {
      if (!std::isfinite(v)) return Status::error("mount: values must be finite");
    }
    if (m.height_mm < 0) return Status::error("mount.height_mm: must be >= 0");
  }
  return Status::ok();
}

Status derive_rectified_geometry(Calibration& c) {
  STEREOMAP_RETURN_IF_ERROR(check_mat(c.P1, 3, 4, "P1"));
  STEREOMAP_RETURN_IF_ERROR(check_mat(c.P2, 3, 4, "P2"));
  c.rectified_intrinsics.fx = c.P1.at<double>(0, 0);
  c.rectified_intrinsics.fy = c.P1.at<double>(1, 1);
  c.rectified_intrinsics.cx = c.P1.at<double>(0, 2);
  c.rectified_intrinsics.cy = c.P1.at<double>(1, 2);
  c.rectified_intrinsics.width = c.image_width;
  c.rectified_intrinsics.height = c.image_height;
  // P2 = [f 0 cx' f*Tx]: Tx is the right camera's x offset in the rectified frame (negative).
  c.baseline_mm = std::abs(c.P2.at<double>(0, 3) / c.P2.at<double>(0, 0));
  return Status::ok();
}

namespace {

// calib.yaml, already parsed into the mapping `root`.
Expected<Calibration> read_stereomap_calibration(const fs::path& path, const YAML::Node& root) {
  auto fail = [&](const Status& st) -> Expected<Calibration> {
    return Status::error(path.string() + ": " + st.message());
  };
  Calibration c;
  auto w = required<int>(root, "image_width");
  if (!w) return fail(w.status());
  auto h = required<int>(root, "image_height");
  if (!h) return fail(h.status());
  auto rect = required<bool>(root, "rectified");
  if (!rect) return fail(rect.status());
  c.image_width = *w;
  c.image_height = *h;
  c.rectified = *rect;
  struct MatField { const char* key; cv::Mat* m; int rows, cols; };
  for (MatField f : {MatField{"K1", &c.K1, 3, 3}, {"D1", &c.D1, 1, 0}, {"K2", &c.K2, 3, 3},
                     {"D2", &c.D2, 1, 0}, {"R", &c.R, 3, 3}, {"T", &c.T, 3, 1},
                     {"R1", &c.R1, 3, 3}, {"R2", &c.R2, 3, 3}, {"P1", &c.P1, 3, 4},
                     {"P2", &c.P2, 3, 4}, {"Q", &c.Q, 4, 4}}) {
    auto m = read_mat(root, f.key, f.rows, f.cols);
    if (!m) return fail(m.status());
    *f.m = *m;
  }
  if (c.rectified || !root["P1"]) {
    for (const char* key : {"fx", "fy", "cx", "cy", "baseline_mm"}) {
      if (!root[key]) return fail(Status::error(std::string(key) + ": missing"));
    }
  }
  if (root["fx"]) {
    for (auto [key, dst] : {std::pair{"fx", &c.rectified_intrinsics.fx},
                            {"fy", &c.rectified_intrinsics.fy},
                            {"cx", &c.rectified_intrinsics.cx},
                            {"cy", &c.rectified_intrinsics.cy}, {"baseline_mm", &c.baseline_mm}}) {
      auto v = required<double>(root, key);
      if (!v) return fail(v.status());
      *dst = *v;
    }
  } else {
    Status st = derive_rectified_geometry(c);
    if (!st) return fail(st);
  }
  c.rectified_intrinsics.width = c.image_width;
  c.rectified_intrinsics.height = c.image_height;
  if (root["rms_px"]) {
    auto v = required<double>(root, "rms_px");
    if (!v) return fail(v.status());
    c.rms_px = *v;
  }
  if (const YAML::Node m = root["mount"]) {
    if (!m.IsMap()) return fail(Status::error("mount: must be a mapping"));
    Mount mount;
    auto get = [&](const char* key, double& dst, double scale) -> Status {
      if (!m[key]) return Status::ok();  // each mount field defaults to 0
      try {
        dst = m[key].as<double>() * scale;
      } catch (const YAML::Exception&) {
        return Status::error(std::string("mount.") + key + ": not a number");
      }
      return Status::ok();
    };
    for (Status st : {get("yaw_deg", mount.yaw_rad, kPi / 180), get("offset_x_mm", mount.offset_x_mm, 1),
                      get("offset_y_mm", mount.offset_y_mm, 1), get("height_mm", mount.height_mm, 1),
                      get("tilt_deg", mount.tilt_rad, kPi / 180)}) {
      if (!st) return fail(st);
    }
    c.mount = mount;
  }
  Status st = validate(c);
  if (!st) return fail(st);
  return c;
}

enum class CalibFormat { kStereomap, kCameraInfo, kOpenCv, kUnknown };

// Each format by the keys only it has: ours always has `rectified` (and writes `format`), a
// camera_info file camera_matrix with projection_matrix (OpenCV's single-camera sample writes a
// camera_matrix too, but no projection), OpenCV stereo storage M1.
CalibFormat format_of(const YAML::Node& root) {
  if (!root.IsMap()) return CalibFormat::kUnknown;
  if (root["rectified"] || root["format"]) return CalibFormat::kStereomap;
  if (root["camera_matrix"] && root["projection_matrix"]) return CalibFormat::kCameraInfo;
  if (root["M1"]) return CalibFormat::kOpenCv;
  return CalibFormat::kUnknown;
}

}  // namespace

Expected<Calibration> read_calibration(const fs::path& path) {
  auto text = read_file(path, kMaxSettingsFileBytes, "a calibration");
  if (!text) return text.status();
  // XML can only be cv::FileStorage's (yaml-cpp would take it for one long string).
  const std::size_t first = text->find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (*text)[first] == '<') {
    return read_opencv_calibration(path, *text);
  }
  auto parsed = detail::parse_yaml(path, *text);
  if (!parsed) return parsed.status();
  const YAML::Node& root = *parsed;
  switch (format_of(root)) {
    case CalibFormat::kStereomap: return read_stereomap_calibration(path, root);
    case CalibFormat::kCameraInfo: return read_camera_info_pair(path);
    case CalibFormat::kOpenCv: return read_opencv_calibration(path, root);
    case CalibFormat::kUnknown: break;
  }
  return Status::error(path.string() +
                       ": not a calibration in any format stereomap reads (tried stereomap "
                       "calib.yaml: no 'rectified'; ROS camera_info: no 'camera_matrix' and "
                       "'projection_matrix'; OpenCV stereo FileStorage: no 'M1'); see "
                       "docs/formats.md#calibration-formats");
}

Status write_calibration(const fs::path& path, const Calibration& c) {
  STEREOMAP_RETURN_IF_ERROR(validate(c).with_context(path.string()));
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  YAML::Node root;
  root["format"] = kFormat;
  root["image_width"] = c.image_width;
  root["image_height"] = c.image_height;
  root["rectified"] = c.rectified;
  root["fx"] = c.rectified_intrinsics.fx;
  root["fy"] = c.rectified_intrinsics.fy;
  root["cx"] = c.rectified_intrinsics.cx;
  root["cy"] = c.rectified_intrinsics.cy;
  root["baseline_mm"] = c.baseline_mm;
  if (c.rms_px >= 0) root["rms_px"] = c.rms_px;
  struct MatField { const char* key; const cv::Mat* m; };
  for (MatField f : {MatField{"K1", &c.K1}, {"D1", &c.D1}, {"K2", &c.K2}, {"D2", &c.D2},
                     {"R", &c.R}, {"T", &c.T}, {"R1", &c.R1}, {"R2", &c.R2}, {"P1", &c.P1},
                     {"P2", &c.P2}, {"Q", &c.Q}}) {
    if (!f.m->empty()) {
      cv::Mat d;
      f.m->convertTo(d, CV_64F);
      root[f.key] = mat_node(d);
    }
  }
  if (c.mount) {
    YAML::Node m;
    m["yaw_deg"] = rad_to_deg(c.mount->yaw_rad);
    m["offset_x_mm"] = c.mount->offset_x_mm;
    m["offset_y_mm"] = c.mount->offset_y_mm;
    m["height_mm"] = c.mount->height_mm;
    m["tilt_deg"] = rad_to_deg(c.mount->tilt_rad);
    root["mount"] = m;
  }
  out << root;
  std::string text = "# stereomap calibration; format: docs/formats.md#calibyaml\n";
  text += out.c_str();
  text += "\n";
  return write_file_atomically(path, text);
}

}  // namespace stereomap::io
