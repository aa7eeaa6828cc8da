// Issue 8: rectifying a pair rendered by the simulator, after lens distortion has been added to
// it, gives back the rendered (undistorted) pair within a pixel. The simulator renders an ideal
// rectified pinhole pair; a raw calibration with known K and distortion D for the same rig (R = I,
// T = (-B, 0, 0)) says what a real lens would have delivered; stereo::Rectifier must undo it.
// Figures: docs/calibration.md ("Rectifying a simulated distorted pair").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

#include "stereomap/core/cv_interop.h"
#include "stereomap/sim/renderer.h"
#include "stereomap/sim/scene.h"
#include "stereomap/stereo/camera_calibration.h"
#include "stereomap/stereo/rectify.h"

namespace stereomap::sim {
namespace {

// Barrel distortion of a cheap wide webcam lens (about 11 % at the image corners here).
constexpr double kK1 = -0.2;
constexpr double kK2 = 0.05;

// A 4 m room with high-contrast posters on every wall, a brick pillar and a tiled floor, seen
// from one corner towards the other: texture over the whole image (so that position errors can
// be measured everywhere, the corners included, where the distortion is largest) and depths
// from 1 to 5 m.
Scene textured_room() {
  auto scene = parse_scene(R"({
    "materials": [{"name": "poster", "kind": "poster", "albedo": 0.5, "scale_mm": 50},
                  {"name": "brick", "kind": "brick"},
                  {"name": "tile", "kind": "tile", "contrast": 0.4},
                  {"name": "ceiling", "kind": "ceiling_tile"}],
    "walls": [{"points": [[-2000, -2000], [2000, -2000], [2000, 2000], [-2000, 2000],
                          [-2000, -2000]], "height_mm": 2500, "material": "poster"}],
    "boxes": [{"center_mm": [300, 500], "size_mm": [500, 500], "top_mm": 1400,
               "material": "brick"}],
    "floor": {"material": "tile"},
    "ceiling": {"height_mm": 2500, "material": "ceiling"},
    "lighting": {"ambient_lux": 120, "fixtures": [{"center_mm": [0, 0]}]},
    "path": {"waypoints_mm": [[-1500, -1500], [1500, 1500]], "robot_radius_mm": 0}
  })",
                           "textured room");
  EXPECT_TRUE(scene.has_value()) << scene.status().message();
  Scene s = *scene;
  s.camera.width = 640;
  s.camera.height = 480;  // f = 500 px with the default lens and sensor
  s.camera.mount_offset_x_mm = 0;
  s.camera.sensor.noise = NoiseMode::kOff;  // the error measured is the rectification's only
  return s;
}

struct RenderedPair {
  cv::Mat left, right;           // 8-bit, the ideal rectified pinhole pair
  Image<float> disparity;        // left view, px; 0 = nothing hit
  Image<float> right_disparity;  // right view, px
  StereoRig rig;
};

RenderedPair render_room() {
  const Scene scene = textured_room();
  auto world = World::build(scene);
  EXPECT_TRUE(world.has_value()) << world.status().message();
  auto renderer = Renderer::create(*world, scene.camera, {RenderPath::kAuto, RightTruth::kOn});
  EXPECT_TRUE(renderer.has_value()) << renderer.status().message();
  StereoRender frame;
  renderer->render({-1500, -1500, 0.25 * kPi}, 1, 0, frame);
  RenderedPair p;
  p.left = as_mat(frame.left).clone();
  p.right = as_mat(frame.right).clone();
  p.disparity = frame.disparity;
  p.right_disparity = frame.right_disparity;
  p.rig = renderer->rig();
  return p;
}

