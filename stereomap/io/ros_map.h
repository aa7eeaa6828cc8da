#pragma once
// Occupancy maps in the ROS map_server convention: an 8-bit PGM (P5) whose first row is the
// top of the map (largest y) and a YAML file with image, resolution (m/cell), origin [x, y, yaw]
// of the lower-left cell's corner, negate, occupied_thresh and free_thresh.

#include <filesystem>
#include <string>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::io {

/// Cell values in map.pgm as map_server reads them with negate 0.
inline constexpr std::uint8_t kPgmOccupied = 0;
inline constexpr std::uint8_t kPgmFree = 254;
inline constexpr std::uint8_t kPgmUnknown = 205;

/// A raster map: `cells(x, y)` is the cell x to the right and y **up** from the origin cell
/// (so row 0 of `cells` is the bottom of the map; the writer flips it for the PGM).
struct RosMap {
  Image<std::uint8_t> cells;   ///< PGM values (kPgmOccupied / kPgmFree / kPgmUnknown or greys)
  double resolution_m = 0.1;   ///< cell side in metres
  double origin_x_m = 0.0;     ///< world x of the lower-left corner of cell (0, 0)
  double origin_y_m = 0.0;     ///< world y of the same corner
  double origin_yaw_rad = 0.0;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
};

/// Writes `<stem>.pgm` and `<stem>.yaml` (each atomically). The YAML's `image` is the PGM's
/// file name, relative, as map_server expects.
Status write_ros_map(const std::filesystem::path& stem, const RosMap& map);

/// Reads a map_server YAML and the PGM it names (relative to the YAML's folder).
Expected<RosMap> read_ros_map(const std::filesystem::path& yaml_path);

}  // namespace stereomap::io
