#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "stereomap/core/files.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/test_data.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / "stereomap_calib_test";
  fs::create_directories(dir);
  return dir / name;
}

stereo::Calibration rectified_calib() {
  return testing::rectified_calibration(320, 240, 250.0, 250.0, 90.0,
                                        Mount{deg_to_rad(270), 216, 0, 470, 0});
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
  stereo::Calibration c;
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
  ASSERT_TRUE(stereo::derive_rectified_geometry(c).is_ok());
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

// Rotation by `rad` about the y axis, then by `rad2` about z.
cv::Mat rotation(double rad, double rad2) {
  const cv::Mat ry = (cv::Mat_<double>(3, 3) << std::cos(rad), 0, std::sin(rad), 0, 1, 0,
                      -std::sin(rad), 0, std::cos(rad));
  const cv::Mat rz = (cv::Mat_<double>(3, 3) << std::cos(rad2), -std::sin(rad2), 0,
                      std::sin(rad2), std::cos(rad2), 0, 0, 0, 1);
  return rz * ry;
}

// A consistent raw (not rectified) calibration, as stereomap calibrate writes one.
stereo::Calibration raw_calib() {
  stereo::Calibration c;
  c.image_width = 640;
  c.image_height = 480;
  c.K1 = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 500, 240, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = (cv::Mat_<double>(1, 5) << 0.1, -0.05, 0, 0, 0);
  c.D2 = c.D1.clone();
  c.R = rotation(-0.02, 0.005);
  c.T = (cv::Mat_<double>(3, 1) << -60, 0.5, 0.2);
  c.R1 = rotation(0.01, 0.0);
  c.R2 = rotation(-0.01, 0.005);
  c.P1 = (cv::Mat_<double>(3, 4) << 480, 0, 310, 0, 0, 480, 235, 0, 0, 0, 1, 0);
  c.P2 = (cv::Mat_<double>(3, 4) << 480, 0, 310, -480 * 60.0, 0, 480, 235, 0, 0, 0, 1, 0);
  EXPECT_TRUE(stereo::derive_rectified_geometry(c).is_ok());
  return c;
}

void expect_invalid(const stereo::Calibration& c, const std::string& needle) {
  Status st = stereo::validate(c);
  ASSERT_FALSE(st.is_ok()) << needle;
  EXPECT_NE(st.message().find(needle), std::string::npos) << st.message();
}

TEST(Calibration, RawFieldsMustBeConsistent) {
  ASSERT_TRUE(stereo::validate(raw_calib()).is_ok()) << stereo::validate(raw_calib()).message();
  stereo::Calibration c = raw_calib();
  c.K1 = cv::Mat();
  expect_invalid(c, "K1: missing");
  c = raw_calib();
  c.K2.at<double>(1, 1) = -500;
  expect_invalid(c, "K2: not a camera matrix");
  c = raw_calib();
  c.K1.at<double>(2, 2) = 0;
  expect_invalid(c, "K1: not a camera matrix");
  c = raw_calib();
  c.D1 = (cv::Mat_<double>(1, 3) << 0.1, 0, 0);
  expect_invalid(c, "D1: has 3 coefficients, must be a list of 4, 5, 8, 12 or 14");
  c = raw_calib();
  c.D2.at<double>(0, 1) = NAN;
  expect_invalid(c, "D2: contains a non-finite value");
  c = raw_calib();
  c.R1.at<double>(0, 1) += 0.01;  // a mistyped entry
  expect_invalid(c, "R1: not a rotation matrix");
  c = raw_calib();
  c.R2 = -c.R2;  // orthonormal but a reflection
  expect_invalid(c, "R2: not a rotation matrix");
  c = raw_calib();
  c.R = c.R.t() * 2;
  expect_invalid(c, "R: not a rotation matrix");
  c = raw_calib();
  c.K1.convertTo(c.K1, CV_32F);
  expect_invalid(c, "K1: must hold doubles");
  c = raw_calib();
  c.Q = cv::Mat::eye(3, 3, CV_64F);
  expect_invalid(c, "Q: must be 4x4");
}

TEST(Calibration, RectifiedProjectionsMustSuitTheMatcher) {
  stereo::Calibration c = raw_calib();
  c.P2.at<double>(0, 2) = 330;  // rectified without zero disparity: cx differs
  expect_invalid(c, "P2: its camera matrix differs from P1's (P2[0][2] = 330");
  c = raw_calib();
  c.P2.at<double>(0, 3) = 480 * 60.0;
  expect_invalid(c, "are left and right swapped?");
  c = raw_calib();
  c.P2.at<double>(0, 3) = 0;
  c.P2.at<double>(1, 3) = -480 * 60.0;  // a vertical rig
  expect_invalid(c, "P2: the cameras are not side by side");
  c = raw_calib();
  c.P1.at<double>(0, 3) = 5;
  expect_invalid(c, "P1: not a rectified left projection");
  c = raw_calib();
  c.rectified_intrinsics.cx = 300;
  expect_invalid(c, "fx/fy/cx/cy: disagree with P1");
  c = raw_calib();
  c.baseline_mm = 61;
  expect_invalid(c, "baseline_mm = 61.000000: disagrees with P2 (60.000000)");
}

// A hand-edited file: the reader reports the file and the field.
TEST(Calibration, ReadRejectsAnInconsistentRawFile) {
  fs::path f = temp_file("edited.yaml");
  ASSERT_TRUE(write_calibration(f, raw_calib()).is_ok());
  auto text = read_file(f);
  ASSERT_TRUE(text.has_value());
  const std::size_t at = text->find("\nR1: [");
  ASSERT_NE(at, std::string::npos);
  std::string edited = text->substr(0, at) + "\nR1: [1, 0, 0, 0, 1, 0, 0, 0, 2]" +
                       text->substr(text->find('\n', at + 1));
  std::ofstream(f) << edited;
  auto r = read_calibration(f);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.status().message().find("edited.yaml: R1: not a rotation matrix"),
            std::string::npos)
      << r.status().message();
  // Without fx..baseline_mm the rig is derived from P1/P2 and still checked against them.
  std::string derived = text->substr(0, text->find("fx:")) + text->substr(text->find("K1:"));
  std::ofstream(f) << derived;
  auto d = read_calibration(f);
  ASSERT_TRUE(d.has_value()) << d.status().message();
  EXPECT_DOUBLE_EQ(d->baseline_mm, 60.0);
  EXPECT_DOUBLE_EQ(d->rig().intrinsics.cx, 310.0);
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
