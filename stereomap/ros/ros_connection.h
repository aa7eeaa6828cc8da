#pragma once
// The live node's link to a running ROS 1 system through roscpp, behind plain types (like
// bag_file.h: roscpp's generated messages need C++17, so ros_connection.cpp is the one C++17
// file of the node and this header includes no ROS header). It subscribes to the stereo pair
// (message_filters, approximate time), the two CameraInfo topics, the odometry and /tf_static,
// hands each message to a callback on its one spinner thread, and publishes what the node maps.

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "stereomap/core/status.h"
#include "stereomap/ros/bag_file.h"
#include "stereomap/ros/bag_topics.h"

namespace stereomap::ros {

struct RosConnectionOptions {
  std::string node_name = "stereomap";
  /// roscpp's command-line arguments: `from:=to` remaps a name, `_key:=value` sets a private
  /// parameter, as for any ROS node.
  std::vector<std::pair<std::string, std::string>> remappings;
  BagTopicOptions topics;  ///< the input topics, as for a bag
  std::string map_topic = "/map";                  ///< nav_msgs/OccupancyGrid, latched
  std::string map_updates_topic = "/map_updates";  ///< map_msgs/OccupancyGridUpdate
  std::string path_topic = "/path";                ///< nav_msgs/Path
  std::string planes_topic = "/planes";            ///< visualization_msgs/Marker
  /// Messages message_filters keeps per image topic while it looks for a pair; [1, 1000].
  int sync_queue = 10;
  /// Left and right stamps further apart than this are never a pair, seconds; (0, 1].
  double max_pair_interval_s = 0.01;
};

/// What arrives, each on the connection's one spinner thread, in arrival order.
struct RosCallbacks {
  std::function<void(ImageMsg&& left, ImageMsg&& right)> on_pair;
  std::function<void(bool right, CameraInfoMsg&& info)> on_camera_info;
  std::function<void(const PlanarPoseMsg& odometry)> on_odometry;
  std::function<void(std::vector<TransformMsg>&& transforms)> on_tf_static;
};

class RosConnection {
 public:
  /// Starts roscpp as node `options.node_name` (ros::init without its SIGINT handler: the
  /// caller handles signals) and checks that the master of ROS_MASTER_URI answers; the error
  /// names the URI.
  static Expected<std::unique_ptr<RosConnection>> start(const RosConnectionOptions& options);
  ~RosConnection();  ///< ros::shutdown
  RosConnection(const RosConnection&) = delete;
  RosConnection& operator=(const RosConnection&) = delete;

  /// The master's URI (ROS_MASTER_URI).
  [[nodiscard]] std::string master_uri() const;
  /// The node's private parameters (~, i.e. /stereomap/...) as a YAML mapping, "{}" when none.
  [[nodiscard]] Expected<std::string> private_parameters_yaml() const;
  /// Subscribes (images of a topic ending in /compressed as sensor_msgs/CompressedImage, else
  /// sensor_msgs/Image) and starts the spinner thread; `callbacks` must outlive the connection.
  Status subscribe(const RosCallbacks& callbacks);

  void publish(const OccupancyGridMsg& map);
  void publish(const OccupancyGridUpdateMsg& update);
  void publish(const PathMsg& path);
  void publish(const SegmentsMarkerMsg& planes);

 private:
  struct State;
  explicit RosConnection(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace stereomap::ros
