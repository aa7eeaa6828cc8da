#pragma once
// `run --bag-out FILE.bag`: a run as ROS messages, for rviz or Foxglove to play (docs/ros.md).
// /map (nav_msgs/OccupancyGrid, cell for cell map.pgm) at every checkpoint and at the end,
// /path (nav_msgs/Path) with it, and /planes (visualization_msgs/Marker, a LINE_LIST of the
// frame's planes on the floor) for every frame. The frame of all of them is stereomap's world,
// which is the odometry's frame.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/mapping/projection.h"
#include "stereomap/ros/bag_file.h"

namespace stereomap::ros {

struct BagOutputOptions {
  std::string map_topic = "/map";
  std::string path_topic = "/path";
  std::string planes_topic = "/planes";
  std::string frame_id = "map";
  /// Stamp of the frame at time_s 0, ns since the epoch; 0 = the wall clock when created.
  std::uint64_t start_ns = 0;
};

/// A map_server map as an OccupancyGrid: 0 (occupied) → 100, 254 (free) → 0, other values
/// (205, unknown) → −1; rows from the bottom, as both conventions have them.
OccupancyGridMsg occupancy_grid_of(const io::RosMap& map, std::uint64_t stamp_ns,
                                   const std::string& frame_id);

class BagOutput {
 public:
  /// Creates the bag (as FILE.bag.active until close(), as rosbag record does).
  static Expected<BagOutput> create(const std::filesystem::path& bag, BagOutputOptions options = {});

  /// One mapped frame: its pose joins the path, its planes are written as a marker.
  Status add_frame(double time_s, const Pose2D& robot,
                   const std::vector<mapping::WorldSegment>& segments);
  /// A checkpoint: the map as it is now (run's map_of_run) and the path so far.
  Status add_map(const io::RosMap& map);
  Status close();

 private:
  BagOutput(BagWriter writer, BagOutputOptions options)
      : writer_(std::move(writer)), options_(std::move(options)) {}
  BagWriter writer_;
  BagOutputOptions options_;
  PathMsg path_;
  std::uint64_t last_stamp_ns_ = 0;
};

}  // namespace stereomap::ros