// The raw calibration of the simulator's rig fitted with the distorting lenses: both cameras
// K (the simulator's f, cx, cy) and D = (k1, k2, 0, 0), R = I, T = (-B, 0, 0) mm. The cameras are
// already parallel, so cv::stereoRectify's rotations are the identity (checked); its P1/P2 would
// zoom (a new focal length chosen by `alpha`), so they are set to the simulator's camera instead:
// the rectified images are then the rendered ones, pixel for pixel.
stereo::Calibration raw_calibration(const StereoRig& rig) {
  const Intrinsics& in = rig.intrinsics;
  stereo::Calibration c;
  c.image_width = in.width;
  c.image_height = in.height;
  c.rectified = false;
  c.K1 = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = (cv::Mat_<double>(1, 4) << kK1, kK2, 0, 0);
  c.D2 = c.D1.clone();
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -rig.baseline_mm, 0, 0);
  cv::Mat p1, p2, q;
  cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, cv::Size(in.width, in.height), c.R, c.T, c.R1, c.R2, p1,
                    p2, q, cv::CALIB_ZERO_DISPARITY, 0.0);
  EXPECT_LT(cv::norm(c.R1, cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF), 1e-12);
  EXPECT_LT(cv::norm(c.R2, cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF), 1e-12);
  c.P1 = cv::Mat::zeros(3, 4, CV_64F);
  c.K1.copyTo(c.P1.colRange(0, 3));
  c.P2 = c.P1.clone();
  c.P2.at<double>(0, 3) = -in.fx * rig.baseline_mm;
  // Q maps (x, y, d, 1) to (X, Y, Z, W) for these P1/P2 (Z = f·B/d).
  c.Q = (cv::Mat_<double>(4, 4) << 1, 0, 0, -in.cx, 0, 1, 0, -in.cy, 0, 0, 0, in.fx, 0, 0,
         1.0 / rig.baseline_mm, 0);
  EXPECT_TRUE(stereo::derive_rectified_geometry(c).is_ok());
  return c;
}

// Where each raw (distorted) pixel's ray lands in the undistorted image: cv::undistortPoints
// (iterative, 200 steps) with P = K. `worst_inverse_px` is how far those points, sent back
// through the lens model by cv::projectPoints, land from their raw pixels.
struct DistortionMaps {
  cv::Mat x, y;  // CV_32F, raw image size
  double worst_inverse_px = 0;
};

DistortionMaps distortion_maps(const stereo::Calibration& c) {
  const int w = c.image_width, h = c.image_height;
  std::vector<cv::Point2f> raw;
  raw.reserve(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) raw.emplace_back(static_cast<float>(x), static_cast<float>(y));
  std::vector<cv::Point2f> ideal;
  cv::undistortPoints(
      raw, ideal, c.K1, c.D1, cv::noArray(), c.K1,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  DistortionMaps m;
  m.x.create(h, w, CV_32FC1);
  m.y.create(h, w, CV_32FC1);
  std::vector<cv::Point3f> rays;
  rays.reserve(ideal.size());
  const double fx = c.K1.at<double>(0, 0), cx = c.K1.at<double>(0, 2);
  const double fy = c.K1.at<double>(1, 1), cy = c.K1.at<double>(1, 2);
  for (int y = 0; y < h; ++y) {
    float* mx = m.x.ptr<float>(y);
    float* my = m.y.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const cv::Point2f p = ideal[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                                  static_cast<std::size_t>(x)];
      mx[x] = p.x;
      my[x] = p.y;
      rays.emplace_back(static_cast<float>((p.x - cx) / fx), static_cast<float>((p.y - cy) / fy),
                        1.0f);
    }
  }
  std::vector<cv::Point2f> back;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), c.K1, c.D1, back);
  for (std::size_t i = 0; i < back.size(); ++i) {
    m.worst_inverse_px =
        std::max(m.worst_inverse_px, static_cast<double>(cv::norm(back[i] - raw[i])));
  }
  return m;
}

