#include "stereomap/io/map_merge.h"

#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

// One input, read completely before anything is merged or written.
struct Input {
  fs::path occupancy_path;
  RosMap occupancy;
  std::optional<RosMap> detections;
  fs::path detections_path;
  std::optional<RosMap> sonar;
  fs::path sonar_path;
  std::vector<Point2> path_mm;
};

Expected<Input> read_input(const fs::path& p, std::vector<std::string>& notes) {
  std::error_code ec;
  Input in;
  if (fs::is_directory(p, ec)) {
    in.occupancy_path = p / "map.yaml";
    if (!fs::exists(in.occupancy_path, ec)) {
      return Status::error(p.string() + ": folder has no map.yaml (not a run output folder)");
    }
    auto occ = read_ros_map(in.occupancy_path);
    if (!occ) return occ.status();
    in.occupancy = std::move(*occ);
    for (auto [name, map, path] : {std::tuple{"detections.yaml", &in.detections, &in.detections_path},
                                   std::tuple{"sonar.yaml", &in.sonar, &in.sonar_path}}) {
      if (!fs::exists(p / name, ec)) continue;
      auto m = read_ros_map(p / name);
      if (!m) return m.status();
      *map = std::move(*m);
      *path = p / name;
    }
    if (fs::exists(p / "map.cd", ec)) {
      auto cd = read_plane_data(p / "map.cd");
      if (!cd) return cd.status();
      if (cd->truncated) notes.push_back(cd->truncation);
      const mapping::GridGeometry g{cd->resolution_mm};
      for (const CdFrame& f : cd->frames) in.path_mm.push_back(g.centre_of({f.robot_x, f.robot_y}));
    }
    return in;
  }
  if (!fs::exists(p, ec)) return Status::error(p.string() + ": no such file or folder");
  if (p.extension() != ".yaml" && p.extension() != ".yml") {
    return Status::error(p.string() + ": expected a run output folder or a map .yaml file");
  }
  in.occupancy_path = p;
  auto occ = read_ros_map(p);
  if (!occ) return occ.status();
  in.occupancy = std::move(*occ);
  return in;
}

}  // namespace

Expected<MergedMaps> merge_maps(std::span<const fs::path> paths) {
  if (paths.empty()) return Status::error("merge: no inputs");
  MergedMaps out;
  std::vector<Input> inputs;
  for (const fs::path& p : paths) {
    auto in = read_input(p, out.notes);
    if (!in) return in.status();
    inputs.push_back(std::move(*in));
  }
  const mapping::GridGeometry geometry{inputs.front().occupancy.resolution_m * 1000.0};
  STEREOMAP_RETURN_IF_ERROR(
      validate(geometry).with_context(inputs.front().occupancy_path.string()));
  auto occupancy = mapping::OccupancyGrid::create(geometry);
  if (!occupancy) return occupancy.status();
  out.occupancy = std::move(*occupancy);
  for (const Input& in : inputs) {
    const std::string name = in.occupancy_path.string();
    auto cells = ros_map_cells(in.occupancy, geometry.resolution_mm, name);
    if (!cells) return cells.status();
    out.box = out.box.united(*cells);
    STEREOMAP_RETURN_IF_ERROR(
        mapping::check_map_span(out.box, mapping::kExportBytesPerCell, "merge: " + name));
    STEREOMAP_RETURN_IF_ERROR(add_ros_map(in.occupancy, name, *out.occupancy));
    if (in.detections) {
      if (!out.detections) out.detections = mapping::DetectionGrid::create(geometry).value();
      auto d = ros_map_cells(*in.detections, geometry.resolution_mm, in.detections_path.string());
      if (!d) return d.status();
      out.box = out.box.united(*d);
      STEREOMAP_RETURN_IF_ERROR(mapping::check_map_span(out.box, mapping::kExportBytesPerCell,
                                                        "merge: " + in.detections_path.string()));
      STEREOMAP_RETURN_IF_ERROR(
          add_ros_map(*in.detections, in.detections_path.string(), *out.detections));
    }
    if (in.sonar) {
      if (!out.sonar) out.sonar = mapping::SonarGrid::create(geometry).value();
      auto s = ros_map_cells(*in.sonar, geometry.resolution_mm, in.sonar_path.string());
      if (!s) return s.status();
      out.box = out.box.united(*s);
      STEREOMAP_RETURN_IF_ERROR(mapping::check_map_span(out.box, mapping::kExportBytesPerCell,
                                                        "merge: " + in.sonar_path.string()));
      STEREOMAP_RETURN_IF_ERROR(add_ros_map(*in.sonar, in.sonar_path.string(), *out.sonar));
    }
    if (!in.path_mm.empty()) out.robot_paths.push_back(in.path_mm);
  }
  return out;
}

Status write_merged_maps(const fs::path& folder, const MergedMaps& maps,
                         const MapPngOptions& png) {
  if (!maps.occupancy) return Status::error(folder.string() + ": nothing merged");
  STEREOMAP_RETURN_IF_ERROR(validate(png));
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    return Status::error(folder.string() + ": exists and is not a folder");
  }
  fs::create_directories(folder, ec);
  if (ec) return Status::error(folder.string() + ": cannot create folder: " + ec.message());
  STEREOMAP_RETURN_IF_ERROR(
      write_ros_map(folder / "map", occupancy_to_ros_map(*maps.occupancy, maps.box)));
  if (maps.detections) {
    STEREOMAP_RETURN_IF_ERROR(
        write_ros_map(folder / "detections", detections_to_ros_map(*maps.detections, maps.box)));
  }
  if (maps.sonar) {
    STEREOMAP_RETURN_IF_ERROR(
        write_ros_map(folder / "sonar", sonar_to_ros_map(*maps.sonar, maps.box)));
  }
  MapPicture picture;
  picture.overlay = &*maps.occupancy;
  picture.detections = maps.detections ? &*maps.detections : nullptr;
  picture.robot_paths = maps.robot_paths;
  picture.box = maps.box;
  return write_map_png(folder / "map.png", picture, maps.occupancy->geometry().resolution_mm,
                       png);
}

}  // namespace stereomap::io
