#include "stereomap/stereo/rectify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/thesis_rig.h"

namespace stereomap::stereo {
namespace {

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

// A raw rig like a pair of webcams: barrel distortion, slightly different lenses, a small
// rotation between the cameras and an 80 mm baseline.
struct RawRig {
  cv::Mat K1, D1, K2, D2, R, T;
  cv::Size size{640, 480};
};

RawRig make_rig(cv::Size size = {640, 480}) {
  RawRig rig;
  rig.size = size;
  const double cx = size.width / 2.0, cy = size.height / 2.0;
  rig.K1 = (cv::Mat_<double>(3, 3) << 520, 0, cx + 2, 0, 518, cy + 1, 0, 0, 1);
  rig.K2 = (cv::Mat_<double>(3, 3) << 530, 0, cx - 4, 0, 529, cy - 2, 0, 0, 1);
  rig.D1 = (cv::Mat_<double>(1, 5) << -0.25, 0.08, 0.001, -0.0005, 0.0);
  rig.D2 = (cv::Mat_<double>(1, 5) << -0.22, 0.06, -0.0008, 0.0004, 0.0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), rig.R);
  rig.T = (cv::Mat_<double>(3, 1) << -80.0, 0.6, -1.2);
  return rig;
}

// The calibration stereomap calibrate would write for `rig` (rectification by stereoRectify).
Calibration calibration_of(const RawRig& rig) {
  Calibration c;
  c.image_width = rig.size.width;
  c.image_height = rig.size.height;
  c.K1 = rig.K1.clone();
  c.D1 = rig.D1.clone();
  c.K2 = rig.K2.clone();
  c.D2 = rig.D2.clone();
  c.R = rig.R.clone();
  c.T = rig.T.clone();
  cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, rig.size, c.R, c.T, c.R1, c.R2, c.P1, c.P2, c.Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0, rig.size);
  EXPECT_TRUE(derive_rectified_geometry(c).is_ok());
  return c;
}

// A pinhole camera with optional lens distortion, posed in the world (the raw left camera's
// frame): x_camera = rotation * (x_world - centre).
struct Camera {
  cv::Mat K, D, rotation;
  cv::Vec3d centre;
};

// A textured plane z = kPlaneZ mm, 1 texel = 1 mm, texel (0, 0) at world (-600, -450).
constexpr double kPlaneZ = 800.0;
constexpr double kTexelMm = 1.0;
constexpr double kTextureX0 = -600.0, kTextureY0 = -450.0;

// A 9x6 chessboard (60 mm squares) with a white margin, on smoothed random texture, blurred
// so that it is band-limited at the images' sampling (a texel is about 0.65 px there).
cv::Mat make_texture() {
  cv::Mat noise(900, 1200, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat texture;
  cv::GaussianBlur(noise, texture, cv::Size(0, 0), 6.0);
  cv::normalize(texture, texture, 30, 225, cv::NORM_MINMAX);
  const int square = 60, cols = 10, rows = 7;  // squares, so 9x6 inner corners
  const cv::Point origin(600 - cols * square / 2, 450 - rows * square / 2);
  cv::rectangle(texture, cv::Rect(origin - cv::Point(45, 45),
                                  cv::Size(cols * square + 90, rows * square + 90)),
                cv::Scalar(235), cv::FILLED);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if ((r + c) % 2 == 0) {
        cv::rectangle(texture, cv::Rect(origin + cv::Point(c * square, r * square),
                                        cv::Size(square, square)),
                      cv::Scalar(20), cv::FILLED);
      }
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.5);
  return texture;
}

