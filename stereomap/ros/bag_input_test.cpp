#include "stereomap/ros/bag_input.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include <opencv2/imgproc.hpp>

namespace stereomap::ros {
namespace {

namespace fs = std::filesystem;

CameraInfoMsg rectified_info(double fx, double tx) {
  CameraInfoMsg c;
  c.frame_id = "left_optical";
  c.width = 32;
  c.height = 24;
  c.distortion_model = "plumb_bob";
  c.D = {0, 0, 0, 0, 0};
  c.K = {fx, 0, 15.5, 0, fx, 11.5, 0, 0, 1};
  c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.P = {fx, 0, 15.5, tx, 0, fx, 11.5, 0, 0, 0, 1, 0};
  return c;
}

TEST(RigFromCameraInfo, BaselineFromTheRightProjection) {
  // P[3] = −fx·B with B in metres: 250 px · 0.09 m.
  auto rig = rig_from_camera_info(rectified_info(250, 0), rectified_info(250, -22.5), "x.bag");
  ASSERT_TRUE(rig.has_value()) << rig.status().message();
  EXPECT_EQ(rig->baseline_mm, 90.0);
  EXPECT_EQ(rig->intrinsics.fx, 250.0);
  EXPECT_EQ(rig->intrinsics.cx, 15.5);
  EXPECT_EQ(rig->intrinsics.cy, 11.5);
  EXPECT_EQ(rig->intrinsics.width, 32);
}

TEST(RigFromCameraInfo, RefusesDistortionWithARectificationRotation) {
  CameraInfoMsg raw = rectified_info(250, -22.5);
  raw.D = {-0.1, 0.01, 0, 0, 0};
  raw.R = {0.9998, -0.02, 0, 0.02, 0.9998, 0, 0, 0, 1};
  auto rig = rig_from_camera_info(rectified_info(250, 0), raw, "x.bag");
  ASSERT_FALSE(rig.has_value());
  EXPECT_EQ(rig.status().message().rfind("x.bag: the right CameraInfo is not of rectified images", 0), 0u)
      << rig.status().message();
}

TEST(RigFromCameraInfo, RefusesSwappedSidesAndTwoSizes) {
  auto swapped = rig_from_camera_info(rectified_info(250, -22.5), rectified_info(250, 0), "x.bag");
  ASSERT_FALSE(swapped.has_value());
  EXPECT_NE(swapped.status().message().find("swapped"), std::string::npos);
  CameraInfoMsg wide = rectified_info(250, -22.5);
  wide.width = 64;
  auto sizes = rig_from_camera_info(rectified_info(250, 0), wide, "x.bag");
  ASSERT_FALSE(sizes.has_value());
  EXPECT_NE(sizes.status().message().find("sizes differ (32x24 and 64x24)"), std::string::npos)
      << sizes.status().message();
}

TEST(MountTransform, RoundTripsYawTiltAndOffsets) {
  for (double yaw_deg : {0.0, 90.0, 180.0, 270.0, 12.5}) {
    for (double tilt_deg : {0.0, -10.0, 7.25}) {
      Mount m;
      m.yaw_rad = yaw_deg * (kPi / 180);
      m.tilt_rad = tilt_deg * (kPi / 180);
      m.offset_x_mm = 216;
      m.offset_y_mm = -35.5;
      m.height_mm = 470;
      auto back = mount_from_transform(transform_of_mount(m, "base_link", "cam"), "tf");
      ASSERT_TRUE(back.has_value()) << back.status().message();
      // Exactly: values are kept to 1e-6 of a degree or mm and converted as calib.yaml's are.
      EXPECT_EQ(back->yaw_rad, m.yaw_rad) << yaw_deg << " " << tilt_deg;
      EXPECT_EQ(back->tilt_rad, m.tilt_rad) << yaw_deg << " " << tilt_deg;
      EXPECT_EQ(back->offset_x_mm, 216.0);
      EXPECT_EQ(back->offset_y_mm, -35.5);
      EXPECT_EQ(back->height_mm, 470.0);
    }
  }
}

TEST(MountTransform, OpticalFrameOfAForwardCameraIsRep103) {
  // Looking forward: optical z = base x, optical x = −base y, optical y = −base z.
  TransformMsg t = transform_of_mount(Mount{}, "base_link", "cam");
  const auto& q = t.rotation_xyzw;
  // The rotation taking base axes to optical ones is (x, y, z, w) = (−0.5, 0.5, −0.5, 0.5), the
  // sign chosen with w ≥ 0 (q and −q are the same rotation).
  EXPECT_NEAR(q[0], -0.5, 1e-12);
  EXPECT_NEAR(q[1], 0.5, 1e-12);
  EXPECT_NEAR(q[2], -0.5, 1e-12);
  EXPECT_NEAR(q[3], 0.5, 1e-12);
}

TEST(MountTransform, RefusesARolledCamera) {
  TransformMsg t = transform_of_mount(Mount{}, "base_link", "cam");
  // Roll the optical frame 10° about its own z (forward) axis: q · (0, 0, sin 5°, cos 5°).
  const double s = std::sin(deg_to_rad(5)), c = std::cos(deg_to_rad(5));
  const auto [x, y, z, w] = t.rotation_xyzw;
  t.rotation_xyzw = {x * c + y * s, y * c - x * s, w * s + z * c, w * c - z * s};
  auto m = mount_from_transform(t, "x.bag: /tf_static");
  ASSERT_FALSE(m.has_value());
  EXPECT_NE(m.status().message().find("rolls the camera"), std::string::npos) << m.status().message();
  EXPECT_NE(m.status().message().find("10.00°"), std::string::npos) << m.status().message();
}

// A small bag through the source: pairing by stamp, the raw encodings, the interpolated pose.
class BagSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("stereomap_bag_input_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static ImageMsg image(std::uint64_t stamp, const cv::Mat& gray, const std::string& encoding) {
    ImageMsg m;
    m.stamp_ns = stamp;
    m.encoding = encoding;
    cv::Mat pixels = gray;
    if (encoding == "bgr8" || encoding == "rgb8") {
      cv::cvtColor(gray, pixels, cv::COLOR_GRAY2BGR);
    }
    m.width = pixels.cols;
    m.height = pixels.rows;
    m.step = static_cast<int>(pixels.step);
    m.data.assign(pixels.data, pixels.data + pixels.total() * pixels.elemSize());
    return m;
  }

