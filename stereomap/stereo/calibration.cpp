#include "stereomap/stereo/calibration.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stereomap::stereo {

namespace {

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

bool all_finite(const cv::Mat& m) { return cv::checkRange(m); }

// OpenCV's flags for the model: the same flags go to both the per-camera and the joint solve,
// so the joint solve refines exactly the coefficients the per-camera solve estimated.
int model_flags(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRadial2: return cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
    case DistortionModel::kBrown4: return cv::CALIB_FIX_K3;
    case DistortionModel::kBrown5: return 0;
    case DistortionModel::kRational8: return cv::CALIB_RATIONAL_MODEL;
  }
  return 0;
}

// The model's coefficient count. OpenCV may return more (14 for the rational model, the extra
// ones fixed at 0); calib.yaml keeps exactly the fitted ones.
int coefficient_count(DistortionModel model) {
  return model == DistortionModel::kRational8 ? 8 : 5;
}

cv::Mat as_model_row(const cv::Mat& d, DistortionModel model) {
  cv::Mat row = d.reshape(1, 1);
  return row.colRange(0, std::min(row.cols, coefficient_count(model))).clone();
}

Expected<cv::Mat> to_gray(const cv::Mat& image, const char* side) {
  if (image.empty()) return Status::error(std::string(side) + " image: empty");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return Status::error(std::string(side) + " image: must be 8-bit gray or BGR");
  }
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// cv::findChessboardCorners, then cv::cornerSubPix. False when the board is not found.
bool find_corners(const cv::Mat& gray, const StereoCalibrationOptions& o,
                  std::vector<cv::Point2f>& corners) {
  const cv::Size pattern(o.board.inner_columns, o.board.inner_rows);
  // Adaptive threshold + normalisation cope with uneven light on a printed board; the fast
  // check rejects images without a board before the expensive quad search.
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE |
                    cv::CALIB_CB_FAST_CHECK;
  if (!cv::findChessboardCorners(gray, pattern, corners, flags)) {
    corners.clear();
    return false;
  }
  const cv::TermCriteria stop(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-3);
  cv::cornerSubPix(gray, corners, cv::Size(o.corner_window_px, o.corner_window_px),
                   cv::Size(-1, -1), stop);
  return true;
}

// A distortion model fitted to corners that do not reach the image's edges can bend wildly
// beyond them; stereoRectify, which fits the rectified view to the undistorted image border,
// then returns an absurd camera (seen with rational8 on the opencv-doc pairs: f = 5954 px for
// raw f = 533 px, principal point far outside the image). Such a calibration would be written
// and then silently produce useless images, so it is an error here.
Status check_rectified_camera(const Calibration& c) {
  const Intrinsics& in = c.rectified_intrinsics;
  const double raw_f = 0.25 * (c.K1.at<double>(0, 0) + c.K1.at<double>(1, 1) +
                               c.K2.at<double>(0, 0) + c.K2.at<double>(1, 1));
  const bool centre_inside = in.cx >= 0 && in.cx <= c.image_width && in.cy >= 0 &&
                             in.cy <= c.image_height;
  const double ratio = in.fx / raw_f;
  if (!std::isfinite(ratio) || ratio < 0.2 || ratio > 5.0 || !centre_inside) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "rectification is degenerate (rectified f = %.1f px, cx = %.1f, cy = %.1f; "
                  "raw f = %.1f px): ",
                  in.fx, in.cx, in.cy, raw_f);
    return Status::error(std::string(buf) +
                         "the distortion model bends too far beyond the board's corners; use a "
                         "simpler distortion model or views that reach the image corners");
  }
  return Status::ok();
}

}  // namespace

Status validate(const ChessboardOptions& b) {
  for (auto [name, v] : {std::pair{"board.inner_columns", b.inner_columns},
                         std::pair{"board.inner_rows", b.inner_rows}}) {
    if (v < 2 || v > 64) {
      return Status::error(std::string(name) + " = " + std::to_string(v) + ": must be in [2, 64]");
    }
  }
  if (b.inner_columns == b.inner_rows) {
    // A square grid looks the same turned by 90 degrees, so the corner order (and with it the
    // board's pose) is ambiguous between the two cameras.
    return Status::error("board = " + std::to_string(b.inner_columns) + "x" +
                         std::to_string(b.inner_rows) +
                         ": columns and rows must differ (a square grid's orientation is "
                         "ambiguous)");
  }
  if (!std::isfinite(b.square_mm) || b.square_mm <= 0 || b.square_mm > 10000) {
    return Status::error("board.square_mm = " + std::to_string(b.square_mm) +
                         ": must be in (0, 10000]");
  }
  return Status::ok();
}

