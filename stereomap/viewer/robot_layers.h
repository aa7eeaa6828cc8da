#pragma once
// A fleet master's page (`stereomap master --serve`, docs/viewer.md "Fleet master"): one layer
// per robot, each the robot's frames in robots/ID/map.cd of the served folder, placed in the
// fleet frame by the robot's fleet pose. The server answers /api/robots from it; the master's
// message thread updates it while the server's threads read it.

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "stereomap/core/geometry.h"

namespace stereomap::viewer {

/// One robot as its page layer needs it.
struct RobotLayer {
  std::string id;                    ///< the robot id; its frames are robots/ID/map.cd
  std::int64_t frames = 0;           ///< frames in robots/ID/map.cd
  std::optional<Pose2D> fleet_pose;  ///< its world frame in the fleet frame; none until known
};

/// The robots of a master, thread-safe. Made once and shared with the server.
class RobotLayers {
 public:
  explicit RobotLayers(double resolution_mm) : resolution_mm_(resolution_mm) {}

  /// Adds or updates robot `id`. Call it before the robot's frame is pushed to the live
  /// channel: a page that read /api/robots then knows every robot of the frames before the
  /// channel's next sequence number, which the same answer gives.
  void update(const std::string& id, std::int64_t frames, std::optional<Pose2D> fleet_pose);
  /// The master map's files were rewritten (a checkpoint): pages reload them.
  void map_written();

  [[nodiscard]] std::vector<RobotLayer> robots() const;
  [[nodiscard]] std::int64_t map_version() const;

  /// /api/robots: `{"resolution_mm":100,"map_version":K,"live_next_seq":N,"robots":[{"id":"a",
  /// "cd":"robots/a/map.cd","frames":17,"fleet_pose":{"x_mm":0,"y_mm":3000,"theta_deg":180}},…]}`
  /// (fleet_pose null while unknown), robots sorted by id. `live_next_seq` is the caller's (the
  /// channel's next sequence number, read before this call).
  [[nodiscard]] std::string json(std::int64_t live_next_seq) const;

 private:
  const double resolution_mm_;
  mutable std::mutex mutex_;
  std::map<std::string, RobotLayer> robots_;
  std::int64_t map_version_ = 0;
};

}  // namespace stereomap::viewer