  fs::path dir_;
};

TEST_F(BagSourceTest, PairsByStampConvertsEncodingsAndInterpolatesOdometry) {
  const fs::path bag = dir_ / "small.bag";
  const BagTopicOptions t;
  const std::uint64_t t0 = 1000'000'000'000ULL, dt = 100'000'000ULL;
  {
    auto w = BagWriter::create(bag.string());
    ASSERT_TRUE(w.has_value()) << w.status().message();
    ASSERT_TRUE(w->write(t.left_info, rectified_info(250, 0)));
    ASSERT_TRUE(w->write(t.right_info, rectified_info(250, -22.5)));
    ASSERT_TRUE(w->write(t.tf_static, t0,
                         {transform_of_mount(Mount{deg_to_rad(270), 216, 0, 470, 0}, "base_link",
                                             "left_optical")}));
    // Odometry at 0 and 0.4 s only: frames between get the line between.
    ASSERT_TRUE(w->write_odometry(t.odom, {t0, 0.0, 0.0, 0.0}, "odom", "base_link"));
    ASSERT_TRUE(w->write_odometry(t.odom, {t0 + 4 * dt, 0.4, 0.0, 0.0}, "odom", "base_link"));
    // One type per topic, as rosbag records them; CompressedImage: tests/ros/bag_run_test.cpp.
    const char* encodings[] = {"mono8", "bgr8", "rgb8", "8UC1"};
    for (int i = 0; i < 4; ++i) {
      cv::Mat gray(24, 32, CV_8UC1, cv::Scalar(10 * i + 5));
      gray.at<std::uint8_t>(3, 4) = 200;
      ASSERT_TRUE(w->write(t.left_image, image(t0 + i * dt, gray, encodings[i])));
      // A right image with no partner (another stamp) is dropped, not paired.
      if (i == 1) {
        ASSERT_TRUE(w->write(t.right_image, image(t0 + i * dt + 7, gray, "mono8")));
      }
      ASSERT_TRUE(w->write(t.right_image, image(t0 + i * dt, gray, encodings[i])));
    }
    ASSERT_TRUE(w->close());
  }
  EXPECT_FALSE(fs::exists(dir_ / "small.bag.active"));
  auto in = open_bag_input(bag, t, pipeline::PipelineConfig{});
  ASSERT_TRUE(in.has_value()) << in.status().message();
  EXPECT_EQ(in->kind, "bag");
  EXPECT_EQ(in->rig.baseline_mm, 90.0);
  EXPECT_EQ(in->mount.yaw_rad, 270 * (kPi / 180));
  EXPECT_EQ(in->mount.offset_x_mm, 216.0);
  EXPECT_EQ(in->mount.height_mm, 470.0);
  EXPECT_TRUE(in->notes.empty());
  for (int i = 0; i < 4; ++i) {
    auto f = in->source->next();
    ASSERT_TRUE(f.has_value()) << f.status().message();
    ASSERT_TRUE(f->has_value()) << i;
    const io::StereoFrame& frame = **f;
    EXPECT_EQ(frame.index, i);
    EXPECT_NEAR(frame.time_s, 0.1 * i, 1e-12);
    ASSERT_EQ(frame.left.type(), CV_8UC1);
    EXPECT_EQ(frame.left.at<std::uint8_t>(0, 0), 10 * i + 5) << i;
    EXPECT_EQ(frame.left.at<std::uint8_t>(3, 4), 200) << i;
    EXPECT_EQ(cv::countNonZero(frame.left != frame.right), 0) << i;
    ASSERT_TRUE(frame.odometry.has_value());
    EXPECT_EQ(frame.odometry->x_mm, 100.0 * i) << i;
  }
  auto end = in->source->next();
  ASSERT_TRUE(end.has_value());
  EXPECT_FALSE(end->has_value());
}

TEST_F(BagSourceTest, OdometryBackInTimeIsOneLine) {
  const fs::path bag = dir_ / "back.bag";
  const BagTopicOptions t;
  const std::uint64_t t0 = 1000'000'000'000ULL;
  {
    auto w = BagWriter::create(bag.string());
    ASSERT_TRUE(w.has_value());
    ASSERT_TRUE(w->write(t.left_info, rectified_info(250, 0)));
    ASSERT_TRUE(w->write(t.right_info, rectified_info(250, -22.5)));
    cv::Mat gray(24, 32, CV_8UC1, cv::Scalar(1));
    ASSERT_TRUE(w->write(t.left_image, image(t0, gray, "mono8")));
    ASSERT_TRUE(w->write(t.right_image, image(t0, gray, "mono8")));
    // Recorded one after the other, the second stamped before the first.
    ASSERT_TRUE(w->write_odometry(t.odom, {t0 + 200'000'000, 0, 0, 0}, "odom", "base_link",
                                  t0 + 210'000'000));
    ASSERT_TRUE(w->write_odometry(t.odom, {t0 + 100'000'000, 0, 0, 0}, "odom", "base_link",
                                  t0 + 310'000'000));
  }
  auto in = open_bag_input(bag, t, pipeline::PipelineConfig{});
  ASSERT_FALSE(in.has_value());
  EXPECT_EQ(in.status().message(),
            bag.string() + ": /odom: message 2 is stamped 1000.100000000 s, before message 1 "
                           "(1000.200000000 s): odometry must not go back in time");
}

TEST_F(BagSourceTest, WithoutAnOdometryTopicThePoseComesFromTf) {
  const fs::path bag = dir_ / "tf.bag";
  BagTopicOptions t;
  const std::uint64_t t0 = 1000'000'000'000ULL, dt = 100'000'000ULL;
  {
    auto w = BagWriter::create(bag.string());
    ASSERT_TRUE(w.has_value());
    ASSERT_TRUE(w->write(t.left_info, rectified_info(250, 0)));
    ASSERT_TRUE(w->write(t.right_info, rectified_info(250, -22.5)));
    for (int i = 0; i < 2; ++i) {
      cv::Mat gray(24, 32, CV_8UC1, cv::Scalar(i));
      ASSERT_TRUE(w->write(t.left_image, image(t0 + i * dt, gray, "mono8")));
      ASSERT_TRUE(w->write(t.right_image, image(t0 + i * dt, gray, "mono8")));
      // odom → base_link turned 90° left and moved 0.25 m per frame; a wheel's transform in the
      // same message is not the robot's pose.
      TransformMsg robot;
      robot.stamp_ns = t0 + i * dt;
      robot.parent = "odom";
      robot.child = "base_link";
      robot.translation_m = {0.25 * i, -0.5, 0};
      robot.rotation_xyzw = {0, 0, std::sin(kPi / 4), std::cos(kPi / 4)};
      TransformMsg wheel = robot;
      wheel.parent = "base_link";
      wheel.child = "wheel";
      ASSERT_TRUE(w->write(t.tf, t0 + i * dt, {wheel, robot}));
    }
  }
  auto in = open_bag_input(bag, t, pipeline::PipelineConfig{});
  ASSERT_TRUE(in.has_value()) << in.status().message();
  // No /tf_static: the mount is the config's, and a note says so.
  ASSERT_EQ(in->notes.size(), 1u);
  for (int i = 0; i < 2; ++i) {
    auto f = in->source->next();
    ASSERT_TRUE(f.has_value() && f->has_value()) << i;
    ASSERT_TRUE((*f)->odometry.has_value());
    EXPECT_EQ((*f)->odometry->x_mm, 250.0 * i);
    EXPECT_EQ((*f)->odometry->y_mm, -500.0);
    EXPECT_EQ((*f)->odometry->theta_rad, deg_to_rad(90));
  }
  // Other frame names: none of the transforms is odom → base_footprint.
  t.base_frame = "base_footprint";
  auto none = open_bag_input(bag, t, pipeline::PipelineConfig{});
  ASSERT_FALSE(none.has_value());
  EXPECT_NE(none.status().message().find(
                ": no odometry: no nav_msgs/Odometry on /odom and no odom → base_footprint "
                "transform on /tf (found: "),
            std::string::npos)
      << none.status().message();
}

}  // namespace
}  // namespace stereomap::ros