Status parse_board_size(std::string_view text, ChessboardOptions& board) {
  const auto bad = [&] {
    return Status::error("board size '" + std::string(text) +
                         "': expected COLSxROWS counts of inner corners, e.g. 9x6");
  };
  const std::size_t x = text.find_first_of("xX");
  if (x == std::string_view::npos || x == 0 || x + 1 == text.size()) return bad();
  // Digits only: from_chars alone would take a sign.
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (i != x && (text[i] < '0' || text[i] > '9')) return bad();
  }
  int cols = 0, rows = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  auto c = std::from_chars(begin, begin + x, cols);
  if (c.ec != std::errc() || c.ptr != begin + x) return bad();
  auto r = std::from_chars(begin + x + 1, end, rows);
  if (r.ec != std::errc() || r.ptr != end) return bad();
  ChessboardOptions parsed = board;
  parsed.inner_columns = cols;
  parsed.inner_rows = rows;
  ChessboardOptions counts_only = parsed;
  counts_only.square_mm = 1.0;  // only the counts are parsed here; the size is checked later
  if (Status st = validate(counts_only); !st) {
    return Status::error("board size '" + std::string(text) + "': " + st.message());
  }
  board = parsed;
  return Status::ok();
}

std::string_view to_string(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRadial2: return "radial2";
    case DistortionModel::kBrown4: return "brown4";
    case DistortionModel::kBrown5: return "brown5";
    case DistortionModel::kRational8: return "rational8";
  }
  return "?";
}

Expected<DistortionModel> parse_distortion_model(std::string_view text) {
  for (DistortionModel m : {DistortionModel::kRadial2, DistortionModel::kBrown4,
                            DistortionModel::kBrown5, DistortionModel::kRational8}) {
    if (text == to_string(m)) return m;
  }
  return Status::error("distortion model '" + std::string(text) +
                       "': must be one of radial2, brown4, brown5, rational8");
}

Status validate(const StereoCalibrationOptions& o) {
  STEREOMAP_RETURN_IF_ERROR(validate(o.board));
  if (o.corner_window_px < 2 || o.corner_window_px > 30) {
    return Status::error("corner_window_px = " + std::to_string(o.corner_window_px) +
                         ": must be in [2, 30]");
  }
  if (o.min_views < 5 || o.min_views > 10000) {
    return Status::error("min_views = " + std::to_string(o.min_views) +
                         ": must be in [5, 10000]");
  }
  if (!(o.alpha >= 0.0 && o.alpha <= 1.0)) {
    return Status::error("alpha = " + std::to_string(o.alpha) + ": must be in [0, 1]");
  }
  return Status::ok();
}

std::string_view to_string(ViewStatus status) {
  switch (status) {
    case ViewStatus::kUsable: return "usable";
    case ViewStatus::kLeftNotFound: return "board not found in the left image";
    case ViewStatus::kRightNotFound: return "board not found in the right image";
    case ViewStatus::kBothNotFound: return "board not found in either image";
  }
  return "?";
}

std::vector<cv::Point3f> board_points(const ChessboardOptions& board) {
  std::vector<cv::Point3f> pts;
  pts.reserve(static_cast<std::size_t>(board.inner_columns * board.inner_rows));
  const auto s = static_cast<float>(board.square_mm);
  // The detector lists corners row by row, each row left to right.
  for (int r = 0; r < board.inner_rows; ++r)
    for (int c = 0; c < board.inner_columns; ++c)
      pts.emplace_back(static_cast<float>(c) * s, static_cast<float>(r) * s, 0.0f);
  return pts;
}