// Renders what `cam` sees of the textured plane: each pixel's ray (lens distortion removed by
// cv::undistortPoints' iteration, the inverse of the model the Rectifier's maps evaluate
// forwards) meets the plane at a texel, sampled bilinearly. `max_inverse_error_px` receives
// how far the iteration's rays, projected back through the lens model, land from their pixels.
cv::Mat render(const Camera& cam, const cv::Mat& texture, cv::Size size,
               double* max_inverse_error_px = nullptr) {
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(size.area()));
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      pixels.emplace_back(static_cast<float>(x), static_cast<float>(y));
  std::vector<cv::Point2f> normalised;
  cv::undistortPoints(pixels, normalised, cam.K, cam.D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200,
                                       1e-12));
  if (max_inverse_error_px != nullptr) {
    std::vector<cv::Point3f> rays;
    for (const auto& n : normalised) rays.emplace_back(n.x, n.y, 1.0f);
    std::vector<cv::Point2f> back;
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam.K, cam.D, back);
    double worst = 0;
    for (std::size_t i = 0; i < back.size(); ++i) {
      worst = std::max(worst, static_cast<double>(cv::norm(back[i] - pixels[i])));
    }
    *max_inverse_error_px = worst;
  }
  const cv::Matx33d rt = cv::Matx33d(cam.rotation).t();
  cv::Mat map_x(size, CV_32FC1), map_y(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y) {
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const cv::Point2f n = normalised[static_cast<std::size_t>(y * size.width + x)];
      const cv::Vec3d d = rt * cv::Vec3d(n.x, n.y, 1.0);
      const double t = (kPlaneZ - cam.centre[2]) / d[2];
      mx[x] = static_cast<float>((cam.centre[0] + t * d[0] - kTextureX0) / kTexelMm);
      my[x] = static_cast<float>((cam.centre[1] + t * d[1] - kTextureY0) / kTexelMm);
    }
  }
  cv::Mat out;
  cv::remap(texture, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

struct SyntheticPair {
  cv::Mat raw_left, raw_right;      // through the real, distorted lenses
  cv::Mat ideal_left, ideal_right;  // through the rectified virtual cameras (P1/R1, P2/R2)
  double max_inverse_error_px = 0;
};

SyntheticPair render_pair(const RawRig& rig, const Calibration& c) {
  const cv::Mat texture = make_texture();
  // X_right = R X_left + T: the right camera's centre is -R^T T in the left camera's frame.
  const cv::Mat centre_right = -rig.R.t() * rig.T;
  const cv::Vec3d c_right(centre_right.at<double>(0), centre_right.at<double>(1),
                          centre_right.at<double>(2));
  SyntheticPair p;
  double e1 = 0, e2 = 0;
  p.raw_left = render({rig.K1, rig.D1, cv::Mat::eye(3, 3, CV_64F), {0, 0, 0}}, texture,
                      rig.size, &e1);
  p.raw_right = render({rig.K2, rig.D2, rig.R, c_right}, texture, rig.size, &e2);
  p.max_inverse_error_px = std::max(e1, e2);
  // The rectified cameras: rotated by R1 (left) and R2 * R (right) from the left camera's
  // frame, no distortion, the shared camera matrix of P1 and P2.
  p.ideal_left = render({c.P1.colRange(0, 3), cv::Mat(), c.R1, {0, 0, 0}}, texture, rig.size);
  p.ideal_right = render({c.P2.colRange(0, 3), cv::Mat(), c.R2 * rig.R, c_right}, texture,
                         rig.size);
  return p;
}

std::vector<cv::Point2f> corners(const cv::Mat& gray) {
  std::vector<cv::Point2f> pts;
  if (!cv::findChessboardCorners(gray, cv::Size(9, 6), pts,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return {};
  }
  cv::cornerSubPix(gray, pts, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-3));
  return pts;
}

// Largest distance between corresponding corners; the lists are put in the same order first
// (the detector may start from either end of the board).
double max_corner_distance(std::vector<cv::Point2f> a, const std::vector<cv::Point2f>& b) {
  if ((a.back() - a.front()).dot(b.back() - b.front()) < 0) std::reverse(a.begin(), a.end());
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, static_cast<double>(cv::norm(a[i] - b[i])));
  }
  return worst;
}

