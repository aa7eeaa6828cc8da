#include "stereomap/io/camera_info.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>
#include <system_error>

#include <yaml-cpp/yaml.h>

#include "stereomap/core/files.h"
#include "stereomap/io/calib_checks.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

// ROS gives lengths in metres (REP 103), so P's baseline term -fx·B is in px·m.
constexpr double kMmPerMetre = 1000.0;

// The distortion models whose coefficients OpenCV's pinhole remap understands in ROS's order
// (k1 k2 t1 t2 k3 [k4 k5 k6]); "equidistant" (fisheye) would be silently misread by it.
constexpr const char* kPlumbBob = "plumb_bob";
constexpr const char* kRational = "rational_polynomial";

// One camera's file, checked on its own.
struct CameraInfo {
  std::string file;  ///< the path as given, for messages
  int width = 0, height = 0;
  std::string distortion_model;
  cv::Mat K, D, R, P;  ///< 3×3, 1×N (may be empty), 3×3, 3×4; P as in the file (metres)
};

Expected<int> read_int(const YAML::Node& root, const char* key) {
  const YAML::Node n = root[key];
  if (!n) return Status::error(std::string(key) + ": missing");
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    return Status::error(std::string(key) + ": must be an integer");
  }
}

// A ROS matrix: {rows, cols, data: [row-major numbers]}. `cols` = 0 accepts any column count
// (the distortion coefficients), and then an empty data list gives an empty matrix.
Expected<cv::Mat> read_matrix(const YAML::Node& root, const char* key, int rows, int cols) {
  const YAML::Node n = root[key];
  const std::string name = key;
  if (!n) return Status::error(name + ": missing");
  if (!n.IsMap() || !n["data"] || !n["data"].IsSequence()) {
    return Status::error(name + ": must be a mapping with rows, cols and a data list");
  }
  auto r = read_int(n, "rows");
  if (!r) return r.status().with_context(name);
  auto c = read_int(n, "cols");
  if (!c) return c.status().with_context(name);
  const YAML::Node data = n["data"];
  const int count = static_cast<int>(data.size());
  if (cols == 0 && count == 0) return cv::Mat();
  if (*r != rows || (cols != 0 && *c != cols)) {
    return Status::error(name + ": must be " + std::to_string(rows) + "x" +
                         (cols == 0 ? std::string("N") : std::to_string(cols)) + ", is " +
                         std::to_string(*r) + "x" + std::to_string(*c));
  }
  if (count != *r * *c) {
    return Status::error(name + ".data: must have rows·cols = " + std::to_string(*r * *c) +
                         " numbers, has " + std::to_string(count));
  }
  cv::Mat m(*r, *c, CV_64F);
  for (int i = 0; i < count; ++i) {
    try {
      m.at<double>(i / *c, i % *c) = data[i].as<double>();
    } catch (const YAML::Exception&) {
      return Status::error(name + ".data[" + std::to_string(i) + "]: not a number");
    }
  }
  return m;
}

bool all_zero(const cv::Mat& m) { return m.empty() || cv::countNonZero(m != 0) == 0; }

// A rectified camera's projection [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0]; Tx and Ty are the
// pair's business and are checked there.
Status check_projection(const cv::Mat& p) {
  const bool ok = p.at<double>(0, 0) > 0 && p.at<double>(0, 1) == 0 && p.at<double>(1, 0) == 0 &&
                  p.at<double>(1, 1) > 0 && p.at<double>(2, 0) == 0 &&
                  p.at<double>(2, 1) == 0 && p.at<double>(2, 2) == 1 && p.at<double>(2, 3) == 0;
  if (!ok) {
    return Status::error(
        "projection_matrix: not a rectified projection [fx 0 cx Tx; 0 fy cy Ty; 0 0 1 0] with "
        "fx, fy > 0");
  }
  return Status::ok();
}