Expected<ViewCorners> detect_view(std::string name, const cv::Mat& left, const cv::Mat& right,
                                  const StereoCalibrationOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  auto gl = to_gray(left, "left");
  if (!gl) return gl.status();
  auto gr = to_gray(right, "right");
  if (!gr) return gr.status();
  ViewCorners v;
  v.name = std::move(name);
  v.left_size = left.size();
  v.right_size = right.size();
  const bool found_left = find_corners(*gl, options, v.left);
  const bool found_right = find_corners(*gr, options, v.right);
  if (found_left && found_right) {
    v.status = ViewStatus::kUsable;
    // The detector may start at either end of the board (it is symmetric under a half turn).
    // The two cameras look at the board from nearly the same direction, so the first-to-last
    // corner vector points the same way in both images unless one list runs backwards; a
    // reversed list is the same grid read from the other end.
    const cv::Point2f dl = v.left.back() - v.left.front();
    const cv::Point2f dr = v.right.back() - v.right.front();
    if (dl.dot(dr) < 0) std::reverse(v.right.begin(), v.right.end());
  } else {
    v.status = found_left    ? ViewStatus::kRightNotFound
               : found_right ? ViewStatus::kLeftNotFound
                             : ViewStatus::kBothNotFound;
    v.left.clear();
    v.right.clear();
  }
  return v;
}