// Mean absolute difference inside the image less a border of `margin` pixels.
double mean_abs_difference(const cv::Mat& a, const cv::Mat& b, int margin) {
  const cv::Rect inner(margin, margin, a.cols - 2 * margin, a.rows - 2 * margin);
  cv::Mat diff;
  cv::absdiff(a(inner), b(inner), diff);
  return cv::mean(diff)[0];
}

// Rectifying a synthetic distorted pair gives back the undistorted (ideal rectified) pair.
// Thresholds: about twice what was measured (the printed lines; docs/calibration.md).
TEST(Rectifier, SyntheticDistortedPairComesBackUndistorted) {
  const RawRig rig = make_rig();
  const Calibration calib = calibration_of(rig);
  const SyntheticPair pair = render_pair(rig, calib);
  // The renderer's own inverse lens model is accurate, so it is a fair reference.
  ASSERT_LT(pair.max_inverse_error_px, 1e-3);

  auto rectifier = Rectifier::create(calib);
  ASSERT_TRUE(rectifier.has_value()) << rectifier.status().message();
  EXPECT_FALSE(rectifier->passes_through());
  RectifiedPair out;
  ASSERT_TRUE(rectifier->rectify(pair.raw_left, pair.raw_right, out).is_ok());
  ASSERT_EQ(out.left.size(), rig.size);
  ASSERT_EQ(out.left.type(), CV_8UC1);

  const auto ideal_l = corners(pair.ideal_left), ideal_r = corners(pair.ideal_right);
  const auto raw_l = corners(pair.raw_left), raw_r = corners(pair.raw_right);
  const auto rect_l = corners(out.left), rect_r = corners(out.right);
  for (const auto* c : {&ideal_l, &ideal_r, &raw_l, &raw_r, &rect_l, &rect_r}) {
    ASSERT_EQ(c->size(), 54u);
  }
  const double raw_off = std::max(max_corner_distance(raw_l, ideal_l),
                                  max_corner_distance(raw_r, ideal_r));
  const double rect_off_l = max_corner_distance(rect_l, ideal_l);
  const double rect_off_r = max_corner_distance(rect_r, ideal_r);
  const double diff_l = mean_abs_difference(out.left, pair.ideal_left, 4);
  const double diff_r = mean_abs_difference(out.right, pair.ideal_right, 4);
  const double raw_diff = mean_abs_difference(pair.raw_left, pair.ideal_left, 4);
  std::printf("measured: corner offset raw->ideal %.2f px; rectified->ideal left %.4f px, right "
              "%.4f px; mean |difference| rectified %.3f / %.3f levels, raw %.2f levels\n",
              raw_off, rect_off_l, rect_off_r, diff_l, diff_r, raw_diff);
  // The distortion and the rotation matter (the raw corners are far off) ...
  EXPECT_GT(raw_off, 10.0);
  // ... and the rectified corners are where the ideal cameras see them, well within a pixel.
  EXPECT_LT(rect_off_l, 0.1);
  EXPECT_LT(rect_off_r, 0.1);
  EXPECT_LT(diff_l, 0.7);
  EXPECT_LT(diff_r, 0.7);
  // Rectified rows: the same board corner lies on the same row in both rectified images.
  double worst_dy = 0;
  std::vector<cv::Point2f> l = rect_l;
  if ((l.back() - l.front()).dot(rect_r.back() - rect_r.front()) < 0) {
    std::reverse(l.begin(), l.end());
  }
  for (std::size_t i = 0; i < l.size(); ++i) {
    worst_dy = std::max(worst_dy, static_cast<double>(std::abs(l[i].y - rect_r[i].y)));
  }
  std::printf("measured: rectified row offset of matching corners %.4f px\n", worst_dy);
  EXPECT_LT(worst_dy, 0.1);
}