Status read_fields(const YAML::Node& root, CameraInfo& cam) {
  auto w = read_int(root, "image_width");
  if (!w) return w.status();
  auto h = read_int(root, "image_height");
  if (!h) return h.status();
  cam.width = *w;
  cam.height = *h;
  struct MatField { const char* key; cv::Mat* m; int rows, cols; };
  for (MatField f : {MatField{"camera_matrix", &cam.K, 3, 3},
                     {"distortion_coefficients", &cam.D, 1, 0},
                     {"rectification_matrix", &cam.R, 3, 3},
                     {"projection_matrix", &cam.P, 3, 4}}) {
    auto m = read_matrix(root, f.key, f.rows, f.cols);
    if (!m) return m.status();
    *f.m = *m;
  }
  if (const YAML::Node model = root["distortion_model"]) {
    try {
      cam.distortion_model = model.as<std::string>();
    } catch (const YAML::Exception&) {
      return Status::error("distortion_model: must be a string");
    }
  }
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(cam.K, 3, 3, "camera_matrix"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_camera_matrix(cam.K, "camera_matrix"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_distortion(cam.D, "distortion_coefficients"));
  // Zero coefficients distort nothing in any model, so only then may the model be anything.
  if (!all_zero(cam.D) && cam.distortion_model != kPlumbBob &&
      cam.distortion_model != kRational) {
    return Status::error("distortion_model = '" + cam.distortion_model +
                         "': not supported; stereomap rectifies plumb_bob and "
                         "rational_polynomial (OpenCV's pinhole model)");
  }
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(cam.R, 3, 3, "rectification_matrix"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_rotation(cam.R, "rectification_matrix"));
  STEREOMAP_RETURN_IF_ERROR(detail::check_mat(cam.P, 3, 4, "projection_matrix"));
  return check_projection(cam.P);
}

Expected<CameraInfo> read_camera_info(const fs::path& path) {
  auto text = read_file(path, kMaxSettingsFileBytes, "a calibration");
  if (!text) return text.status();
  auto parsed = detail::parse_yaml(path, *text);
  if (!parsed) return parsed.status();
  const YAML::Node& root = *parsed;
  if (!root.IsMap()) return Status::error(path.string() + ": must be a YAML mapping");
  CameraInfo cam;
  cam.file = path.string();
  STEREOMAP_RETURN_IF_ERROR(read_fields(root, cam).with_context(cam.file));
  return cam;
}

std::string number(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

// The checks that need both files; each names the file and the field a user would look at.
Status check_pair(const CameraInfo& l, const CameraInfo& r) {
  if (l.width != r.width || l.height != r.height) {
    return Status::error(l.file + ", " + r.file + ": image_width/image_height differ (" +
                         std::to_string(l.width) + "x" + std::to_string(l.height) + " and " +
                         std::to_string(r.width) + "x" + std::to_string(r.height) +
                         "): both cameras must have the same image size");
  }
  const double left_tx = l.P.at<double>(0, 3), right_tx = r.P.at<double>(0, 3);
  if (left_tx != 0) {
    return Status::error(l.file + ": projection_matrix[0][3] = " + number(left_tx) +
                         ": must be 0 for the left camera; are left and right swapped?");
  }
  if (right_tx == 0) {
    return Status::error(r.file + ": projection_matrix[0][3] = 0: no baseline; the right "
                         "camera's P must hold -fx·B (is this a monocular calibration?)");
  }
  if (right_tx > 0) {
    const double b_mm = -right_tx / r.P.at<double>(0, 0) * kMmPerMetre;
    return Status::error(r.file + ": projection_matrix[0][3] = " + number(right_tx) +
                         ": the baseline comes out negative (" + number(b_mm) +
                         " mm); are left and right swapped?");
  }
  for (const CameraInfo* cam : {&l, &r}) {
    if (cam->P.at<double>(1, 3) != 0) {
      return Status::error(cam->file + ": projection_matrix[1][3] = " +
                           number(cam->P.at<double>(1, 3)) +
                           ": must be 0; stereomap needs the cameras side by side");
    }
  }
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 3; ++col) {
      const double a = l.P.at<double>(row, col), b = r.P.at<double>(row, col);
      if (std::abs(a - b) > 1e-6 * std::max(1.0, std::abs(a))) {
        return Status::error(r.file + ": projection_matrix[" + std::to_string(row) + "][" +
                             std::to_string(col) + "] = " + number(b) + " differs from " +
                             l.file + "'s " + number(a) +
                             ": both must share one camera matrix (zero disparity at infinity)");
      }
    }
  return Status::ok();
}

// True when remapping with this camera's model would leave every pixel where it is.
bool needs_no_remap(const CameraInfo& cam) {
  const cv::Mat p33 = cam.P.colRange(0, 3);
  const double scale = std::max(1.0, cv::norm(cam.K, cv::NORM_INF));
  return all_zero(cam.D) &&
         cv::norm(cam.R - cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF) <= 1e-9 &&
         cv::norm(cam.K - p33, cv::NORM_INF) <= 1e-9 * scale;
}

// P with its translation column converted from metres to our millimetres.
cv::Mat projection_mm(const cv::Mat& p) {
  cv::Mat out = p.clone();
  out.col(3) *= kMmPerMetre;
  return out;
}

stereo::Calibration assemble(const CameraInfo& l, const CameraInfo& r) {
  stereo::Calibration c;
  c.image_width = l.width;
  c.image_height = l.height;
  c.rectified_intrinsics = {l.P.at<double>(0, 0), l.P.at<double>(1, 1), l.P.at<double>(0, 2),
                            l.P.at<double>(1, 2), l.width, l.height};
  c.baseline_mm = -r.P.at<double>(0, 3) / r.P.at<double>(0, 0) * kMmPerMetre;
  c.rectified = needs_no_remap(l) && needs_no_remap(r);
  if (c.rectified) return c;
  c.K1 = l.K.clone();
  c.D1 = l.D.clone();
  c.R1 = l.R.clone();
  c.P1 = projection_mm(l.P);
  c.K2 = r.K.clone();
  c.D2 = r.D.clone();
  c.R2 = r.R.clone();
  c.P2 = projection_mm(r.P);
  // The rectified cameras differ by (-B, 0, 0): R2·x_right = R1·x_left + (-B, 0, 0), so
  // x_right = R2ᵀR1·x_left + R2ᵀ(-B, 0, 0), which is stereoCalibrate's R and T.
  c.R = r.R.t() * l.R;
  c.T = r.R.t() * (cv::Mat_<double>(3, 1) << -c.baseline_mm, 0, 0);
  return c;
}

// Case-insensitive search for the last "left".
std::size_t find_last_left(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return lower.rfind("left");
}

// "right" spelled in the case of the "left" it replaces, letter by letter where they line up
// and the last letter's case for the fifth.
std::string right_in_case_of(const std::string& left_word) {
  std::string out = "right";
  for (std::size_t i = 0; i < out.size(); ++i) {
    const unsigned char model = left_word[std::min(i, left_word.size() - 1)];
    if (std::isupper(model)) out[i] = static_cast<char>(std::toupper(out[i]));
  }
  return out;
}

// ROS camera_info matrix node, in the layout camera_calibration_parsers writes.
YAML::Node matrix_node(const cv::Mat& m) {
  YAML::Node n;
  n["rows"] = m.rows;
  n["cols"] = m.cols;
  YAML::Node data(YAML::NodeType::Sequence);
  data.SetStyle(YAML::EmitterStyle::Flow);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) data.push_back(m.at<double>(r, c));
  n["data"] = data;
  return n;
}

