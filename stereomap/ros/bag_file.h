#pragma once
// ROS 1 bag files through Debian's rosbag_storage C++ API, behind plain types. Debian 12's
// generated ROS 1 messages need C++17 (they use std::allocator<void>::rebind, which C++20
// removed), so this header includes no ROS header and nothing of stereomap that needs C++20:
// bag_file.cpp is the one C++17 translation unit that reads and writes messages, and the rest of
// stereomap (C++20) sees only the structs below. Lengths here are ROS's metres and radians;
// stamps are nanoseconds since the epoch (ros::Time::toNSec).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereomap/core/status.h"

namespace rosbag {
class MessageInstance;
}

namespace stereomap::ros {

/// A topic of a bag: its name, message type ("sensor_msgs/Image") and message count.
struct BagTopic {
  std::string name;
  std::string type;
  long messages = 0;
  std::uint64_t begin_ns = 0;  ///< record times of its first and last message
  std::uint64_t end_ns = 0;
};

/// sensor_msgs/CameraInfo, the fields stereomap uses.
struct CameraInfoMsg {
  std::uint64_t stamp_ns = 0;
  std::string frame_id;
  int width = 0;
  int height = 0;
  std::string distortion_model;
  std::vector<double> D;
  std::array<double, 9> K{};
  std::array<double, 9> R{};
  std::array<double, 12> P{};
};

/// An image message: sensor_msgs/Image (raw pixels with their encoding) or
/// sensor_msgs/CompressedImage (file bytes with their format).
struct ImageMsg {
  std::uint64_t stamp_ns = 0;
  std::string frame_id;
  bool compressed = false;
  std::string encoding;  ///< Image: "mono8", "bgr8", ...; CompressedImage: its format field
  int width = 0;         ///< Image only
  int height = 0;
  int step = 0;
  std::vector<std::uint8_t> data;  ///< pixels (Image) or the file's bytes (CompressedImage)
};

/// A planar pose at a stamp: nav_msgs/Odometry's pose or one tf transform, reduced to the floor
/// (x, y in metres, yaw from the quaternion).
struct PlanarPoseMsg {
  std::uint64_t stamp_ns = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// One geometry_msgs/TransformStamped of /tf or /tf_static.
struct TransformMsg {
  std::uint64_t stamp_ns = 0;
  std::string parent;  ///< header.frame_id
  std::string child;   ///< child_frame_id
  std::array<double, 3> translation_m{};
  std::array<double, 4> rotation_xyzw{0, 0, 0, 1};
};

/// The header of the messages stereomap publishes, which are in the map frame.
struct MapHeader {
  std::uint64_t stamp_ns = 0;
  std::string frame_id = "map";
};

/// nav_msgs/OccupancyGrid: cells row by row from the lower-left one, -1 unknown, 0..100.
struct OccupancyGridMsg : MapHeader {
  double resolution_m = 0.1;
  int width = 0, height = 0;  ///< cells
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  std::vector<std::int8_t> data;
};

/// map_msgs/OccupancyGridUpdate: a rectangle of an OccupancyGrid's cells, (x, y) the cell of
/// the last full grid that its first cell replaces.
struct OccupancyGridUpdateMsg : MapHeader {
  int x = 0, y = 0;
  int width = 0, height = 0;  ///< cells
  std::vector<std::int8_t> data;
};

/// nav_msgs/Path of planar poses.
struct PathMsg : MapHeader {
  std::vector<PlanarPoseMsg> poses;
};

/// One visualization_msgs/Marker LINE_LIST of floor segments (x0, y0, x1, y1 in metres), as a
/// MarkerArray of one marker per frame: the planes a frame saw.
struct SegmentsMarkerMsg : MapHeader {
  std::string ns = "planes";
  int id = 0;
  std::vector<std::array<double, 4>> segments;
};

/// Reads a bag. Errors name the file; rosbag's exceptions do not leave this class.
class BagReader {
 public:
  static Expected<BagReader> open(const std::string& path);
  BagReader(BagReader&&) noexcept;
  BagReader& operator=(BagReader&&) noexcept;
  ~BagReader();

  [[nodiscard]] const std::string& path() const;
  /// Every topic in the bag, sorted by name.
  [[nodiscard]] const std::vector<BagTopic>& topics() const;
  /// The topic's message type, empty when the bag has no such topic.
  [[nodiscard]] std::string type_of(const std::string& topic) const;

  /// The first message of a sensor_msgs/CameraInfo topic; nullopt when the topic has none.
  Expected<std::optional<CameraInfoMsg>> first_camera_info(const std::string& topic) const;
  /// Every nav_msgs/Odometry message of `topic`, in the order recorded, as planar poses.
  Expected<std::vector<PlanarPoseMsg>> odometry(const std::string& topic) const;
  /// Every transform of the tf2_msgs/TFMessage topic (e.g. /tf_static), in bag order.
  Expected<std::vector<TransformMsg>> transforms(const std::string& topic) const;

  /// Starts reading the two image topics (sensor_msgs/Image or CompressedImage each) in the
  /// bag's time order; next_image() then returns them one by one with their topic.
  Status start_images(const std::string& left_topic, const std::string& right_topic);
  /// The next image message and whether it is the left one; nullopt at the end.
  Expected<std::optional<std::pair<bool, ImageMsg>>> next_image();

 private:
  struct State;
  explicit BagReader(std::unique_ptr<State> state);
  // rosbag::MessageInstance, declared here without ROS's headers.
  Expected<std::optional<std::pair<bool, ImageMsg>>> read_image(
      const ::rosbag::MessageInstance& m) const;
  std::unique_ptr<State> state_;
};

/// Writes a bag: whole messages, closed by close() or the destructor. Errors name the file.
class BagWriter {
 public:
  /// Creates (or replaces) `path`.
  static Expected<BagWriter> create(const std::string& path);
  BagWriter(BagWriter&&) noexcept;
  BagWriter& operator=(BagWriter&&) noexcept;
  ~BagWriter();

  Status write(const std::string& topic, const CameraInfoMsg& msg);
  Status write(const std::string& topic, const ImageMsg& msg);
  /// nav_msgs/Odometry with `frame_id` (odom) and `child_frame_id` (base_link), recorded at
  /// `record_ns` (0: at its stamp; a recorder's clock differs from the stamps it records).
  Status write_odometry(const std::string& topic, const PlanarPoseMsg& msg,
                        const std::string& frame_id, const std::string& child_frame_id,
                        std::uint64_t record_ns = 0);
  /// A tf2_msgs/TFMessage of these transforms, written at `stamp_ns`.
  Status write(const std::string& topic, std::uint64_t stamp_ns,
               const std::vector<TransformMsg>& transforms);
  Status write(const std::string& topic, const OccupancyGridMsg& msg);
  Status write(const std::string& topic, const PathMsg& msg);
  Status write(const std::string& topic, const SegmentsMarkerMsg& msg);
  Status close();

 private:
  struct State;
  explicit BagWriter(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

/// Reads back what BagWriter writes for maps: every nav_msgs/OccupancyGrid of `topic`, every
/// nav_msgs/Path, every marker (for tests and tools).
Expected<std::vector<OccupancyGridMsg>> read_occupancy_grids(const std::string& path,
                                                             const std::string& topic);
Expected<std::vector<OccupancyGridUpdateMsg>> read_occupancy_grid_updates(
    const std::string& path, const std::string& topic);
Expected<std::vector<PathMsg>> read_paths(const std::string& path, const std::string& topic);
Expected<std::vector<SegmentsMarkerMsg>> read_segment_markers(const std::string& path,
                                                              const std::string& topic);

}  // namespace stereomap::ros
