#pragma once
// Reading what `stereomap eval` compares: a run folder's ROS maps (map, detections, sonar) and a
// simulated data set's ground truth (gt/map, gt/visible, gt/doorways.csv), turned into the
// trinary world-cell rasters of mapping/map_metrics.h. Every error names the file.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "stereomap/core/status.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/mapping/map_metrics.h"

namespace stereomap::io {

/// A ROS map as world cells, each pixel read the way map_server reads it with negate 0:
/// p = (255 − v) / 255, occupied when p > occupied_thresh, free when p < free_thresh, unknown
/// otherwise. Fails, naming `name`, when the origin's yaw is not 0 or the origin is not on the
/// world cell grid of the map's own resolution (contracts.md cell convention).
Expected<mapping::CellMap> to_cell_map(const RosMap& map, const std::string& name);

/// read_ros_map() then to_cell_map(); a missing YAML is `PATH: no such file`.
Expected<mapping::CellMap> read_cell_map(const std::filesystem::path& yaml_path);

/// Limits on a doorway of gt/doorways.csv (docs/formats.md#limits): its cells are found by
/// testing the cells of its bounding box, so a long one costs the square of its length.
inline constexpr double kMaxDoorwayLengthMm = 20000.0;       ///< 20 m: wider is no doorway
inline constexpr double kMaxDoorwayCoordinateMm = 1.0e8;     ///< 100 km from the origin

/// Reads gt/doorways.csv (docs/dataset-format.md; CSV rules: docs/formats.md#csv-files): the
/// header `wall,x0_mm,y0_mm,x1_mm,y1_mm` (columns by name), then one doorway per line. Errors
/// name the file and line.
Expected<std::vector<mapping::Doorway>> read_doorways(const std::filesystem::path& csv_path);

/// A ground truth as read from disk.
struct GroundTruthInput {
  std::filesystem::path dir;  ///< the gt/ folder
  mapping::GroundTruthMaps maps;
  bool has_doorways = false;  ///< doorways.csv was present (it is optional)
};

/// Reads the ground truth in `path`: a data set folder (its gt/ is used) or a gt/ folder itself.
/// map.yaml and visible.yaml (with their PGMs) are required, doorways.csv is optional.
Expected<GroundTruthInput> read_ground_truth(const std::filesystem::path& path);

/// A run folder's maps (contracts.md, "Run output folder").
struct RunMaps {
  mapping::CellMap map;                   ///< map.pgm: the overlay (or detections without one)
  mapping::CellMap detections;            ///< detections.pgm: cells hit at least once
  std::optional<mapping::CellMap> sonar;  ///< sonar.pgm, when the run had sonar
};

/// Reads map.yaml and detections.yaml (required) and sonar.yaml (when present) from `outdir`.
Expected<RunMaps> read_run_maps(const std::filesystem::path& outdir);

}  // namespace stereomap::io