// The image the distorting lens would have delivered: each raw pixel samples the undistorted
// image (bilinear) where its ray lands; outside it, 0.
cv::Mat distort(const cv::Mat& ideal, const DistortionMaps& m) {
  cv::Mat raw;
  cv::remap(ideal, raw, m.x, m.y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return raw;
}

// The largest distance, over the image, between a pixel and where the lens puts it: what the
// Rectifier has to undo.
double largest_distortion_px(const DistortionMaps& m) {
  double worst = 0;
  for (int y = 0; y < m.x.rows; ++y)
    for (int x = 0; x < m.x.cols; ++x) {
      worst = std::max(worst, std::hypot(m.x.at<float>(y, x) - static_cast<double>(x),
                                         m.y.at<float>(y, x) - static_cast<double>(y)));
    }
  return worst;
}

// Pixels of the rectified image whose every source (through both resamplings) lies inside the
// rendered image: a constant image pushed through the same two steps stays at 255 there. One
// pixel more is taken off for the bilinear footprints.
cv::Mat valid_interior(const stereo::Rectifier& rectifier, const DistortionMaps& m, cv::Size size) {
  const cv::Mat full(size, CV_8UC1, cv::Scalar(255));
  const cv::Mat raw = distort(full, m);
  stereo::RectifiedPair out;
  EXPECT_TRUE(rectifier.rectify(raw, raw, out).is_ok());
  cv::Mat valid = out.left == 255;
  cv::erode(valid, valid, cv::Mat());
  return valid;
}

struct CoordinateStats {
  double mean_px = 0;  // over both images
  double max_px = 0;
};

// The geometric error of the whole chain at every valid pixel: raw images whose pixels hold the
// undistorted x (then y) coordinate of their own ray, 16-bit fixed point, go through the
// Rectifier; a perfect rectification gives every pixel back its own coordinates. Only the 16-bit
// step (1/80 px) and the bilinear interpolation of a smooth field are added to what is measured.
CoordinateStats coordinate_error(const stereo::Rectifier& rectifier, const DistortionMaps& m,
                                 const cv::Mat& valid) {
  constexpr double kScale = 80.0, kOffset = 100.0;  // x in [-100, 719] px fits in 16 bits
  cv::Mat raw_x, raw_y;
  m.x.convertTo(raw_x, CV_16U, kScale, kOffset * kScale);
  m.y.convertTo(raw_y, CV_16U, kScale, kOffset * kScale);
  stereo::RectifiedPair xs, ys;  // both cameras have the same lens here, so the same raw field
  EXPECT_TRUE(rectifier.rectify(raw_x, raw_x, xs).is_ok());
  EXPECT_TRUE(rectifier.rectify(raw_y, raw_y, ys).is_ok());
  CoordinateStats s;
  double sum = 0;
  int n = 0;
  for (const auto& [rx, ry] : {std::pair{xs.left, ys.left}, std::pair{xs.right, ys.right}}) {
    for (int y = 0; y < valid.rows; ++y)
      for (int x = 0; x < valid.cols; ++x) {
        if (valid.at<std::uint8_t>(y, x) == 0) continue;
        const double ex = rx.at<std::uint16_t>(y, x) / kScale - kOffset - x;
        const double ey = ry.at<std::uint16_t>(y, x) / kScale - kOffset - y;
        const double e = std::hypot(ex, ey);
        sum += e;
        s.max_px = std::max(s.max_px, e);
        ++n;
      }
  }
  s.mean_px = n > 0 ? sum / n : 0.0;
  return s;
}

struct ShiftStats {
  int patches = 0;
  double mean_px = 0;  // mean length of (measured shift - expected shift)
  double max_px = 0;   // largest
};

// The shift s that makes b(x + s) match a(x) over the patch `r` (Lucas–Kanade: Gauss–Newton on
// the sum of squared differences, b resampled bilinearly at x + s each step, its gradient by
// central differences). a and b are CV_32F.
cv::Point2d register_patch(const cv::Mat& a, const cv::Mat& b, const cv::Rect& r) {
  const cv::Mat pa = a(r);
  cv::Point2d shift(0, 0);
  cv::Mat pb;  // (w + 2) × (h + 2): one pixel more on each side for the gradient
  for (int iteration = 0; iteration < 30; ++iteration) {
    const cv::Point2f centre(static_cast<float>(r.x + (r.width - 1) / 2.0 + shift.x),
                             static_cast<float>(r.y + (r.height - 1) / 2.0 + shift.y));
    cv::getRectSubPix(b, cv::Size(r.width + 2, r.height + 2), centre, pb, CV_32F);
    double gxx = 0, gxy = 0, gyy = 0, ex = 0, ey = 0;
    for (int y = 0; y < r.height; ++y) {
      const float* up = pb.ptr<float>(y);
      const float* mid = pb.ptr<float>(y + 1);
      const float* down = pb.ptr<float>(y + 2);
      const float* target = pa.ptr<float>(y);
      for (int x = 0; x < r.width; ++x) {
        const double gx = 0.5 * (mid[x + 2] - mid[x]);
        const double gy = 0.5 * (down[x + 1] - up[x + 1]);
        const double e = target[x] - mid[x + 1];
        gxx += gx * gx;
        gxy += gx * gy;
        gyy += gy * gy;
        ex += gx * e;
        ey += gy * e;
      }
    }
    const double det = gxx * gyy - gxy * gxy;
    if (!(det > 0)) break;
    const cv::Point2d step((gyy * ex - gxy * ey) / det, (gxx * ey - gxy * ex) / det);
    shift += step;
    if (std::hypot(step.x, step.y) < 1e-5) break;
  }
  return shift;
}

// Local displacement between `a` and `b` (8-bit) in 32×32 patches on a 32-pixel grid, over
// patches that are entirely valid and textured (standard deviation of `b` at least 10 levels),
// after a Gaussian blur (σ = 1 px) of both that keeps the Gauss–Newton steps in their linear
// range; the error is the measured shift's distance from `expected`.
ShiftStats patch_shifts(const cv::Mat& a, const cv::Mat& b, const cv::Mat& valid,
                        cv::Point2d expected = {0, 0}) {
  constexpr int kPatch = 32, kBorder = 8;
  cv::Mat fa, fb;
  a.convertTo(fa, CV_32F);
  b.convertTo(fb, CV_32F);
  cv::GaussianBlur(fa, fa, cv::Size(0, 0), 1.0);
  cv::GaussianBlur(fb, fb, cv::Size(0, 0), 1.0);
  ShiftStats s;
  double sum = 0;
  for (int y = kBorder; y + kPatch + kBorder <= a.rows; y += kPatch)
    for (int x = kBorder; x + kPatch + kBorder <= a.cols; x += kPatch) {
      const cv::Rect r(x, y, kPatch, kPatch);
      const cv::Rect around(x - kBorder, y - kBorder, kPatch + 2 * kBorder, kPatch + 2 * kBorder);
      if (cv::countNonZero(valid(around)) != around.area()) continue;
      cv::Scalar mean, dev;
      cv::meanStdDev(b(r), mean, dev);
      if (dev[0] < 10.0) continue;
      const cv::Point2d error = register_patch(fa, fb, r) - expected;
      const double len = std::hypot(error.x, error.y);
      sum += len;
      s.max_px = std::max(s.max_px, len);
      ++s.patches;
    }
  s.mean_px = s.patches > 0 ? sum / s.patches : 0.0;
  return s;
}

struct IntensityStats {
  double mean_abs = 0;  // levels
  double p99_abs = 0;   // levels: 99 % of the pixels differ by at most this
  double valid_percent = 0;
};

IntensityStats intensity_difference(const cv::Mat& a, const cv::Mat& b, const cv::Mat& valid) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  std::vector<int> histogram(256, 0);
  int n = 0;
  double sum = 0;
  for (int y = 0; y < diff.rows; ++y)
    for (int x = 0; x < diff.cols; ++x) {
      if (valid.at<std::uint8_t>(y, x) == 0) continue;
      const int d = diff.at<std::uint8_t>(y, x);
      ++histogram[static_cast<std::size_t>(d)];
      sum += d;
      ++n;
    }
  IntensityStats s;
  s.mean_abs = n > 0 ? sum / n : 0.0;
  s.valid_percent = 100.0 * n / static_cast<double>(diff.total());
  int below = 0;
  for (int d = 0; d < 256; ++d) {
    below += histogram[static_cast<std::size_t>(d)];
    if (below >= 0.99 * n) {
      s.p99_abs = d;
      break;
    }
  }
  return s;
}