Expected<StereoCalibrationResult> calibrate_stereo(std::span<const ViewCorners> views,
                                                   const StereoCalibrationOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  if (views.empty()) return Status::error("no views given");

  // All images must share one size: the intrinsics are in pixels of that size.
  const cv::Size size = views.front().left_size;
  const std::string& first = views.front().name;
  if (size.width <= 0 || size.height <= 0) {
    return Status::error("view " + first + ": left image size " + size_text(size) +
                         " is empty");
  }
  const std::size_t corner_count =
      static_cast<std::size_t>(options.board.inner_columns * options.board.inner_rows);
  StereoCalibrationResult result;
  CalibrationReport& report = result.report;
  std::vector<const ViewCorners*> used;
  for (const ViewCorners& v : views) {
    for (auto [side, s] : {std::pair{"left", v.left_size}, std::pair{"right", v.right_size}}) {
      if (s != size) {
        return Status::error("view " + v.name + ": " + side + " image is " + size_text(s) +
                             ", but view " + first + "'s left image is " + size_text(size) +
                             " (all images must have one size)");
      }
    }
    if (!v.usable()) {
      report.rejected.emplace_back(v.name, v.status);
      continue;
    }
    if (v.left.size() != corner_count || v.right.size() != corner_count) {
      return Status::error("view " + v.name + ": " + std::to_string(v.left.size()) + " left and " +
                           std::to_string(v.right.size()) + " right corners, the " +
                           std::to_string(options.board.inner_columns) + "x" +
                           std::to_string(options.board.inner_rows) + " board has " +
                           std::to_string(corner_count));
    }
    used.push_back(&v);
  }
  if (static_cast<int>(used.size()) < options.min_views) {
    std::string msg = std::to_string(used.size()) + " usable views of " +
                      std::to_string(views.size()) + ", need at least " +
                      std::to_string(options.min_views);
    if (!report.rejected.empty()) {
      msg += "; rejected:";
      for (std::size_t i = 0; i < report.rejected.size(); ++i) {
        msg += (i ? ", " : " ") + report.rejected[i].first + " (" +
               std::string(to_string(report.rejected[i].second)) + ")";
      }
    }
    return Status::error(msg);
  }

  const std::vector<cv::Point3f> board = board_points(options.board);
  std::vector<std::vector<cv::Point3f>> object(used.size(), board);
  std::vector<std::vector<cv::Point2f>> left_pts, right_pts;
  for (const ViewCorners* v : used) {
    left_pts.push_back(v->left);
    right_pts.push_back(v->right);
  }

  const int flags = model_flags(options.distortion);
  const cv::TermCriteria stop(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-9);
  Calibration& c = result.calibration;
  c.image_width = size.width;
  c.image_height = size.height;
  c.rectified = false;
  cv::Mat E, F, per_view;
  try {
    // Each camera alone first: the joint problem has many more unknowns and, started from
    // scratch, can settle in a poor minimum; from good per-camera estimates it only refines.
    std::vector<cv::Mat> rvecs, tvecs;
    report.left_rms_px = cv::calibrateCamera(object, left_pts, size, c.K1, c.D1, rvecs, tvecs,
                                             flags, stop);
    report.right_rms_px = cv::calibrateCamera(object, right_pts, size, c.K2, c.D2, rvecs, tvecs,
                                              flags, stop);
    c.D1 = as_model_row(c.D1, options.distortion);
    c.D2 = as_model_row(c.D2, options.distortion);
    report.rms_px = cv::stereoCalibrate(object, left_pts, right_pts, c.K1, c.D1, c.K2, c.D2, size,
                                        c.R, c.T, E, F, per_view,
                                        flags | cv::CALIB_USE_INTRINSIC_GUESS, stop);
  } catch (const cv::Exception& e) {
    return Status::error(std::string("calibration failed: ") + e.what());
  }
  for (cv::Mat* m : {&c.K1, &c.D1, &c.K2, &c.D2, &c.R, &c.T}) {
    m->convertTo(*m, CV_64F);
    if (!all_finite(*m)) return Status::error("calibration failed: non-finite result");
  }
  if (!std::isfinite(report.rms_px)) return Status::error("calibration failed: RMS not finite");
  c.D1 = as_model_row(c.D1, options.distortion);
  c.D2 = as_model_row(c.D2, options.distortion);
  c.rms_px = report.rms_px;

  // T maps left-camera coordinates into the right camera's: a right camera on the left
  // camera's +x side has T.x < 0. Anything else cannot feed a left-to-right matcher.
  const double tx = c.T.at<double>(0), ty = c.T.at<double>(1);
  report.baseline_mm = cv::norm(c.T);
  if (std::abs(ty) > std::abs(tx)) {
    return Status::error("the cameras are stacked vertically (T = [" + std::to_string(tx) + ", " +
                         std::to_string(ty) +
                         ", ...] mm): stereomap needs a side-by-side rig");
  }
  if (tx > 0) {
    return Status::error("the right camera is to the left of the left camera (T.x = " +
                         std::to_string(tx) + " mm): swap the left and right images");
  }

  try {
    // Zero disparity at infinity: both rectified cameras share cx, so a matcher's disparity is
    // simply x_left - x_right and the rig is one set of intrinsics plus a baseline.
    cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, size, c.R, c.T, c.R1, c.R2, c.P1, c.P2, c.Q,
                      cv::CALIB_ZERO_DISPARITY, options.alpha, size);
  } catch (const cv::Exception& e) {
    return Status::error(std::string("rectification failed: ") + e.what());
  }
  STEREOMAP_RETURN_IF_ERROR(derive_rectified_geometry(c));
  STEREOMAP_RETURN_IF_ERROR(check_rectified_camera(c));
  STEREOMAP_RETURN_IF_ERROR(validate(c).with_context("calibration result"));

  // The rectification's own check: matching corners must land on the same row.
  const cv::TermCriteria undistort_stop(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100,
                                        1e-12);
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < used.size(); ++i) {
    std::vector<cv::Point2f> rl, rr;
    cv::undistortPoints(left_pts[i], rl, c.K1, c.D1, c.R1, c.P1, undistort_stop);
    cv::undistortPoints(right_pts[i], rr, c.K2, c.D2, c.R2, c.P2, undistort_stop);
    ViewError ve;
    ve.name = used[i]->name;
    ve.left_rms_px = per_view.at<double>(static_cast<int>(i), 0);
    ve.right_rms_px = per_view.at<double>(static_cast<int>(i), 1);
    for (std::size_t k = 0; k < rl.size(); ++k) {
      const double dy = std::abs(static_cast<double>(rl[k].y) - static_cast<double>(rr[k].y));
      sum += dy;
      ve.epipolar_max_px = std::max(ve.epipolar_max_px, dy);
    }
    count += rl.size();
    report.epipolar_max_px = std::max(report.epipolar_max_px, ve.epipolar_max_px);
    report.views.push_back(std::move(ve));
  }
  report.epipolar_mean_px = sum / static_cast<double>(count);
  return result;
}

}  // namespace stereomap::stereo
