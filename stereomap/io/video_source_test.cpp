#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "stereomap/io/video_source.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

fs::path test_dir() {
  fs::path d = fs::temp_directory_path() /
               ("stereomap_video_" +
                std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  fs::create_directories(d);
  return d;
}

TEST(PairSource, OneFrameThenEnd) {
  fs::path d = test_dir();
  cv::imwrite((d / "l.png").string(), cv::Mat(5, 8, CV_8UC1, cv::Scalar(3)));
  cv::imwrite((d / "r.png").string(), cv::Mat(5, 8, CV_8UC3, cv::Scalar(3, 3, 3)));
  cv::imwrite((d / "small.png").string(), cv::Mat(4, 8, CV_8UC1, cv::Scalar(3)));
  auto src = make_pair_source(d / "l.png", d / "r.png");
  ASSERT_TRUE(src.has_value()) << src.status().message();
  auto f = (*src)->next();
  ASSERT_TRUE(f.has_value() && f->has_value());
  EXPECT_EQ((*f)->right.type(), CV_8UC1);
  EXPECT_FALSE((*src)->next()->has_value());
  auto mismatch = make_pair_source(d / "l.png", d / "small.png");
  ASSERT_FALSE(mismatch.has_value());
  EXPECT_NE(mismatch.status().message().find("small.png: size 8x4 differs"), std::string::npos);
  EXPECT_FALSE(make_pair_source(d / "l.png", d / "absent.png").has_value());
  fs::remove_all(d);
}

TEST(VideoSource, SplitsSideBySideFramesAndAttachesPoses) {
  fs::path d = test_dir();
  const fs::path video = d / "sbs.avi";
  {
    cv::VideoWriter w(video.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                      cv::Size(64, 32), true);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 4; ++i) {
      cv::Mat frame(32, 64, CV_8UC3, cv::Scalar(0, 0, 0));
      frame(cv::Rect(32, 0, 32, 32)).setTo(cv::Scalar(200, 200, 200));  // right half bright
      w.write(frame);
    }
  }
  std::vector<Pose2D> poses{{0, 0, 0}, {100, 0, 0}, {200, 0, 0}};
  auto src = make_video_source(video.string(), poses);
  ASSERT_TRUE(src.has_value()) << src.status().message();
  EXPECT_EQ((*src)->size(), 3);  // limited by the poses
  EXPECT_NEAR((*src)->rate_hz(), 10.0, 0.01);
  for (int i = 0; i < 3; ++i) {
    auto f = (*src)->next();
    ASSERT_TRUE(f.has_value() && f->has_value());
    EXPECT_EQ((*f)->left.cols, 32);
    EXPECT_LT(cv::mean((*f)->left)[0], 30);
    EXPECT_GT(cv::mean((*f)->right)[0], 170);
    EXPECT_DOUBLE_EQ((*f)->odometry->x_mm, 100.0 * i);
  }
  EXPECT_FALSE((*src)->next()->has_value());
  EXPECT_FALSE(make_video_source((d / "none.avi").string(), {}).has_value());
  std::ofstream(d / "junk.avi") << "not a video";
  EXPECT_FALSE(make_video_source((d / "junk.avi").string(), {}).has_value());
  auto bad_cam = make_video_source("camera:x", {});
  ASSERT_FALSE(bad_cam.has_value());
  EXPECT_NE(bad_cam.status().message().find("camera:N"), std::string::npos);
  fs::remove_all(d);
}

}  // namespace
}  // namespace stereomap::io