// D as a ROS model: plumb_bob has exactly 5 coefficients (fewer are padded with zeros, which
// is what OpenCV assumes of a shorter list), rational_polynomial 8.
Expected<std::pair<std::string, cv::Mat>> ros_distortion(const cv::Mat& d, const char* name) {
  const int n = d.empty() ? 0 : static_cast<int>(d.total());
  if (n <= 5) {
    cv::Mat out = cv::Mat::zeros(1, 5, CV_64F);
    for (int i = 0; i < n; ++i) out.at<double>(0, i) = d.at<double>(0, i);
    return std::pair{std::string(kPlumbBob), out};
  }
  if (n == 8) return std::pair{std::string(kRational), d.clone()};
  return Status::error(std::string(name) + ": has " + std::to_string(n) +
                       " coefficients; ROS camera_info has no model for them (plumb_bob 5, "
                       "rational_polynomial 8)");
}

Status write_one(const fs::path& path, const std::string& side, const stereo::Calibration& c,
                 const cv::Mat& k, const std::pair<std::string, cv::Mat>& d, const cv::Mat& r,
                 const cv::Mat& p_mm) {
  cv::Mat p = p_mm.clone();
  p.col(3) /= kMmPerMetre;
  YAML::Node root;
  root["image_width"] = c.image_width;
  root["image_height"] = c.image_height;
  root["camera_name"] = side;
  root["camera_matrix"] = matrix_node(k);
  root["distortion_model"] = d.first;
  root["distortion_coefficients"] = matrix_node(d.second);
  root["rectification_matrix"] = matrix_node(r);
  root["projection_matrix"] = matrix_node(p);
  // yaml-cpp turns each double into text when it enters the node, with round-trip precision.
  YAML::Emitter out;
  out << root;
  std::string text = "# ROS camera_info (" + side +
                     " camera) written by stereomap; format: docs/formats.md#ros-camera_info\n";
  text += out.c_str();
  text += "\n";
  return write_file_atomically(path, text);
}

}  // namespace

