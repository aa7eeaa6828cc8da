// `stereomap ros`, the live node, end to end (docs/ros.md): each test starts a ROS master of its
// own (rosmaster, on 127.0.0.1 and a free port, ROS_HOME in a temporary folder), the node, a
// recorder of what the node publishes (`rosbag record`) and a player of a bag written from a
// simulated corridor (`rosbag play`). The node's /map must be `run`'s map.pgm of the same
// frames cell for cell, and its run folder `run`'s to the byte; each bad input is one line.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "stereomap/core/files.h"
#include "stereomap/io/dataset.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/ros/bag_file.h"
#include "tests/child_process.h"
#include "tests/cli_run.h"
#include "tests/ros/dataset_bag.h"
#include "tests/ros/map_checks.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;

// python3-rosbag's programs: `rosbag record` and `rosbag play` are a Python wrapper around them
// whose SIGINT handler fails (Debian 12's 1.15.15), so the tests run them directly.
constexpr const char* kRosbagRecord = "/usr/lib/rosbag/record";
constexpr const char* kRosbagPlay = "/usr/lib/rosbag/play";

std::string text_of(const fs::path& p) {
  auto bytes = read_file(p);
  return bytes.has_value() ? *bytes : std::string();
}

long cd_frames(const fs::path& cd) {
  std::error_code ec;
  if (!fs::exists(cd, ec)) return 0;
  auto f = io::read_plane_data(cd);
  return f.has_value() ? static_cast<long>(f->frames.size()) : 0;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

class LiveNode : public SimulatedCorridorSuite<LiveNode> {
 public:
  static constexpr const char* kFolder = "stereomap_live_node";
  static constexpr int kFrames = 20;

 protected:

  // The test's own master: loopback only (ROS_IP), on a free port, its logs in ROS_HOME.
  void SetUp() override {
    dir_ = root_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_ / "ros_home");
    port_ = free_port();
    uri_ = "http://127.0.0.1:" + std::to_string(port_) + "/";
    setenv("ROS_MASTER_URI", uri_.c_str(), 1);
    setenv("ROS_IP", "127.0.0.1", 1);
    unsetenv("ROS_HOSTNAME");
    setenv("ROS_HOME", (dir_ / "ros_home").c_str(), 1);
    setenv("ROS_LOG_DIR", (dir_ / "ros_home" / "log").c_str(), 1);
    setenv("ROSCONSOLE_STDOUT_LINE_BUFFERED", "1", 1);  // the recorder's lines as they come
    master_ = Child({"/usr/bin/rosmaster", "--core", "-p", std::to_string(port_)}, dir_ / "master.log");
    ASSERT_TRUE(wait_until([&] { return port_open(port_); }, 30))
        << "rosmaster did not listen on " << port_ << ": " << text_of(dir_ / "master.log");
  }
  // Child's destructor kills whatever is left; the master is asked first.
  void TearDown() override {
    node_.stop(SIGINT);
    recorder_.stop(SIGINT);
    master_.stop(SIGTERM);
  }

  void start_recorder() {
    recorder_ = Child({kRosbagRecord, "-O", (dir_ / "published.bag").string(),
                       "/map", "/map_updates", "/path", "/planes"},
                      dir_ / "recorder.log");
    // rosbag record says so once it has subscribed to each topic.
    ASSERT_TRUE(wait_until([&] {
      return text_of(dir_ / "recorder.log").find("Subscribing to /planes") != std::string::npos;
    }, 30)) << text_of(dir_ / "recorder.log");
  }

  void start_node(const std::vector<std::string>& args = {}) {
    std::vector<std::string> argv{STEREOMAP_CLI, "ros", "-q", "-o", (dir_ / "out").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    node_ = Child(argv, dir_ / "node.log");
  }

  // Plays the bag at its recorded rate once the node has subscribed to every topic of it.
  int play(const fs::path& bag) {
    // The node says it is waiting once it has advertised and subscribed; a second more lets the
    // recorder connect to its topics (rosbag record says nothing then), so that the first
    // frame's /planes is recorded too.
    EXPECT_TRUE(wait_until([&] { return node_log().find("waiting for") != std::string::npos; }, 30))
        << node_log();
    std::this_thread::sleep_for(std::chrono::seconds(1));
    Child player({kRosbagPlay, "-q", "--wait-for-subscribers", bag.string()},
                 dir_ / "player.log");
    return player.wait();
  }

  // Starts the node with `args`, plays the bag to it and stops it once it has mapped (or
  // skipped) `frames` frames; fatal failures when the player or the node fail.
  void map_bag(const fs::path& bag, long frames, const std::vector<std::string>& args = {}) {
    start_node(args);
    ASSERT_EQ(play(bag), 0) << text_of(dir_ / "player.log");
    ASSERT_EQ(stop_node_after(frames), 0) << node_log();
  }

  // Waits for the node to have mapped (or skipped) `frames` frames, a little longer for the
  // /map after the last one (published within 1/--map-rate-hz), then stops it with SIGINT.
  int stop_node_after(long frames) {
    EXPECT_TRUE(wait_until([&] { return cd_frames(dir_ / "out" / "map.cd") >= frames; }, 60))
        << cd_frames(dir_ / "out" / "map.cd") << " frames in map.cd: " << node_log();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    return node_.stop(SIGINT);
  }

  int stop_recorder() { return recorder_.stop(SIGINT); }
  std::string node_log() { return text_of(dir_ / "node.log"); }
  nlohmann::json summary() {
    return nlohmann::json::parse(text_of(dir_ / "out" / "summary.json"), nullptr, false);
  }

  fs::path dir_;
  int port_ = 0;
  std::string uri_;
  Child master_, node_, recorder_;
};

TEST_F(LiveNode, MapsTheBagAsRunMapsTheFolder) {
  const fs::path bag = root_ / "corridor.bag";
  ASSERT_TRUE(write_bag_from(data_, bag));
  start_recorder();
  ASSERT_NO_FATAL_FAILURE(map_bag(bag, 20));
  ASSERT_EQ(stop_recorder(), 0) << text_of(dir_ / "recorder.log");

  // Nothing dropped, skipped or refused: the two lines of a start.
  const auto lines = lines_of(node_log());
  ASSERT_EQ(lines.size(), 2u) << node_log();
  EXPECT_EQ(lines[0], "stereomap ros: waiting for /stereo/left/camera_info and "
                      "/stereo/right/camera_info (master " + uri_ + ")");
  EXPECT_EQ(lines[1], "stereomap ros: mapping /stereo/left/image_rect and /stereo/right/image_rect "
                      "(320x240) into " + (dir_ / "out").string());
  const nlohmann::json s = summary();
  EXPECT_EQ(s["frames"], 20);
  EXPECT_EQ(s["skipped_frames"], 0);
  EXPECT_EQ(s["ros"]["dropped_frames"], 0);
  EXPECT_EQ(s["ros"]["master"], uri_);

  // The run folder is `run`'s, to the byte.
  for (const char* f : {"map.pgm", "map.yaml", "detections.pgm", "map.cd"}) {
    EXPECT_TRUE(text_of(folder() / f) == text_of(dir_ / "out" / f)) << f << " differs from run's";
  }

  // The last /map is run's map.pgm, cell for cell.
  const fs::path published = dir_ / "published.bag";
  auto grids = ros::read_occupancy_grids(published.string(), "/map");
  ASSERT_TRUE(grids.has_value()) << grids.status().message();
  ASSERT_FALSE(grids->empty());
  auto map = io::read_ros_map(folder() / "map.yaml");
  ASSERT_TRUE(map.has_value()) << map.status().message();
  const ros::OccupancyGridMsg& last = grids->back();
  ASSERT_NO_FATAL_FAILURE(expect_grid_is_map(last, *map));
  EXPECT_EQ(last.frame_id, "map");

  // The path: every frame's odometry, as the data set has it.
  auto paths = ros::read_paths(published.string(), "/path");
  ASSERT_TRUE(paths.has_value()) << paths.status().message();
  ASSERT_FALSE(paths->empty());
  auto ds = io::Dataset::open(data_);
  ASSERT_TRUE(ds.has_value());
  ASSERT_NO_FATAL_FAILURE(expect_path_is_odometry(paths->back(), *ds, 20));
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(paths->back().poses[i].stamp_ns, stamp_of(ds->frames()[i].time_s)) << i;
  }

  // A marker per frame, with a segment per plane map.cd has.
  auto markers = ros::read_segment_markers(published.string(), "/planes");
  ASSERT_TRUE(markers.has_value()) << markers.status().message();
  ASSERT_EQ(markers->size(), 20u);
  auto cd = io::read_plane_data(folder() / "map.cd");
  ASSERT_TRUE(cd.has_value());
  std::sort(markers->begin(), markers->end(),
            [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; });
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ((*markers)[i].segments.size(), cd->frames[i].objects.size()) << "frame " << i;
  }

  // /map_updates: each /map with the updates stamped after it (up to the next /map) applied is
  // the next /map, over the cells both hold.
  auto updates = ros::read_occupancy_grid_updates(published.string(), "/map_updates");
  ASSERT_TRUE(updates.has_value()) << updates.status().message();
  EXPECT_GT(updates->size(), 0u);
  std::sort(grids->begin(), grids->end(),
            [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; });
  long compared = 0, differing = 0, applied = 0;
  for (std::size_t k = 0; k + 1 < grids->size(); ++k) {
    ros::OccupancyGridMsg g = (*grids)[k];
    const ros::OccupancyGridMsg& next = (*grids)[k + 1];
    for (const ros::OccupancyGridUpdateMsg& u : *updates) {
      if (u.stamp_ns <= g.stamp_ns || u.stamp_ns > next.stamp_ns) continue;
      ASSERT_LE(u.x + u.width, g.width);
      ASSERT_LE(u.y + u.height, g.height);
      for (int y = 0; y < u.height; ++y)
        for (int x = 0; x < u.width; ++x)
          g.data[static_cast<std::size_t>((u.y + y) * g.width + u.x + x)] =
              u.data[static_cast<std::size_t>(y * u.width + x)];
      ++applied;
    }
    const double res = g.resolution_m;
    const int dx = static_cast<int>(std::lround((g.origin_x_m - next.origin_x_m) / res));
    const int dy = static_cast<int>(std::lround((g.origin_y_m - next.origin_y_m) / res));
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= next.width || ny >= next.height) continue;
        ++compared;
        differing += g.data[static_cast<std::size_t>(y * g.width + x)] !=
                     next.data[static_cast<std::size_t>(ny * next.width + nx)];
      }
    }
  }
  EXPECT_GT(applied, 0);
  EXPECT_GT(compared, 0);
  EXPECT_EQ(differing, 0);
}

