#pragma once
// From ROS messages (as bag_file.h's plain structs) to what the pipeline maps: the gray image of
// an Image or CompressedImage message, and the robot's pose at an image's stamp from the
// odometry messages around it. Shared by the bag reader (bag_input.cpp) and the live node
// (live_node.cpp), so that a bag and the same messages live make the same frames.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/ros/bag_file.h"

namespace stereomap::ros {

/// Bag values go through metres, radians and quaternions; kept to 1e-6 of stereomap's units
/// (mm, degrees), a value written from a data set reads back as the same double.
double snap_micro(double v);

/// "1700000000.500000000 s".
std::string seconds_text(std::uint64_t ns);

/// The 8-bit gray image of `m` (mono8, 8UC1, bgr8, rgb8, or a CompressedImage that decodes),
/// which must be width × height; errors start with `name` (the bag or topic and the stamp).
Expected<cv::Mat> gray_of_image(const ImageMsg& m, int width, int height, const std::string& name);

/// The robot's pose at a stamp: the odometry message with that stamp, or the straight line
/// between the two around it (the heading along the shorter way); outside their span nothing.
class PoseTrack {
 public:
  PoseTrack() = default;
  explicit PoseTrack(const std::vector<PlanarPoseMsg>& poses) : poses_(poses.begin(), poses.end()) {}

  /// Appends a pose; false (and nothing kept) when it is stamped before the last one.
  bool add(const PlanarPoseMsg& pose);
  [[nodiscard]] std::optional<Pose2D> at(std::uint64_t ns) const;
  /// Drops the poses no stamp at or after `ns` needs (the last one before it stays).
  void forget_before(std::uint64_t ns);
  [[nodiscard]] bool empty() const { return poses_.empty(); }
  [[nodiscard]] const PlanarPoseMsg& last() const { return poses_.back(); }
  /// "A s to B s".
  [[nodiscard]] std::string span() const;

 private:
  std::deque<PlanarPoseMsg> poses_;
};

}  // namespace stereomap::ros
