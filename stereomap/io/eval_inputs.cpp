#include "stereomap/io/eval_inputs.h"

#include <cmath>

#include "stereomap/core/number_text.h"
#include "stereomap/io/csv.h"
#include "stereomap/io/map_export.h"

namespace stereomap::io {

namespace fs = std::filesystem;
using mapping::CellState;

Expected<mapping::CellMap> to_cell_map(const RosMap& map, const std::string& name) {
  const double res_mm = map.resolution_m * 1000.0;
  auto box = ros_map_cells(map, res_mm, name);
  if (!box) return box.status();
  mapping::CellMap out;
  out.origin = {box->min_x, box->min_y};
  out.resolution_mm = res_mm;
  out.name = name;
  out.cells = Image<CellState>(map.cells.width(), map.cells.height());
  // The thresholds are the map's own; the decision per grey level is made once.
  CellState state_of[256];
  for (int v = 0; v < 256; ++v) {
    const double p = (255.0 - v) / 255.0;
    state_of[v] = p > map.occupied_thresh ? CellState::kOccupied
                  : p < map.free_thresh   ? CellState::kFree
                                          : CellState::kUnknown;
  }
  for (int y = 0; y < map.cells.height(); ++y) {
    const std::uint8_t* src = map.cells.row(y);
    CellState* dst = out.cells.row(y);
    for (int x = 0; x < map.cells.width(); ++x) dst[x] = state_of[src[x]];
  }
  return out;
}

Expected<mapping::CellMap> read_cell_map(const fs::path& yaml_path) {
  std::error_code ec;
  if (!fs::exists(yaml_path, ec)) return Status::error(yaml_path.string() + ": no such file");
  auto map = read_ros_map(yaml_path);
  if (!map) return map.status();
  return to_cell_map(*map, yaml_path.string());
}

Expected<std::vector<mapping::Doorway>> read_doorways(const fs::path& csv_path) {
  constexpr const char* kDoorwayHeader = "wall,x0_mm,y0_mm,x1_mm,y1_mm";
  const char* const columns[5] = {"wall", "x0_mm", "y0_mm", "x1_mm", "y1_mm"};
  std::error_code ec;
  if (!fs::exists(csv_path, ec)) return Status::error(csv_path.string() + ": no such file");
  auto csv = CsvFile::read(csv_path, {CsvHeader::kRequired});
  if (!csv) return csv.status();
  STEREOMAP_RETURN_IF_ERROR(csv->require_columns(columns, kDoorwayHeader));
  const std::vector<std::size_t> at = csv->positions(columns);
  std::vector<mapping::Doorway> doors;
  for (const CsvRecord& r : csv->records()) {
    STEREOMAP_RETURN_IF_ERROR(csv->check_fields_match_header(r));
    double v[5];
    STEREOMAP_RETURN_IF_ERROR(csv->numbers(r, at, columns, v));
    if (v[0] < 0 || v[0] != std::floor(v[0]) || v[0] > 1e6) {
      return csv->field_error(r, at[0], "wall", "must be a wall index (0, 1, ...)");
    }
    for (int k = 1; k < 5; ++k) {
      if (std::abs(v[k]) > kMaxDoorwayCoordinateMm) {
        const auto limit = static_cast<long long>(kMaxDoorwayCoordinateMm);
        return csv->error(r.line, std::string(columns[k]) + " = " + r.fields[at[k]] +
                                      ": beyond the limit of ±" + std::to_string(limit) +
                                      " mm (docs/formats.md#limits)");
      }
    }
    const double length = std::hypot(v[3] - v[1], v[4] - v[2]);
    if (length > kMaxDoorwayLengthMm) {
      return csv->error(r.line, "the doorway is " + number_text(length) +
                                    " mm long, more than the limit of " +
                                    number_text(kMaxDoorwayLengthMm) + " mm (docs/formats.md#limits)");
    }
    doors.push_back({static_cast<int>(v[0]), {v[1], v[2]}, {v[3], v[4]}});
  }
  return doors;
}

Expected<GroundTruthInput> read_ground_truth(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    return Status::error(path.string() +
                         (fs::exists(path, ec) ? ": is not a folder" : ": no such folder"));
  }
  GroundTruthInput gt;
  // A data set folder holds gt/; a gt/ folder holds map.yaml itself.
  gt.dir = fs::exists(path / "gt" / "map.yaml", ec) || !fs::exists(path / "map.yaml", ec)
               ? path / "gt"
               : path;
  auto full = read_cell_map(gt.dir / "map.yaml");
  if (!full) return full.status();
  auto visible = read_cell_map(gt.dir / "visible.yaml");
  if (!visible) return visible.status();
  // gt/visible is the part of gt/map the camera saw: the simulator writes both over one extent.
  // One far outside the other only buys evaluation work over the empty space between them.
  const mapping::CellBox fb = full->box(), vb = visible->box();
  if (!vb.empty() && !(fb.contains({vb.min_x, vb.min_y}) && fb.contains({vb.max_x, vb.max_y}))) {
    return Status::error((gt.dir / "visible.yaml").string() +
                         ": extends outside gt/map.yaml's extent (the visible ground truth is "
                         "part of the full one)");
  }
  gt.maps.full = std::move(*full);
  gt.maps.visible = std::move(*visible);
  if (fs::exists(gt.dir / "doorways.csv", ec)) {
    auto doors = read_doorways(gt.dir / "doorways.csv");
    if (!doors) return doors.status();
    gt.maps.doorways = std::move(*doors);
    gt.has_doorways = true;
  }
  return gt;
}

Expected<RunMaps> read_run_maps(const fs::path& outdir) {
  std::error_code ec;
  if (!fs::is_directory(outdir, ec)) {
    return Status::error(outdir.string() +
                         (fs::exists(outdir, ec) ? ": is not a folder" : ": no such folder"));
  }
  auto map = read_cell_map(outdir / "map.yaml");
  if (!map) return map.status();
  auto det = read_cell_map(outdir / "detections.yaml");
  if (!det) return det.status();
  RunMaps r{std::move(*map), std::move(*det), std::nullopt};
  if (fs::exists(outdir / "sonar.yaml", ec)) {
    auto sonar = read_cell_map(outdir / "sonar.yaml");
    if (!sonar) return sonar.status();
    r.sonar = std::move(*sonar);
  }
  return r;
}

}  // namespace stereomap::io
