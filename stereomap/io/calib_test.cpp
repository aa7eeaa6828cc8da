#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "stereomap/io/calib.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / "stereomap_calib_test";
  fs::create_directories(dir);
  return dir / name;
}

Calibration rectified_calib() {
  Calibration c;
  c.image_width = 320;
  c.image_height = 240;
  c.rectified = true;
  c.rectified_intrinsics = {250.0, 250.0, 159.5, 119.5, 320, 240};
  c.baseline_mm = 90.0;
  c.mount = Mount{deg_to_rad(270), 216, 0, 470, 0};
  return c;
}

TEST(Calibration, RectifiedRoundTrip) {
  fs::path f = temp_file("rect.yaml");
  ASSERT_TRUE(write_calibration(f, rectified_calib()).is_ok());
  auto back = read_calibration(f);
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_TRUE(back->rectified);
  EXPECT_DOUBLE_EQ(back->rig().intrinsics.fx, 250.0);
  EXPECT_DOUBLE_EQ(back->rig().baseline_mm, 90.0);
  EXPECT_EQ(back->rig().intrinsics.width, 320);
  ASSERT_TRUE(back->mount.has_value());
  EXPECT_NEAR(back->mount->yaw_rad, deg_to_rad(270), 1e-12);
  EXPECT_DOUBLE_EQ(back->mount->height_mm, 470);
}

TEST(Calibration, RawRoundTripDerivesRigFromP1P2) {
  Calibration c;
  c.image_width = 640;
  c.image_height = 480;
  c.rectified = false;
  c.K1 = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 500, 240, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = (cv::Mat_<double>(1, 5) << 0.1, -0.05, 0, 0, 0);
  c.D2 = c.D1.clone();
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -60, 0, 0);
  c.R1 = cv::Mat::eye(3, 3, CV_64F);
  c.R2 = cv::Mat::eye(3, 3, CV_64F);
  c.P1 = (cv::Mat_<double>(3, 4) << 480, 0, 310, 0, 0, 480, 235, 0, 0, 0, 1, 0);
  c.P2 = (cv::Mat_<double>(3, 4) << 480, 0, 310, -480 * 60.0, 0, 480, 235, 0, 0, 0, 1, 0);
  ASSERT_TRUE(derive_rectified_geometry(c).is_ok());
  EXPECT_DOUBLE_EQ(c.baseline_mm, 60.0);
  fs::path f = temp_file("raw.yaml");
  ASSERT_TRUE(write_calibration(f, c).is_ok());
  auto back = read_calibration(f);
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_FALSE(back->rectified);
  EXPECT_DOUBLE_EQ(back->D1.at<double>(0, 0), 0.1);
  EXPECT_EQ(back->D1.cols, 5);
  EXPECT_DOUBLE_EQ(back->rig().intrinsics.cx, 310);
}

void expect_error(const std::string& yaml, const std::string& needle) {
  fs::path f = temp_file("bad.yaml");
  std::ofstream(f) << yaml;
  auto r = read_calibration(f);
  ASSERT_FALSE(r.has_value()) << yaml;
  EXPECT_NE(r.status().message().find(needle), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("bad.yaml"), std::string::npos);
}

TEST(Calibration, ErrorsNameTheField) {
  expect_error("image_width: 320\nrectified: true\n", "image_height: missing");
  expect_error("image_width: 320\nimage_height: 240\nrectified: true\nfx: 1\nfy: 1\ncx: 0\n"
               "cy: 0\n", "baseline_mm: missing");
  expect_error("image_width: 320\nimage_height: 240\nrectified: true\nfx: 1\nfy: 1\ncx: 0\n"
               "cy: 0\nbaseline_mm: -5\n", "baseline_mm");
  expect_error("image_width: 0\nimage_height: 240\nrectified: true\nfx: 1\nfy: 1\ncx: 0\n"
               "cy: 0\nbaseline_mm: 5\n", "image_width");
  expect_error("image_width: 320\nimage_height: 240\nrectified: false\nP1: [1, 2, 3]\n",
               "P1: must have 12 numbers");
  expect_error("image_width: [320\n", "not valid YAML");
  expect_error("image_width: abc\nimage_height: 240\nrectified: true\n", "image_width");
  EXPECT_FALSE(read_calibration(temp_file("does_not_exist.yaml")).has_value());
}

}  // namespace
}  // namespace stereomap::io
