#pragma once
// Merging maps made in the same world frame (`stereomap merge`): the thesis's three corridor runs
// with the camera at 270, 0 and 90 "unioned", or several robots with known start poses.
// Occupancy and sonar maps add log-odds, detections are a union. Inputs are run output folders
// or map.yaml files (docs/formats.md#merge-inputs).

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/io/map_export.h"
#include "stereomap/mapping/occupancy.h"
#include "stereomap/mapping/sonar.h"

namespace stereomap::io {

/// The merged grids and what the picture needs.
struct MergedMaps {
  std::optional<mapping::OccupancyGrid> occupancy;   ///< always set after a successful merge
  std::optional<mapping::DetectionGrid> detections;  ///< set when any input had detections
  std::optional<mapping::SonarGrid> sonar;           ///< set when any input had a sonar map
  std::vector<std::vector<Point2>> robot_paths;      ///< from the inputs' map.cd, world mm
  mapping::CellBox box;            ///< union of the inputs' extents
  std::vector<std::string> notes;  ///< e.g. a truncated map.cd that was read up to its last record
};

/// Reads every input and merges them. A folder contributes map.yaml (required) and, when
/// present, detections.yaml, sonar.yaml and map.cd; a .yaml file its occupancy only. Fails
/// (naming the file) on a missing or unreadable input, a resolution other than the first
/// input's, an origin off the cell grid or a non-zero yaw.
[[nodiscard]] Expected<MergedMaps> merge_maps(std::span<const std::filesystem::path> inputs);

/// Writes map.pgm/.yaml, detections.* and sonar.* when present, and map.png into `folder`
/// (created when missing), each file atomically.
Status write_merged_maps(const std::filesystem::path& folder, const MergedMaps& maps,
                         const MapPngOptions& png = {});

}  // namespace stereomap::io
