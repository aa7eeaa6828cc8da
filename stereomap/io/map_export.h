#pragma once
// Grids to files and back. ROS map_server maps (map.pgm + map.yaml through io/ros_map.h) in the
// trinary convention: occupied 0, free 254, unknown 205, with occupied_thresh 0.65 and
// free_thresh 0.196; and map.png, a picture in the style of the thesis's figures: grid lines
// every metre, axes in hundreds of mm, the robot's path in blue, detections in black and the
// probabilistic overlay in greys. Formats: docs/formats.md#ros-maps and #mappng.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/mapping/grid.h"
#include "stereomap/mapping/occupancy.h"
#include "stereomap/mapping/sonar.h"

namespace stereomap::io {

/// The occupancy grid over `box` as a trinary ROS map: p > occupied_thresh → 0, p < free_thresh
/// → 254, otherwise and unknown → 205. The origin is the world position of the box's lower-left
/// corner, so cell (i, j) of the map is world cell (box.min_x + i, box.min_y + j).
RosMap occupancy_to_ros_map(const mapping::OccupancyGrid& grid, const mapping::CellBox& box);
/// The same for the sonar certainty grid.
RosMap sonar_to_ros_map(const mapping::SonarGrid& grid, const mapping::CellBox& box);
/// Detections over `box`: cells hit at least once → 0 (occupied), all others → 205 (unknown).
RosMap detections_to_ros_map(const mapping::DetectionGrid& grid, const mapping::CellBox& box);

/// The world cells a ROS map covers at `resolution_mm`; fails (naming `name`) when its
/// resolution differs, its yaw is not 0 or its origin is not on the world cell grid.
Expected<mapping::CellBox> ros_map_cells(const RosMap& map, double resolution_mm,
                                         const std::string& name);

/// Adds a ROS map's evidence to `grid` (for merging maps): with map_server's trinary reading of
/// each pixel (p = (255 − v)/255; p > occupied_thresh occupied, p < free_thresh free, else
/// unknown), an occupied cell adds the grid's upper clamp in log-odds, a free cell its lower
/// clamp, an unknown cell nothing.
Status add_ros_map(const RosMap& map, const std::string& name, mapping::OccupancyGrid& grid);
/// The same for a sonar grid.
Status add_ros_map(const RosMap& map, const std::string& name, mapping::SonarGrid& grid);
/// Adds one detection to `grid` for every occupied cell of `map` (union of detections).
Status add_ros_map(const RosMap& map, const std::string& name, mapping::DetectionGrid& grid);

/// What map.png shows; any layer may be absent.
struct MapPicture {
  const mapping::OccupancyGrid* overlay = nullptr;      ///< greys
  const mapping::DetectionGrid* detections = nullptr;   ///< black cells
  std::vector<std::vector<Point2>> robot_paths;         ///< blue, world mm, one per run
  mapping::CellBox box;  ///< cells to show; empty = all layers' bounds and paths, plus a margin
};

struct MapPngOptions {
  int pixels_per_cell = 4;     ///< picture scale; [1, 32]; lowered to respect max_side_px
  int max_side_px = 4000;      ///< the plot's longest side in pixels; [100, 20000]
  int margin_cells = 5;        ///< margin around the automatic box; [0, 1000]
};

/// Messages name the field: `png.pixels_per_cell = 0: must be in [1, 32]`.
[[nodiscard]] Status validate(const MapPngOptions& options);

/// Renders the picture (8-bit BGR). `resolution_mm` is the cell size of the layers.
Expected<cv::Mat> render_map(const MapPicture& picture, double resolution_mm,
                             const MapPngOptions& options = {});

/// Renders and writes a PNG atomically (temporary file, then rename).
Status write_map_png(const std::filesystem::path& path, const MapPicture& picture,
                     double resolution_mm, const MapPngOptions& options = {});

}  // namespace stereomap::io