// The stereo geometry of a pair, by the ground truth: the right image sampled at x - d(x, y) on
// the same row should be the left image, for left pixels seen by the right camera (its own
// ground truth agrees) away from depth edges. Returns the mean absolute difference in levels.
double truth_warp_residual(const cv::Mat& left, const cv::Mat& right, const RenderedPair& p,
                           const cv::Mat& valid, int* count) {
  const int w = left.cols, h = left.rows;
  double sum = 0;
  int n = 0;
  for (int y = 2; y < h - 2; ++y)
    for (int x = 2; x < w - 2; ++x) {
      const float d = p.disparity(x, y);
      if (!(d > 0) || valid.at<std::uint8_t>(y, x) == 0) continue;
      float lo = d, hi = d;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          lo = std::min(lo, p.disparity(x + dx, y + dy));
          hi = std::max(hi, p.disparity(x + dx, y + dy));
        }
      if (hi - lo > 1.0f) continue;  // a depth edge mixes two surfaces
      const double xr = x - static_cast<double>(d);
      if (xr < 2 || xr > w - 3) continue;
      const int x0 = static_cast<int>(std::floor(xr));
      if (valid.at<std::uint8_t>(y, x0) == 0 || valid.at<std::uint8_t>(y, x0 + 1) == 0) continue;
      if (std::abs(p.right_disparity(x0, y) - d) > 0.5f &&
          std::abs(p.right_disparity(x0 + 1, y) - d) > 0.5f) {
        continue;  // occluded in the right view
      }
      const double a = xr - x0;
      const double r =
          (1 - a) * right.at<std::uint8_t>(y, x0) + a * right.at<std::uint8_t>(y, x0 + 1);
      sum += std::abs(left.at<std::uint8_t>(y, x) - r);
      ++n;
    }
  *count = n;
  return n > 0 ? sum / n : 0.0;
}