TEST(Rectifier, RigComesFromP1AndP2) {
  const Calibration calib = calibration_of(make_rig());
  auto rectifier = Rectifier::create(calib);
  ASSERT_TRUE(rectifier.has_value());
  const StereoRig& rig = rectifier->rig();
  EXPECT_DOUBLE_EQ(rig.intrinsics.fx, calib.P1.at<double>(0, 0));
  EXPECT_DOUBLE_EQ(rig.intrinsics.cx, calib.P1.at<double>(0, 2));
  EXPECT_DOUBLE_EQ(rig.intrinsics.cy, calib.P1.at<double>(1, 2));
  EXPECT_NEAR(rig.baseline_mm, 80.0 * std::sqrt(1 + (0.36 + 1.44) / 6400.0), 1e-6);
  EXPECT_EQ(rig.intrinsics.width, 640);
  EXPECT_EQ(rectifier->image_size(), cv::Size(640, 480));
}

TEST(Rectifier, WrongImageSizeNamesTheImageAndBothSizes) {
  auto rectifier = Rectifier::create(calibration_of(make_rig()));
  ASSERT_TRUE(rectifier.has_value());
  const cv::Mat good(480, 640, CV_8UC1, cv::Scalar(9));
  const cv::Mat small(240, 320, CV_8UC1, cv::Scalar(9));
  RectifiedPair out;
  EXPECT_EQ(rectifier->rectify(small, good, out).message(),
            "left image is 320x240, the calibration is for 640x480");
  EXPECT_EQ(rectifier->rectify(good, small, out).message(),
            "right image is 320x240, the calibration is for 640x480");
  EXPECT_EQ(rectifier->rectify(cv::Mat(), good, out).message(), "left image: empty");
  EXPECT_TRUE(contains(rectifier->rectify(good, cv::Mat(480, 640, CV_32FC1), out).message(),
                       "right image: must be 8- or 16-bit"));
  EXPECT_TRUE(rectifier->check_input(good, Side::kRight).is_ok());
  EXPECT_FALSE(rectifier->check_input(small, Side::kLeft).is_ok());
}

TEST(Rectifier, RectifiedCalibrationPassesImagesThroughAfterTheSizeCheck) {
  Calibration c;
  c.image_width = 320;
  c.image_height = 240;
  c.rectified = true;
  c.rectified_intrinsics = kThesisRig.intrinsics;
  c.baseline_mm = kThesisRig.baseline_mm;
  auto rectifier = Rectifier::create(c);
  ASSERT_TRUE(rectifier.has_value()) << rectifier.status().message();
  EXPECT_TRUE(rectifier->passes_through());
  EXPECT_DOUBLE_EQ(rectifier->rig().baseline_mm, 90.0);
  cv::Mat left(240, 320, CV_8UC1), right(240, 320, CV_8UC1);
  cv::randu(left, 0, 256);
  cv::randu(right, 0, 256);
  RectifiedPair out;
  ASSERT_TRUE(rectifier->rectify(left, right, out).is_ok());
  EXPECT_EQ(out.left.data, left.data);  // no copy
  EXPECT_EQ(out.right.data, right.data);
  EXPECT_EQ(rectifier->rectify(left, cv::Mat(480, 640, CV_8UC1), out).message(),
            "right image is 640x480, the calibration is for 320x240");
}

TEST(Rectifier, InvalidCalibrationIsAnError) {
  Calibration c = calibration_of(make_rig());
  c.P1 = cv::Mat();
  auto missing = Rectifier::create(c);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.status().message(), "calibration: P1: missing");
  c = calibration_of(make_rig());
  c.P2.at<double>(0, 3) = -c.P2.at<double>(0, 3);
  auto swapped = Rectifier::create(c);
  ASSERT_FALSE(swapped.has_value());
  EXPECT_TRUE(contains(swapped.status().message(), "are left and right swapped?"));
  c = calibration_of(make_rig());
  c.image_width = 0;
  EXPECT_FALSE(Rectifier::create(c).has_value());
}

