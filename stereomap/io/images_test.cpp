#include <gtest/gtest.h>


#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "stereomap/io/images.h"
#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class ImagesTest : public testing::TempDirTest {
 protected:
  ImagesTest() : TempDirTest("stereomap_images_test_") {}
};

TEST_F(ImagesTest, MissingAndCorruptFilesNameTheFile) {
  auto missing = read_gray(dir_ / "nope.png");
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.status().message().find("nope.png: no such file"), std::string::npos);
  std::ofstream(dir_ / "bad.png") << "not a png at all";
  auto bad = read_gray(dir_ / "bad.png");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.status().message().find("bad.png: cannot decode"), std::string::npos);
  EXPECT_FALSE(read_gray(dir_).has_value());
}

TEST_F(ImagesTest, ColourIsConvertedToGray) {
  cv::Mat bgr(4, 6, CV_8UC3, cv::Scalar(10, 200, 30));
  ASSERT_TRUE(cv::imwrite((dir_ / "c.png").string(), bgr));
  auto g = read_gray(dir_ / "c.png");
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->type(), CV_8UC1);
  EXPECT_EQ(g->cols, 6);
}

TEST_F(ImagesTest, DisparityPngRoundTripsWithKittiScale) {
  Disparity d(7, 3, 0);
  d(1, 1) = 5;
  d(6, 2) = 70;
  ASSERT_TRUE(write_disparity_png(dir_ / "d.png", d.view()).is_ok());
  cv::Mat raw = cv::imread((dir_ / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  EXPECT_EQ(raw.at<std::uint16_t>(1, 1), 5 * 256);
  auto back = read_disparity(dir_ / "d.png");
  ASSERT_TRUE(back.has_value());
  EXPECT_FLOAT_EQ(back->at<float>(2, 6), 70.0f);
  EXPECT_FLOAT_EQ(back->at<float>(0, 0), 0.0f);
  auto third = read_disparity(dir_ / "d.png", 2.0);
  EXPECT_FLOAT_EQ(third->at<float>(2, 6), 35.0f);
}

TEST_F(ImagesTest, FloatDisparityInvalidBecomesZero) {
  cv::Mat f(1, 3, CV_32FC1);
  f.at<float>(0, 0) = -1.0f;
  f.at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
  f.at<float>(0, 2) = 2.5f;
  ASSERT_TRUE(write_disparity_png(dir_ / "f.png", f).is_ok());
  auto back = read_disparity(dir_ / "f.png");
  EXPECT_FLOAT_EQ(back->at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(back->at<float>(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(back->at<float>(0, 2), 2.5f);
}

TEST_F(ImagesTest, WriteNeedsKnownExtension) {
  cv::Mat m(2, 2, CV_8UC1, cv::Scalar(1));
  EXPECT_FALSE(write_image(dir_ / "noext", m));
  EXPECT_FALSE(write_image(dir_ / "x.unknownext", m));
  EXPECT_TRUE(write_image(dir_ / "x.pgm", m));
}

}  // namespace
}  // namespace stereomap::io
