#pragma once
// A data set folder written as the bag a robot running stereo_image_proc records: the CameraInfo
// pair, the mount on /tf_static, and per frame both images and /odom at the frame's stamp, with
// the rosbag API (through stereomap/ros/bag_file.h). For bag_run_test and make_test_bag; the
// edits make the bad-input bags.

#include <cmath>
#include <filesystem>
#include <functional>

#include <opencv2/imgcodecs.hpp>

#include "stereomap/io/dataset.h"
#include "stereomap/ros/bag_file.h"
#include "stereomap/ros/bag_input.h"

namespace stereomap {

inline constexpr std::uint64_t kStart = 1'700'000'000'000'000'000ULL;  // a 2023 wall-clock stamp
inline constexpr const char* kOptical = "stereo_left_optical";

inline std::uint64_t stamp_of(double time_s) {
  return kStart + static_cast<std::uint64_t>(std::llround(time_s * 1e9));
}

inline ros::CameraInfoMsg camera_info(const StereoRig& rig, bool right) {
  const Intrinsics& k = rig.intrinsics;
  ros::CameraInfoMsg c;
  c.stamp_ns = kStart;
  c.frame_id = right ? "stereo_right_optical" : kOptical;
  c.width = k.width;
  c.height = k.height;
  c.distortion_model = "plumb_bob";
  c.D = {0, 0, 0, 0, 0};
  c.K = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double tx = right ? -k.fx * rig.baseline_mm / 1000.0 : 0.0;  // −fx·B, metres
  c.P = {k.fx, 0, k.cx, tx, 0, k.fy, k.cy, 0, 0, 0, 1, 0};
  return c;
}

inline ros::ImageMsg image_msg(std::uint64_t stamp, const cv::Mat& gray, bool compressed) {
  ros::ImageMsg m;
  m.stamp_ns = stamp;
  m.frame_id = kOptical;
  if (compressed) {
    m.compressed = true;
    m.encoding = "png";
    cv::imencode(".png", gray, m.data);
    return m;
  }
  m.encoding = "mono8";
  m.width = gray.cols;
  m.height = gray.rows;
  m.step = gray.cols;
  for (int y = 0; y < gray.rows; ++y) {
    m.data.insert(m.data.end(), gray.ptr(y), gray.ptr(y) + gray.cols);
  }
  return m;
}

// What a robot running stereo_image_proc records, written from a data set folder: the CameraInfo
// pair, the mount on /tf_static, per frame both images and /odom at the frame's stamp.
// The edits change what is written (bad-input bags).
struct BagEdits {
  bool compressed = false;
  bool camera_info = true;
  bool tf_static = true;
  std::function<void(int, ros::ImageMsg&, ros::ImageMsg&)> images = {};
  std::function<void(ros::CameraInfoMsg&)> right_info = {};
  /// Changes frame i's odometry message (recorded at the frame's stamp whatever its own).
  std::function<void(int, ros::PlanarPoseMsg&)> odometry = {};
};

/// The right CameraInfo of a raw camera (distortion and a rectification rotation), refused with
/// kUnrectifiedRefusal after the name of the bag or the topics.
inline constexpr const char* kUnrectifiedRefusal =
    "the right CameraInfo is not of rectified images (distortion D and a rectification R other "
    "than the identity): record the image_rect topics with a CameraInfo of the rectified camera "
    "(D all 0, R identity)";
inline BagEdits unrectified_right_info() {
  BagEdits edits;
  edits.right_info = [](ros::CameraInfoMsg& c) {
    c.D = {-0.2, 0.05, 0, 0, 0};
    c.R = {0.99995, -0.01, 0, 0.01, 0.99995, 0, 0, 0, 1};
  };
  return edits;
}

/// Frame 5's right image at 640x480 (the camera_info says 320x240): that frame is skipped.
inline BagEdits right_image_of_another_size_at_frame_5() {
  BagEdits edits;
  edits.images = [](int i, ros::ImageMsg&, ros::ImageMsg& right) {
    if (i != 5) return;
    cv::Mat big(480, 640, CV_8UC1, cv::Scalar(0));
    right = image_msg(right.stamp_ns, big, false);
  };
  return edits;
}

inline Status write_bag_from(const std::filesystem::path& data, const std::filesystem::path& bag,
                             const BagEdits& edits = {}) {
  auto ds = io::Dataset::open(data);
  if (!ds) return ds.status();
  const StereoRig rig = ds->calibration().rig();
  const ros::BagTopicOptions t;
  auto w = ros::BagWriter::create(bag.string());
  if (!w) return w.status();
  if (edits.camera_info) {
    STEREOMAP_RETURN_IF_ERROR(w->write(t.left_info, camera_info(rig, false)));
    ros::CameraInfoMsg right = camera_info(rig, true);
    if (edits.right_info) edits.right_info(right);
    STEREOMAP_RETURN_IF_ERROR(w->write(t.right_info, right));
  }
  if (edits.tf_static) {
    const Mount mount = ds->calibration().mount.value_or(Mount{});
    STEREOMAP_RETURN_IF_ERROR(
        w->write(t.tf_static, kStart, {ros::transform_of_mount(mount, t.base_frame, kOptical)}));
  }
  for (int i = 0; i < ds->size(); ++i) {
    const io::DatasetFrame& f = ds->frames()[static_cast<std::size_t>(i)];
    auto pair = ds->read_pair(i);
    if (!pair) return pair.status();
    const std::uint64_t stamp = stamp_of(f.time_s);
    ros::ImageMsg left = image_msg(stamp, pair->left, edits.compressed);
    ros::ImageMsg right = image_msg(stamp, pair->right, edits.compressed);
    if (edits.images) edits.images(i, left, right);
    STEREOMAP_RETURN_IF_ERROR(w->write(t.left_image, left));
    STEREOMAP_RETURN_IF_ERROR(w->write(t.right_image, right));
    ros::PlanarPoseMsg odometry{stamp, f.odometry.x_mm / 1000.0, f.odometry.y_mm / 1000.0,
                                f.odometry.theta_rad};
    if (edits.odometry) edits.odometry(i, odometry);
    STEREOMAP_RETURN_IF_ERROR(
        w->write_odometry(t.odom, odometry, t.odom_frame, t.base_frame, stamp));
  }
  return w->close();
}

}  // namespace stereomap
