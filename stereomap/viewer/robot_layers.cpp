#include "stereomap/viewer/robot_layers.h"

#include <cmath>

#include "stereomap/core/number_text.h"
#include "stereomap/viewer/live_channel.h"

namespace stereomap::viewer {

void RobotLayers::update(const std::string& id, std::int64_t frames,
                         std::optional<Pose2D> fleet_pose) {
  std::lock_guard lock(mutex_);
  RobotLayer& r = robots_[id];
  r.id = id;
  r.frames = frames;
  if (fleet_pose) r.fleet_pose = fleet_pose;
}

void RobotLayers::map_written() {
  std::lock_guard lock(mutex_);
  ++map_version_;
}

std::vector<RobotLayer> RobotLayers::robots() const {
  std::lock_guard lock(mutex_);
  std::vector<RobotLayer> out;
  out.reserve(robots_.size());
  for (const auto& [id, r] : robots_) out.push_back(r);
  return out;
}

std::int64_t RobotLayers::map_version() const {
  std::lock_guard lock(mutex_);
  return map_version_;
}

std::string RobotLayers::json(std::int64_t live_next_seq) const {
  std::lock_guard lock(mutex_);
  std::string out = "{\"resolution_mm\":" + exact_number_text(resolution_mm_) +
                    ",\"map_version\":" + std::to_string(map_version_) +
                    ",\"live_next_seq\":" + std::to_string(live_next_seq) + ",\"robots\":[";
  bool first = true;
  for (const auto& [id, r] : robots_) {
    if (!first) out += ',';
    first = false;
    out += "{\"id\":" + json_quoted(id) + ",\"cd\":" + json_quoted("robots/" + id + "/map.cd") +
           ",\"frames\":" + std::to_string(r.frames) + ",\"fleet_pose\":";
    if (r.fleet_pose) {
      // Degrees to 1e-9, so that a pose given as 180 reads back as 180, not 179.99999999999997.
      const double deg = std::round(rad_to_deg(r.fleet_pose->theta_rad) * 1e9) / 1e9;
      out += "{\"x_mm\":" + exact_number_text(r.fleet_pose->x_mm) +
             ",\"y_mm\":" + exact_number_text(r.fleet_pose->y_mm) +
             ",\"theta_deg\":" + exact_number_text(deg) + "}";
    } else {
      out += "null";
    }
    out += '}';
  }
  out += "]}";
  return out;
}

}  // namespace stereomap::viewer
