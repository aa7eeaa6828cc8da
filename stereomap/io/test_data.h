#pragma once
// Test support: the calibrations and the three-frame data set that several io tests share.

#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "stereomap/io/dataset.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::io::testing {

/// A rectified width × height camera with focal lengths fx, fy (px), the principal point in the
/// image's middle, the baseline (mm) and the mount.
inline stereo::Calibration rectified_calibration(int width, int height, double fx, double fy,
                                                 double baseline_mm, Mount mount = {}) {
  stereo::Calibration c;
  c.image_width = width;
  c.image_height = height;
  c.rectified = true;
  c.rectified_intrinsics = {fx, fy, (width - 1) / 2.0, (height - 1) / 2.0, width, height};
  c.baseline_mm = baseline_mm;
  c.mount = mount;
  return c;
}

/// A rectified 8×6 camera (f 250 px, baseline 90 mm) on a mount 470 mm up.
inline stereo::Calibration tiny_calibration() {
  return rectified_calibration(8, 6, 250, 250, 90, Mount{0, 216, 0, 470, 0});
}

/// Two sonar transducers: one looking left, one ahead.
inline SonarSetup tiny_sonar_ring() {
  SonarSetup s;
  s.transducers = {{100, 50, 90}, {120, 0, 0}};
  return s;
}

/// Writes a data set of tiny_calibration() and tiny_sonar_ring() into `dir` (which must not
/// hold one): frames 0, 1, 2 at 0.1 s apart with left images of 10·i, right of 5·i, true
/// disparity 2.5 + i px, depth 1000 mm, sonar ranges {1000 + i, no echo}, odometry
/// (10·i, 1, 0.01·i) and the true pose (10·i + 1, 1.5, 0.02·i).
inline void write_tiny_dataset(const std::filesystem::path& dir) {
  auto w = DatasetWriter::create(dir, tiny_calibration(), tiny_sonar_ring(), OverwriteMode::kRefuse);
  ASSERT_TRUE(w.has_value()) << w.status().message();
  for (int i = 0; i < 3; ++i) {
    cv::Mat l(6, 8, CV_8UC1, cv::Scalar(10 * i)), r(6, 8, CV_8UC1, cv::Scalar(5 * i));
    cv::Mat d(6, 8, CV_32F, cv::Scalar(2.5 + i)), z(6, 8, CV_32F, cv::Scalar(1000.0f));
    const std::vector<double> sonar = {1000.0 + i, kNoEcho};
    DatasetFrame f{i, 0.1 * i, {10.0 * i, 1.0, 0.01 * i}, Pose2D{10.0 * i + 1, 1.5, 0.02 * i}};
    EXPECT_TRUE(w->write_frame(f, l, r, d, z, &sonar).is_ok());
  }
}

/// A consistent raw 640×480 calibration, as `stereomap calibrate` makes one (fx 500, baseline
/// 60 mm, lens distortion, a small rotation between the cameras; stereoRectify's rectification).
inline stereo::Calibration raw_calibration() {
  stereo::Calibration c;
  c.image_width = 640;
  c.image_height = 480;
  c.K1 = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 500, 240, 0, 0, 1);
  c.K2 = (cv::Mat_<double>(3, 3) << 502, 0, 322, 0, 501, 238, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << 0.1, -0.05, 0.001, 0, 0.01);
  c.D2 = (cv::Mat_<double>(1, 4) << 0.09, -0.04, 0, 0.002);
  cv::Rodrigues(cv::Vec3d(0.0, -0.02, 0.005), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -60, 0.5, 0.2);
  cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, cv::Size(640, 480), c.R, c.T, c.R1, c.R2, c.P1, c.P2,
                    c.Q, cv::CALIB_ZERO_DISPARITY, 0.0);
  EXPECT_TRUE(stereo::derive_rectified_geometry(c).is_ok());
  return c;
}

}  // namespace stereomap::io::testing
