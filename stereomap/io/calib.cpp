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

namespace {

// calib.yaml, already parsed into the mapping `root`.
Expected<stereo::Calibration> read_stereomap_calibration(const fs::path& path,
                                                         const YAML::Node& root) {
  auto fail = [&](const Status& st) -> Expected<stereo::Calibration> {
    return Status::error(path.string() + ": " + st.message());
  };
  stereo::Calibration c;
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
    Status st = stereo::derive_rectified_geometry(c);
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
  Status st = stereo::validate(c);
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

Expected<stereo::Calibration> read_calibration(const fs::path& path) {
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

Status write_calibration(const fs::path& path, const stereo::Calibration& c) {
  STEREOMAP_RETURN_IF_ERROR(stereo::validate(c).with_context(path.string()));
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