Expected<fs::path> camera_info_partner(const fs::path& left) {
  const std::string name = left.filename().string();
  const std::size_t at = find_last_left(name);
  if (at == std::string::npos) {
    return Status::error(left.string() +
                         ": a ROS camera_info file whose name has no 'left': give the left "
                         "camera's file, named with 'left' (left.yaml, cam_left.yaml); the "
                         "right one is the same name with 'right' for 'left', in the same folder");
  }
  const std::string partner =
      name.substr(0, at) + right_in_case_of(name.substr(at, 4)) + name.substr(at + 4);
  return left.parent_path() / partner;
}

Expected<stereo::Calibration> read_camera_info_pair(const fs::path& left) {
  auto right_path = camera_info_partner(left);
  if (!right_path) return right_path.status();
  auto l = read_camera_info(left);
  if (!l) return l.status();
  std::error_code ec;
  if (!fs::exists(*right_path, ec)) {
    return Status::error(right_path->string() + ": no such file (the right camera's file for " +
                         left.string() + ": the same name with 'right' for 'left')");
  }
  auto r = read_camera_info(*right_path);
  if (!r) return r.status();
  STEREOMAP_RETURN_IF_ERROR(check_pair(*l, *r));
  stereo::Calibration c = assemble(*l, *r);
  STEREOMAP_RETURN_IF_ERROR(stereo::validate(c).with_context(l->file + ", " + r->file));
  return c;
}

Status write_camera_info_pair(const fs::path& dir, const stereo::Calibration& c) {
  STEREOMAP_RETURN_IF_ERROR(stereo::validate(c).with_context(dir.string()));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::error(dir.string() + ": cannot create the folder: " + ec.message());
  if (c.rectified) {
    // Already rectified images: K is P's camera matrix, no distortion, no rotation, which is
    // exactly what the reader takes for `rectified`.
    const Intrinsics& in = c.rectified_intrinsics;
    const cv::Mat k = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
    cv::Mat p1 = cv::Mat::zeros(3, 4, CV_64F);
    k.copyTo(p1.colRange(0, 3));
    cv::Mat p2 = p1.clone();
    p2.at<double>(0, 3) = -in.fx * c.baseline_mm;
    const auto none = std::pair{std::string(kPlumbBob), cv::Mat(cv::Mat::zeros(1, 5, CV_64F))};
    const cv::Mat eye = cv::Mat::eye(3, 3, CV_64F);
    STEREOMAP_RETURN_IF_ERROR(write_one(dir / "left.yaml", "left", c, k, none, eye, p1));
    return write_one(dir / "right.yaml", "right", c, k, none, eye, p2);
  }
  auto d1 = ros_distortion(c.D1, "D1");
  if (!d1) return d1.status().with_context(dir.string());
  auto d2 = ros_distortion(c.D2, "D2");
  if (!d2) return d2.status().with_context(dir.string());
  STEREOMAP_RETURN_IF_ERROR(write_one(dir / "left.yaml", "left", c, c.K1, *d1, c.R1, c.P1));
  return write_one(dir / "right.yaml", "right", c, c.K2, *d2, c.R2, c.P2);
}

}  // namespace stereomap::io
