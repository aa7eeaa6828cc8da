#pragma once
// Ground-truth maps of a simulated run (contracts.md cell convention: cell (i, j) covers
// [i·res, (i+1)·res) × [j·res, (j+1)·res) in world mm).
//   gt/map: every cell touched by a wall (doorway openings excluded) or a box footprint is
//     occupied; cells reachable from the path's start without crossing one are free; the rest
//     (outside the building) unknown.
//   gt/visible: occupied where the left camera's pixel-centre rays actually hit a wall or a box
//     within the visible range, free where they hit floor within it (and the map says free),
//     unknown elsewhere. So recall can be scored against what the camera could have seen.

#include <cstdint>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/sim/renderer.h"
#include "stereomap/sim/scene.h"
#include "stereomap/sim/world.h"

namespace stereomap::sim {

/// Counts from accumulating visibility.
struct VisibilityStats {
  long cells_seen_occupied = 0;
  long cells_seen_free = 0;
  long seen_outside_map = 0;  ///< occupied sightings in cells the full map does not occupy
};

class GroundTruth {
 public:
  /// Rasterises `world` at `spec.resolution_mm`, over its bounds plus a 1 m margin.
  static GroundTruth create(const World& world, const Scene& scene);

  /// Adds what the left camera saw in `frame` (its centre-ray hits).
  void add_view(const StereoRender& frame);

  /// The full map and the visible map in the ROS map_server convention.
  [[nodiscard]] io::RosMap full_map() const;
  [[nodiscard]] io::RosMap visible_map() const;
  [[nodiscard]] VisibilityStats stats() const;

  /// Cell grid geometry: world cell of map cell (0, 0), size.
  [[nodiscard]] int origin_i() const { return oi_; }
  [[nodiscard]] int origin_j() const { return oj_; }
  [[nodiscard]] int width() const { return w_; }
  [[nodiscard]] int height() const { return h_; }
  /// Cell states: 0 unknown, 1 free, 2 occupied (y up).
  [[nodiscard]] const Image<std::uint8_t>& full_cells() const { return full_; }
  [[nodiscard]] const Image<std::uint8_t>& visible_cells() const { return visible_; }

 private:
  GroundTruth() = default;
  io::RosMap to_ros(const Image<std::uint8_t>& cells) const;
  double res_ = 100.0;
  double range_mm_ = 5000.0;
  int oi_ = 0, oj_ = 0, w_ = 0, h_ = 0;
  Image<std::uint8_t> full_, visible_;
  long outside_ = 0;
};

}  // namespace stereomap::sim
