#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "stereomap/io/kitti.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class KittiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stereomap_kitti_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "image_0");
    fs::create_directories(dir_ / "image_1");
    for (int i = 0; i < 3; ++i) {
      cv::Mat img(4, 6, CV_8UC1, cv::Scalar(10 * i));
      char name[16];
      std::snprintf(name, sizeof name, "%06d.png", i);
      cv::imwrite((dir_ / "image_0" / name).string(), img);
      cv::imwrite((dir_ / "image_1" / name).string(), img);
    }
    // fx = 700, baseline 0.5 m → P1[3] = -350.
    std::ofstream(dir_ / "calib.txt")
        << "P0: 700 0 300 0 0 710 200 0 0 0 1 0\n"
        << "P1: 700 0 300 -350 0 710 200 0 0 0 1 0\n"
        << "P2: 1 0 0 0 0 1 0 0 0 0 1 0\n";
    // Frame 0 at the origin; frame 1 two metres forward and one to the right; frame 2 turned
    // 90° to the left (the camera's forward axis now points along its old -x).
    std::ofstream(dir_ / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                      << "1 0 0 1 0 1 0 0 0 0 1 2\n"
                                      << "0 0 -1 0 0 1 0 0 1 0 0 0\n";
    std::ofstream(dir_ / "times.txt") << "0.0\n0.1\n0.2\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(KittiTest, ReadsCalibrationPosesAndFrames) {
  ASSERT_TRUE(is_kitti_dir(dir_));
  auto seq = read_kitti(dir_);
  ASSERT_TRUE(seq.has_value()) << seq.status().message();
  EXPECT_EQ(seq->left.size(), 3u);
  EXPECT_DOUBLE_EQ(seq->rig.intrinsics.fx, 700);
  EXPECT_DOUBLE_EQ(seq->rig.intrinsics.fy, 710);
  EXPECT_DOUBLE_EQ(seq->rig.intrinsics.cy, 200);
  EXPECT_DOUBLE_EQ(seq->rig.baseline_mm, 500);
  ASSERT_EQ(seq->camera_poses.size(), 3u);
  EXPECT_NEAR(seq->camera_poses[1].x_mm, 2000, 1e-9);
  EXPECT_NEAR(seq->camera_poses[1].y_mm, -1000, 1e-9);
  EXPECT_NEAR(seq->camera_poses[1].theta_rad, 0, 1e-12);
  EXPECT_NEAR(seq->camera_poses[2].theta_rad, kPi / 2, 1e-12);

  // The source moves poses back by the mount: a camera 200 mm ahead of the robot centre.
  auto src = make_kitti_source(*seq, Mount{0, 200, 0, 1650, 0});
  EXPECT_EQ(src->size(), 3);
  EXPECT_NEAR(src->rate_hz(), 10.0, 1e-9);
  for (int i = 0; i < 3; ++i) {
    auto f = src->next();
    ASSERT_TRUE(f.has_value()) << f.status().message();
    ASSERT_TRUE(f->has_value());
    EXPECT_EQ((*f)->index, i);
    EXPECT_EQ((*f)->left.cols, 6);
    ASSERT_TRUE((*f)->odometry.has_value());
    if (i == 1) {
      EXPECT_NEAR((*f)->odometry->x_mm, 1800, 1e-9);
    }
    if (i == 2) {
      EXPECT_NEAR((*f)->odometry->y_mm, -200, 1e-9);
    }
  }
  auto end = src->next();
  ASSERT_TRUE(end.has_value());
  EXPECT_FALSE(end->has_value());
}

TEST_F(KittiTest, ErrorsNameFileAndLine) {
  std::ofstream(dir_ / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 nan 0 1 0 0 0 0 1 0\n";
  auto bad = read_kitti(dir_);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.status().message().find("poses.txt:2:"), std::string::npos)
      << bad.status().message();

  std::ofstream(dir_ / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  auto truncated = read_kitti(dir_);
  ASSERT_FALSE(truncated.has_value());
  EXPECT_NE(truncated.status().message().find("1 poses for 3 frames"), std::string::npos);

  fs::remove(dir_ / "poses.txt");
  std::ofstream(dir_ / "calib.txt") << "P0: 700 0 300 0 0 710 200 0 0 0 1 0\nP1: 700 0 300\n";
  auto calib = read_kitti(dir_);
  ASSERT_FALSE(calib.has_value());
  EXPECT_NE(calib.status().message().find("calib.txt:2: P1: needs 12"), std::string::npos);

  std::ofstream(dir_ / "calib.txt") << "P0: 700 0 300 0 0 710 200 0 0 0 1 0\n"
                                    << "P1: 700 0 300 350 0 710 200 0 0 0 1 0\n";
  auto sign = read_kitti(dir_);
  ASSERT_FALSE(sign.has_value());
  EXPECT_NE(sign.status().message().find("baseline"), std::string::npos);

  fs::remove(dir_ / "image_1" / "000002.png");
  std::ofstream(dir_ / "calib.txt") << "P0: 700 0 300 0 0 710 200 0 0 0 1 0\n"
                                    << "P1: 700 0 300 -350 0 710 200 0 0 0 1 0\n";
  auto count = read_kitti(dir_);
  ASSERT_FALSE(count.has_value());
  EXPECT_NE(count.status().message().find("2 images"), std::string::npos);
}

TEST_F(KittiTest, UnreadableFrameIsAnErrorAndTheStreamGoesOn) {
  std::ofstream(dir_ / "image_1" / "000001.png") << "garbage";
  auto seq = read_kitti(dir_);
  ASSERT_TRUE(seq.has_value());
  auto src = make_kitti_source(*seq, Mount{});
  EXPECT_TRUE(src->next().has_value());
  auto bad = src->next();
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.status().message().find("000001.png"), std::string::npos);
  auto third = src->next();
  ASSERT_TRUE(third.has_value());
  EXPECT_EQ((*third)->index, 2);
}

TEST(Kitti, NotAKittiFolder) {
  EXPECT_FALSE(is_kitti_dir(fs::temp_directory_path() / "definitely_not_kitti_here"));
  EXPECT_FALSE(read_kitti(fs::temp_directory_path() / "definitely_not_kitti_here").has_value());
}

}  // namespace
}  // namespace stereomap::io

namespace stereomap::io {
namespace {

TEST_F(KittiTest, BareCalibrationRowsAreP0ThenP1) {
  std::ofstream(dir_ / "calib.txt") << "700 0 300 0 0 710 200 0 0 0 1 0\n"
                                    << "700 0 300 -350 0 710 200 0 0 0 1 0\n"
                                    << "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                    << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  auto seq = read_kitti(dir_);
  ASSERT_TRUE(seq.has_value()) << seq.status().message();
  EXPECT_DOUBLE_EQ(seq->rig.intrinsics.fx, 700);
  EXPECT_DOUBLE_EQ(seq->rig.baseline_mm, 500);
  // One bare row is not a pair.
  std::ofstream(dir_ / "calib.txt") << "700 0 300 0 0 710 200 0 0 0 1 0\n";
  auto one = read_kitti(dir_);
  ASSERT_FALSE(one.has_value());
  EXPECT_NE(one.status().message().find(
                "needs P0: and P1: (or, without names, two rows of 12 numbers: P0 then P1)"),
            std::string::npos)
      << one.status().message();
}

}  // namespace
}  // namespace stereomap::io
