// `stereomap run RECORDING.bag` end to end: bags written here with the rosbag API from a
// simulated data set map to the same map as the folder; each bad input of issue 17 is one line.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "stereomap/core/files.h"
#include "stereomap/io/dataset.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/ros/bag_file.h"
#include "stereomap/ros/bag_input.h"
#include "tests/cli_run.h"
#include "tests/ros/dataset_bag.h"
#include "tests/ros/map_checks.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;
using ros::BagTopicOptions;

class BagRun : public SimulatedCorridorSuite<BagRun> {
 public:
  static constexpr const char* kFolder = "stereomap_bag_run";
  static constexpr int kFrames = 20;
};

void expect_same_map(const fs::path& a, const fs::path& b) {
  for (const char* f : {"map.pgm", "map.yaml", "detections.pgm", "map.cd"}) {
    auto x = read_file(a / f), y = read_file(b / f);
    ASSERT_TRUE(x.has_value()) << x.status().message();
    ASSERT_TRUE(y.has_value()) << y.status().message();
    EXPECT_TRUE(*x == *y) << f << " differs between " << a << " and " << b;
  }
}

TEST_F(BagRun, MapsLikeTheFolderItWasRecordedFrom) {
  const fs::path bag = root_ / "corridor.bag", out = root_ / "bag";
  ASSERT_TRUE(write_bag_from(data_, bag));
  Result r = run_cli("run " + bag.string() + " -q -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  expect_same_map(folder(), out);
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_EQ(summary["frames"], 20);
  EXPECT_EQ(summary["skipped_frames"], 0);
  EXPECT_EQ(summary["input"], bag.string());
}

TEST_F(BagRun, CompressedImagesMapTheSame) {
  const fs::path bag = root_ / "compressed.bag", out = root_ / "compressed";
  ASSERT_TRUE(write_bag_from(data_, bag, {.compressed = true}));
  Result r = run_cli("run " + bag.string() + " -q -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_map(folder(), out);
}

TEST_F(BagRun, TopicsAreSettable) {
  const fs::path bag = root_ / "corridor_topics.bag", out = root_ / "topics";
  ASSERT_TRUE(write_bag_from(data_, bag));
  // The default names do not fit this bag's: the message lists what it has.
  Result r = run_cli("run " + bag.string() + " -q -o " + out.string() + " --left-topic /cam/l");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap run: " + bag.string() +
                       ": no image messages on /cam/l (expected /cam/l and "
                       "/stereo/right/image_rect, sensor_msgs/Image or CompressedImage; found: "
                       "/odom (nav_msgs/Odometry), /stereo/left/camera_info "
                       "(sensor_msgs/CameraInfo), /stereo/left/image_rect (sensor_msgs/Image), "
                       "/stereo/right/camera_info (sensor_msgs/CameraInfo), "
                       "/stereo/right/image_rect (sensor_msgs/Image), /tf_static "
                       "(tf2_msgs/TFMessage)); see --left-topic, --right-topic\n");
  EXPECT_FALSE(fs::exists(out / "map.pgm"));
}

TEST_F(BagRun, MissingCameraInfoIsOneLine) {
  const fs::path bag = root_ / "no_info.bag";
  ASSERT_TRUE(write_bag_from(data_, bag, {.camera_info = false}));
  Result r = run_cli("run " + bag.string() + " -q -o " + (root_ / "no_info").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("stereomap run: " + bag.string() +
                            ": no sensor_msgs/CameraInfo on /stereo/left/camera_info: the rig "
                            "(fx, cx, cy, baseline) comes from it (found: /odom",
                        0),
            0u)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
}

TEST_F(BagRun, UnrectifiedCameraInfoIsOneLine) {
  const fs::path bag = root_ / "raw_info.bag";
  ASSERT_TRUE(write_bag_from(data_, bag, unrectified_right_info()));
  Result r = run_cli("run " + bag.string() + " -q -o " + (root_ / "raw_info").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap run: " + bag.string() + ": " + kUnrectifiedRefusal + "\n");
}

TEST_F(BagRun, BagOutMustNameABag) {
  Result r = run_cli("run " + data_.string() + " -q -o " + (root_ / "bag_out_txt").string() +
                     " --bag-out " + (root_ / "out.txt").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap run: --bag-out " + (root_ / "out.txt").string() +
                       ": must name a .bag file\n");
  EXPECT_FALSE(fs::exists(root_ / "bag_out_txt"));
}

TEST_F(BagRun, NoBagNoSuchFile) {
  Result r = run_cli("run /nonexistent/x.bag -q -o " + (root_ / "none").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap run: /nonexistent/x.bag: no such file\n");
}

TEST_F(BagRun, NotABagIsOneLine) {
  const fs::path bag = root_ / "text.bag";
  ASSERT_TRUE(write_file_atomically(bag, "not a bag\n"));
  Result r = run_cli("run " + bag.string() + " -q -o " + (root_ / "text").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "stereomap run: " + bag.string() +
                       ": not a ROS 1 bag (no '#ROSBAG V2.0' line at its start)\n");
}

TEST_F(BagRun, ACutShortBagIsOneLine) {
  // What a killed `rosbag record` leaves: the chunks but not the index at the end.
  const fs::path whole = root_ / "whole.bag", cut = root_ / "cut.bag";
  ASSERT_TRUE(write_bag_from(data_, whole));
  std::string bytes = read_file(whole).value();
  ASSERT_TRUE(write_file_atomically(cut, bytes.substr(0, bytes.size() / 2)));
  Result r = run_cli("run " + cut.string() + " -q -o " + (root_ / "cut").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("stereomap run: " + cut.string() + ": a ROS 1 bag cut short or damaged "
                        "(rosbag: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("); `rosbag reindex` repairs a recording that was cut short\n"),
            std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(root_ / "cut" / "map.pgm"));
}

TEST_F(BagRun, ImagesOfAnotherSizeAreSkippedAndCounted) {
  const fs::path bag = root_ / "sizes.bag", out = root_ / "sizes";
  ASSERT_TRUE(write_bag_from(data_, bag, right_image_of_another_size_at_frame_5()));
  Result r = run_cli("run " + bag.string() + " -q -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "stereomap run: skipped frame 5: " + bag.string() +
                       ": /stereo/right/image_rect at 1700000000.500000000 s: is 640x480, the "
                       "camera_info says 320x240\n");
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_EQ(summary["frames"], 19);
  EXPECT_EQ(summary["skipped_frames"], 1);
  // --strict stops there, with the frames before it written.
  r = run_cli("run " + bag.string() + " -q --strict -o " + (root_ / "sizes_strict").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("frame 5: "), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(root_ / "sizes_strict" / "map.pgm"));
}

TEST_F(BagRun, WithoutTfStaticTheMountComesFromTheConfig) {
  const fs::path bag = root_ / "no_tf.bag", out = root_ / "no_tf", config = root_ / "mount.yaml";
  ASSERT_TRUE(write_bag_from(data_, bag, {.tf_static = false}));
  // Without a mount the default preset's floor removal has no camera height.
  Result r = run_cli("run " + bag.string() + " -q -o " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  const std::string note = "stereomap run: note: " + bag.string() +
                           ": no base_link → 'stereo_left_optical' (the left CameraInfo's frame) "
                           "on /tf_static: the camera's mount comes from the config's mount: "
                           "section only\n";
  EXPECT_EQ(r.err, note + "stereomap run: mount.height_mm = 0: must be > 0 for floor removal\n");
  // The data set's mount, given in the config, maps as the folder.
  auto ds = io::Dataset::open(data_);
  ASSERT_TRUE(ds.has_value());
  const Mount m = ds->calibration().mount.value_or(Mount{});
  std::ostringstream yaml;
  yaml.precision(17);
  yaml << "preset: default\nmount:\n  yaw_deg: " << rad_to_deg(m.yaw_rad)
       << "\n  offset_x_mm: " << m.offset_x_mm << "\n  offset_y_mm: " << m.offset_y_mm
       << "\n  height_mm: " << m.height_mm << "\n  tilt_deg: " << rad_to_deg(m.tilt_rad) << "\n";
  ASSERT_TRUE(write_file_atomically(config, yaml.str()));
  r = run_cli("run " + bag.string() + " -q --config " + config.string() + " -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, note);
  expect_same_map(folder(), out);
}

TEST_F(BagRun, BagOutHoldsTheMapThePathAndThePlanes) {
  const fs::path out = root_ / "bag_out", bag = root_ / "out.bag", config = root_ / "every8.yaml";
  ASSERT_TRUE(write_file_atomically(config, "preset: default\ncheckpoint_every_frames: 8\n"));
  Result r = run_cli("run " + data_.string() + " -q --config " + config.string() + " -o " +
                     out.string() + " --bag-out " + bag.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(bag.string() + ".active"));
  // Checkpoints after frames 8 and 16, and the end.
  auto grids = ros::read_occupancy_grids(bag.string(), "/map");
  ASSERT_TRUE(grids.has_value()) << grids.status().message();
  ASSERT_EQ(grids->size(), 3u);
  auto map = io::read_ros_map(out / "map.yaml");
  ASSERT_TRUE(map.has_value()) << map.status().message();
  const ros::OccupancyGridMsg& last = grids->back();
  ASSERT_NO_FATAL_FAILURE(expect_grid_is_map(last, *map));
  // The map only grows: the first checkpoint's grid fits inside the last one's.
  EXPECT_LE(grids->front().width * grids->front().height, last.width * last.height);

  auto paths = ros::read_paths(bag.string(), "/path");
  ASSERT_TRUE(paths.has_value()) << paths.status().message();
  ASSERT_EQ(paths->size(), 3u);
  EXPECT_EQ(paths->front().poses.size(), 8u);
  auto ds = io::Dataset::open(data_);
  ASSERT_TRUE(ds.has_value());
  ASSERT_NO_FATAL_FAILURE(expect_path_is_odometry(paths->back(), *ds, 20));
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_NEAR(paths->back().poses[i].yaw_rad, ds->frames()[i].odometry.theta_rad, 1e-9) << i;
  }
  auto markers = ros::read_segment_markers(bag.string(), "/planes");
  ASSERT_TRUE(markers.has_value()) << markers.status().message();
  ASSERT_EQ(markers->size(), 20u);
  // A marker holds a segment for each plane that map.cd has a record of, frame by frame.
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  ASSERT_EQ(cd->frames.size(), markers->size());
  std::size_t segments = 0;
  for (std::size_t i = 0; i < markers->size(); ++i) {
    EXPECT_EQ((*markers)[i].segments.size(), cd->frames[i].objects.size()) << "frame " << i;
    segments += (*markers)[i].segments.size();
  }
  EXPECT_GT(segments, 0u);
}

}  // namespace
}  // namespace stereomap