// The fixed-point maps (1/32 px) against float maps, the plain reference, on random images of
// odd sizes: they may differ only by the rounding of the sub-pixel position.
TEST(Rectifier, FixedPointMapsMatchFloatMapsOnRandomOddSizes) {
  for (cv::Size size : {cv::Size(321, 239), cv::Size(97, 61), cv::Size(641, 479)}) {
    const RawRig rig = make_rig(size);
    const Calibration c = calibration_of(rig);
    auto rectifier = Rectifier::create(c);
    ASSERT_TRUE(rectifier.has_value()) << rectifier.status().message();
    cv::Mat left(size, CV_8UC1), right(size, CV_8UC1);
    cv::randu(left, 0, 256);
    cv::GaussianBlur(left, left, cv::Size(0, 0), 1.0);  // smooth enough that 1/32 px matters little
    cv::randu(right, 0, 256);
    cv::GaussianBlur(right, right, cv::Size(0, 0), 1.0);
    RectifiedPair out;
    ASSERT_TRUE(rectifier->rectify(left, right, out).is_ok());
    cv::Mat mx, my, reference;
    cv::initUndistortRectifyMap(c.K1, c.D1, c.R1, c.P1, size, CV_32FC1, mx, my);
    cv::remap(left, reference, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::Mat diff;
    cv::absdiff(out.left, reference, diff);
    double max_diff = 0;
    cv::minMaxLoc(diff, nullptr, &max_diff);
    std::printf("measured: %dx%d fixed vs float maps: max %.0f, mean %.4f levels\n", size.width,
                size.height, max_diff, cv::mean(diff)[0]);
    EXPECT_LE(max_diff, 2.0) << size;
    EXPECT_LT(cv::mean(diff)[0], 0.01) << size;
  }
}

TEST(Rectifier, ReusesTheOutputBuffersAndWorksInPlace) {
  auto rectifier = Rectifier::create(calibration_of(make_rig()));
  ASSERT_TRUE(rectifier.has_value());
  cv::Mat left(480, 640, CV_8UC1), right(480, 640, CV_8UC1);
  cv::randu(left, 0, 256);
  cv::randu(right, 0, 256);
  RectifiedPair out;
  ASSERT_TRUE(rectifier->rectify(left, right, out).is_ok());
  const uchar* first = out.left.data;
  const cv::Mat expected_left = out.left.clone(), expected_right = out.right.clone();
  ASSERT_TRUE(rectifier->rectify(left, right, out).is_ok());
  EXPECT_EQ(out.left.data, first);  // the second frame allocated nothing
  // In place: the pair's own images as input.
  RectifiedPair pair{left.clone(), right.clone()};
  ASSERT_TRUE(rectifier->rectify(pair.left, pair.right, pair).is_ok());
  EXPECT_EQ(cv::norm(pair.left, expected_left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(pair.right, expected_right, cv::NORM_INF), 0.0);
}

TEST(Rectifier, ColourAndSixteenBitKeepTheirTypeAndGeometry) {
  auto rectifier = Rectifier::create(calibration_of(make_rig()));
  ASSERT_TRUE(rectifier.has_value());
  cv::Mat gray(480, 640, CV_8UC1);
  cv::randu(gray, 0, 256);
  RectifiedPair g;
  ASSERT_TRUE(rectifier->rectify(gray, gray, g).is_ok());
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  RectifiedPair c;
  ASSERT_TRUE(rectifier->rectify(bgr, bgr, c).is_ok());
  ASSERT_EQ(c.left.type(), CV_8UC3);
  std::vector<cv::Mat> channels;
  cv::split(c.left, channels);
  for (const cv::Mat& ch : channels) EXPECT_EQ(cv::norm(ch, g.left, cv::NORM_INF), 0.0);
  cv::Mat wide;
  gray.convertTo(wide, CV_16U, 256.0);
  RectifiedPair w;
  ASSERT_TRUE(rectifier->rectify(wide, wide, w).is_ok());
  ASSERT_EQ(w.right.type(), CV_16UC1);
  cv::Mat back;
  w.right.convertTo(back, CV_8U, 1.0 / 256.0);
  EXPECT_LE(cv::norm(back, g.right, cv::NORM_INF), 1.0);
}

}  // namespace
}  // namespace stereomap::stereo