TEST_F(LiveNode, RosParametersOverrideTheConfigWithTheSameKeys) {
  const fs::path config = dir_ / "every8.yaml";
  ASSERT_TRUE(write_file_atomically(config, "preset: default\ncheckpoint_every_frames: 8\n"));
  const fs::path bag = root_ / "params.bag";
  ASSERT_TRUE(write_bag_from(data_, bag));
  ASSERT_NO_FATAL_FAILURE(map_bag(
      bag, 20,
      {"--config", config.string(), "_checkpoint_every_frames:=5", "_matcher/max_disparity:=40"}));
  const nlohmann::json s = summary();
  EXPECT_EQ(s["settings"]["checkpoint_every_frames"], 5) << s["settings"].dump();
  EXPECT_EQ(s["settings"]["matcher"]["max_disparity"], 40) << s["settings"].dump();
}

TEST_F(LiveNode, ABadParameterIsOneLine) {
  start_node({"_matcher/max_disparity:=300"});
  EXPECT_EQ(node_.wait(), 2);
  EXPECT_EQ(node_log(), "stereomap ros: ROS parameters (~ = /stereomap/): matcher.max_disparity "
                        "= 300: must be in [1, 255]\n");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(LiveNode, NoMasterIsOneLine) {
  const std::string nobody = "http://127.0.0.1:" + std::to_string(free_port()) + "/";
  setenv("ROS_MASTER_URI", nobody.c_str(), 1);
  start_node();
  EXPECT_EQ(node_.wait(), 2);
  EXPECT_EQ(node_log(), "stereomap ros: the ROS master at " + nobody +
                            " (ROS_MASTER_URI) does not answer: start roscore, or set "
                            "ROS_MASTER_URI to a running one\n");
}

TEST_F(LiveNode, ImagesOfAnotherSizeAreSkippedAndCounted) {
  const fs::path bag = root_ / "sizes.bag";
  ASSERT_TRUE(write_bag_from(data_, bag, right_image_of_another_size_at_frame_5()));
  ASSERT_NO_FATAL_FAILURE(map_bag(bag, 19));
  const auto lines = lines_of(node_log());
  ASSERT_EQ(lines.size(), 3u) << node_log();
  EXPECT_EQ(lines[2], "stereomap ros: skipped frame 5: /stereo/right/image_rect at "
                      "1700000000.500000000 s: is 640x480, the camera_info says 320x240");
  const nlohmann::json s = summary();
  EXPECT_EQ(s["frames"], 19);
  EXPECT_EQ(s["skipped_frames"], 1);
}

TEST_F(LiveNode, MissingCameraInfoIsOneLine) {
  const fs::path bag = root_ / "no_info.bag";
  ASSERT_TRUE(write_bag_from(data_, bag, {.camera_info = false}));
  start_node({"--camera-info-wait-s", "0.5"});
  play(bag);
  EXPECT_EQ(node_.wait(), 2);
  const auto lines = lines_of(node_log());
  ASSERT_EQ(lines.size(), 2u) << node_log();
  EXPECT_TRUE(std::regex_match(
      lines[1], std::regex("stereomap ros: /stereo/left/camera_info: no sensor_msgs/CameraInfo in "
                           "0\\.5 s while [0-9]+ image pairs came on /stereo/left/image_rect and "
                           "/stereo/right/image_rect: the rig \\(fx, cx, cy, baseline\\) comes "
                           "from it; see --left-info-topic, --right-info-topic")))
      << lines[1];
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(LiveNode, UnrectifiedCameraInfoIsOneLine) {
  const fs::path bag = root_ / "raw_info.bag";
  ASSERT_TRUE(write_bag_from(data_, bag, unrectified_right_info()));
  start_node();
  play(bag);
  EXPECT_EQ(node_.wait(), 2);
  const auto lines = lines_of(node_log());
  ASSERT_EQ(lines.size(), 2u) << node_log();
  EXPECT_EQ(lines[1], std::string("stereomap ros: /stereo/left/camera_info and "
                                  "/stereo/right/camera_info: ") +
                          kUnrectifiedRefusal);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(LiveNode, OdometryBackInTimeIsOneLineAndIgnored) {
  const fs::path bag = root_ / "odom_back.bag";
  BagEdits edits;
  edits.odometry = [](int i, ros::PlanarPoseMsg& p) {
    if (i == 10) p.stamp_ns = stamp_of(0.85);  // before frame 9's, at 0.9 s
  };
  ASSERT_TRUE(write_bag_from(data_, bag, edits));
  ASSERT_NO_FATAL_FAILURE(map_bag(bag, 20));
  const auto lines = lines_of(node_log());
  ASSERT_EQ(lines.size(), 3u) << node_log();
  EXPECT_EQ(lines[2], "stereomap ros: /odom: a message stamped 1700000000.850000000 s came after "
                      "one stamped 1700000000.900000000 s: odometry must not go back in time; "
                      "ignored (1 so far)");
  const nlohmann::json s = summary();
  EXPECT_EQ(s["frames"], 20);
  EXPECT_EQ(s["ros"]["odometry_back_in_time"], 1);
}

}  // namespace
}  // namespace stereomap