// Thresholds: about 1.5–2 times what was measured (the printed `measured:` lines, recorded in
// docs/calibration.md).
TEST(RectifyRendered, DistortedSimulatedPairComesBackWithinAPixel) {
  const RenderedPair ideal = render_room();
  const stereo::Calibration calib = raw_calibration(ideal.rig);
  const cv::Size size(calib.image_width, calib.image_height);
  const DistortionMaps maps = distortion_maps(calib);
  // The distortion added is the model the Rectifier inverts, to well below its 1/32 px maps.
  ASSERT_LT(maps.worst_inverse_px, 1e-3);
  const cv::Mat raw_left = distort(ideal.left, maps);
  const cv::Mat raw_right = distort(ideal.right, maps);

  auto rectifier = stereo::Rectifier::create(calib);
  ASSERT_TRUE(rectifier.has_value()) << rectifier.status().message();
  ASSERT_FALSE(rectifier->passes_through());
  EXPECT_DOUBLE_EQ(rectifier->rig().intrinsics.fx, ideal.rig.intrinsics.fx);
  EXPECT_DOUBLE_EQ(rectifier->rig().baseline_mm, ideal.rig.baseline_mm);
  stereo::RectifiedPair out;
  ASSERT_TRUE(rectifier->rectify(raw_left, raw_right, out).is_ok());
  ASSERT_EQ(out.left.size(), size);
  const cv::Mat valid = valid_interior(*rectifier, maps, size);

  // The measuring tool first: content moved by a known (-0.3, +0.2) px (bilinear) must be found.
  cv::Mat shift_x(size, CV_32FC1), shift_y(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      shift_x.at<float>(y, x) = static_cast<float>(x) - 0.3f;
      shift_y.at<float>(y, x) = static_cast<float>(y) + 0.2f;
    }
  cv::Mat shifted;
  cv::remap(ideal.left, shifted, shift_x, shift_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  cv::Mat inner = cv::Mat::zeros(size, CV_8UC1);
  inner(cv::Rect(2, 2, size.width - 4, size.height - 4)).setTo(255);
  const ShiftStats control = patch_shifts(shifted, ideal.left, inner, {-0.3, 0.2});

  const double distortion_px = largest_distortion_px(maps);
  const CoordinateStats coords = coordinate_error(*rectifier, maps, valid);
  const ShiftStats geo_l = patch_shifts(out.left, ideal.left, valid);
  const ShiftStats geo_r = patch_shifts(out.right, ideal.right, valid);
  const IntensityStats int_l = intensity_difference(out.left, ideal.left, valid);
  const IntensityStats int_r = intensity_difference(out.right, ideal.right, valid);
  const IntensityStats int_raw = intensity_difference(raw_left, ideal.left, valid);
  // The floor set by resampling twice (bilinear in the lens, bilinear in the rectification):
  // the same rectification with exact float maps instead of the Rectifier's 1/32 px ones.
  cv::Mat float_x, float_y, float_left, float_right;
  cv::initUndistortRectifyMap(calib.K1, calib.D1, calib.R1, calib.P1, size, CV_32FC1, float_x,
                              float_y);
  cv::remap(raw_left, float_left, float_x, float_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  cv::initUndistortRectifyMap(calib.K2, calib.D2, calib.R2, calib.P2, size, CV_32FC1, float_x,
                              float_y);
  cv::remap(raw_right, float_right, float_x, float_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  const IntensityStats int_floor = intensity_difference(float_left, ideal.left, valid);
  int n_ideal = 0, n_rect = 0, n_float = 0;
  const double warp_ideal = truth_warp_residual(ideal.left, ideal.right, ideal, valid, &n_ideal);
  const double warp_rect = truth_warp_residual(out.left, out.right, ideal, valid, &n_rect);
  const double warp_float = truth_warp_residual(float_left, float_right, ideal, valid, &n_float);

  std::printf(
      "measured: distortion to undo up to %.2f px; inverse model %.1e px; known shift "
      "(-0.3, 0.2) px measured with error mean %.4f max %.4f px (%d patches)\n",
      distortion_px, maps.worst_inverse_px, control.mean_px, control.max_px, control.patches);
  std::printf("measured: coordinates through the Rectifier: error mean %.4f max %.4f px\n",
              coords.mean_px, coords.max_px);
  std::printf(
      "measured: patch shift rectified vs rendered: left mean %.4f max %.4f px (%d "
      "patches), right mean %.4f max %.4f px (%d patches)\n",
      geo_l.mean_px, geo_l.max_px, geo_l.patches, geo_r.mean_px, geo_r.max_px, geo_r.patches);
  std::printf(
      "measured: |rectified - rendered| over %.1f %% of the pixels: left mean %.3f p99 "
      "%.0f, right mean %.3f p99 %.0f levels; float maps left mean %.3f p99 %.0f; raw vs rendered "
      "mean %.2f p99 %.0f\n",
      int_l.valid_percent, int_l.mean_abs, int_l.p99_abs, int_r.mean_abs, int_r.p99_abs,
      int_floor.mean_abs, int_floor.p99_abs, int_raw.mean_abs, int_raw.p99_abs);
  std::printf(
      "measured: ground-truth disparity warp residual: rendered pair %.3f levels (%d px), "
      "rectified pair %.3f levels, with float maps %.3f levels (%d px)\n",
      warp_ideal, n_ideal, warp_rect, warp_float, n_rect);

  // The lens really moves things, by far more than a pixel ...
  EXPECT_GT(distortion_px, 30.0);
  EXPECT_GT(int_raw.mean_abs, 10.0);
  // ... the measuring tool finds a known sub-pixel shift ...
  ASSERT_GT(control.patches, 150);
  EXPECT_LT(control.max_px, 0.04);
  // ... and the rectified pair is the rendered one. Geometry: every pixel's coordinates come
  // back to within the maps' 1/32 px steps, and every textured patch of the images sits where it
  // was rendered, to a small fraction of a pixel.
  EXPECT_GT(int_l.valid_percent, 95.0);
  EXPECT_LT(coords.mean_px, 0.025);
  EXPECT_LT(coords.max_px, 0.06);
  EXPECT_GT(geo_l.patches, 150);
  EXPECT_GT(geo_r.patches, 150);
  EXPECT_LT(geo_l.mean_px, 0.04);
  EXPECT_LT(geo_r.mean_px, 0.04);
  EXPECT_LT(geo_l.max_px, 0.2);
  EXPECT_LT(geo_r.max_px, 0.2);
  // Intensities: what resampling twice (in the lens, then in the rectification) costs on sharp
  // poster edges, and no more than exact float maps give.
  EXPECT_LT(int_l.mean_abs, 5.5);
  EXPECT_LT(int_r.mean_abs, 5.5);
  EXPECT_LT(int_l.p99_abs, 33);
  EXPECT_LT(int_r.p99_abs, 33);
  EXPECT_LT(int_l.mean_abs, int_floor.mean_abs + 0.05);
  // Stereo geometry: warping the right image by the true disparity f·B/Z onto the left one
  // works as well as on the float-map pair (rows aligned, disparities unchanged).
  EXPECT_GT(n_rect, size.area() / 3);
  EXPECT_LT(warp_rect, warp_float + 0.05);
  EXPECT_LT(warp_rect, 2.8);
}

}  // namespace
}  // namespace stereomap::sim
