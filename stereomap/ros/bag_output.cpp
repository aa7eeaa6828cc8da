#include "stereomap/ros/bag_output.h"

#include <chrono>
#include <cmath>

namespace stereomap::ros {

OccupancyGridMsg occupancy_grid_of(const io::RosMap& map, std::uint64_t stamp_ns,
                                   const std::string& frame_id) {
  OccupancyGridMsg g;
  g.stamp_ns = stamp_ns;
  g.frame_id = frame_id;
  g.resolution_m = map.resolution_m;
  g.width = map.cells.width();
  g.height = map.cells.height();
  g.origin_x_m = map.origin_x_m;
  g.origin_y_m = map.origin_y_m;
  g.data.reserve(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height));
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const std::uint8_t v = map.cells(x, y);
      g.data.push_back(v == io::kPgmOccupied ? std::int8_t{100}
                       : v == io::kPgmFree   ? std::int8_t{0}
                                             : std::int8_t{-1});
    }
  }
  return g;
}

Expected<BagOutput> BagOutput::create(const std::filesystem::path& bag, BagOutputOptions options) {
  if (options.start_ns == 0) {
    options.start_ns = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(
            std::chrono::system_clock::now().time_since_epoch())
            .count());
  }
  auto w = BagWriter::create(bag.string());
  if (!w) return w.status();
  return BagOutput(std::move(*w), std::move(options));
}

Status BagOutput::add_frame(double time_s, const Pose2D& robot,
                            const std::vector<mapping::WorldSegment>& segments) {
  const std::uint64_t stamp =
      options_.start_ns + static_cast<std::uint64_t>(std::llround(std::max(0.0, time_s) * 1e9));
  last_stamp_ns_ = stamp;
  path_.poses.push_back({stamp, robot.x_mm / 1000.0, robot.y_mm / 1000.0, robot.theta_rad});
  SegmentsMarkerMsg m;
  m.stamp_ns = stamp;
  m.frame_id = options_.frame_id;
  // One id: each frame's marker replaces the last one's in rviz, as the planes are per frame.
  m.id = 0;
  for (const mapping::WorldSegment& s : segments) {
    m.segments.push_back({s.a_mm.x / 1000.0, s.a_mm.y / 1000.0, s.b_mm.x / 1000.0, s.b_mm.y / 1000.0});
  }
  return writer_.write(options_.planes_topic, m);
}

Status BagOutput::add_map(const io::RosMap& map) {
  const std::uint64_t stamp = last_stamp_ns_ ? last_stamp_ns_ : options_.start_ns;
  if (map.cells.width() > 0 && map.cells.height() > 0) {
    STEREOMAP_RETURN_IF_ERROR(
        writer_.write(options_.map_topic, occupancy_grid_of(map, stamp, options_.frame_id)));
  }
  path_.stamp_ns = stamp;
  path_.frame_id = options_.frame_id;
  return writer_.write(options_.path_topic, path_);
}

Status BagOutput::close() { return writer_.close(); }

}  // namespace stereomap::ros
