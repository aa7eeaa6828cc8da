// `stereomap merge A B C -o OUT`: combines maps made in the same world frame (the thesis's three
// corridor runs with the camera at 270, 0 and 90; several robots with known start poses) into
// one: occupancy by adding log-odds, detections by union, sonar maps by adding log-odds.
// Inputs are run output folders or map.yaml files (README, "merge"; docs/formats.md).

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "apps/stereomap/command.h"
#include "stereomap/io/map_export.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string output;
  int png_pixels_per_cell = 4;
};

// What one input contributes, all read before anything is written.
struct Input {
  std::string name;
  io::RosMap occupancy;
  fs::path occupancy_path;
  std::optional<io::RosMap> detections;
  std::optional<io::RosMap> sonar;
  std::vector<Point2> path_mm;
};

Expected<io::RosMap> read_map(const fs::path& yaml) { return io::read_ros_map(yaml); }

Expected<Input> read_input(const std::string& arg) {
  const fs::path p = arg;
  std::error_code ec;
  Input in;
  in.name = arg;
  if (fs::is_directory(p, ec)) {
    in.occupancy_path = p / "map.yaml";
    if (!fs::exists(in.occupancy_path, ec)) {
      return Status::error(arg + ": folder has no map.yaml (not a run output folder)");
    }
    auto occ = read_map(in.occupancy_path);
    if (!occ) return occ.status();
    in.occupancy = std::move(*occ);
    if (fs::exists(p / "detections.yaml", ec)) {
      auto d = read_map(p / "detections.yaml");
      if (!d) return d.status();
      in.detections = std::move(*d);
    }
    if (fs::exists(p / "sonar.yaml", ec)) {
      auto s = read_map(p / "sonar.yaml");
      if (!s) return s.status();
      in.sonar = std::move(*s);
    }
    if (fs::exists(p / "map.cd", ec)) {
      auto cd = io::read_plane_data(p / "map.cd");
      if (!cd) return cd.status();
      if (cd->truncated) std::fprintf(stderr, "stereomap merge: note: %s\n", cd->truncation.c_str());
      const mapping::GridGeometry g{cd->resolution_mm};
      for (const io::CdFrame& f : cd->frames) {
        in.path_mm.push_back(g.centre_of({f.robot_x, f.robot_y}));
      }
    }
    return in;
  }
  if (!fs::exists(p, ec)) return Status::error(arg + ": no such file or folder");
  in.occupancy_path = p;
  auto occ = read_map(p);
  if (!occ) return occ.status();
  in.occupancy = std::move(*occ);
  return in;
}

Status run_merge(const MergeArgs& args) {
  if (args.png_pixels_per_cell < 1 || args.png_pixels_per_cell > 32) {
    return Status::error("--png-scale = " + std::to_string(args.png_pixels_per_cell) +
                         ": must be in [1, 32]");
  }
  std::vector<Input> inputs;
  for (const std::string& arg : args.inputs) {
    auto in = read_input(arg);
    if (!in) return in.status();
    inputs.push_back(std::move(*in));
  }
  const double res_mm = inputs.front().occupancy.resolution_m * 1000.0;
  const mapping::GridGeometry geometry{res_mm};
  STEREOMAP_RETURN_IF_ERROR(
      validate(geometry).with_context(inputs.front().occupancy_path.string()));
  auto occupancy = mapping::OccupancyGrid::create(geometry);
  if (!occupancy) return occupancy.status();
  auto detections = mapping::DetectionGrid::create(geometry);
  if (!detections) return detections.status();
  auto sonar = mapping::SonarGrid::create(geometry);
  if (!sonar) return sonar.status();
  bool any_detections = false, any_sonar = false;
  mapping::CellBox box;
  io::MapPicture picture;
  for (const Input& in : inputs) {
    const std::string name = in.occupancy_path.string();
    auto cells = io::ros_map_cells(in.occupancy, res_mm, name);
    if (!cells) return cells.status();
    box = box.united(*cells);
    STEREOMAP_RETURN_IF_ERROR(io::add_ros_map(in.occupancy, name, *occupancy));
    if (in.detections) {
      STEREOMAP_RETURN_IF_ERROR(io::add_ros_map(*in.detections, in.name + "/detections.yaml",
                                                *detections));
      any_detections = true;
    }
    if (in.sonar) {
      STEREOMAP_RETURN_IF_ERROR(io::add_ros_map(*in.sonar, in.name + "/sonar.yaml", *sonar));
      any_sonar = true;
    }
    if (!in.path_mm.empty()) picture.robot_paths.push_back(in.path_mm);
  }
  if (any_detections) box = box.united(detections->bounds());
  if (any_sonar) box = box.united(sonar->bounds());

  const fs::path out = args.output;
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    return Status::error(args.output + ": exists and is not a folder");
  }
  fs::create_directories(out, ec);
  if (ec) return Status::error(args.output + ": cannot create folder: " + ec.message());
  STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(out / "map", io::occupancy_to_ros_map(*occupancy, box)));
  if (any_detections) {
    STEREOMAP_RETURN_IF_ERROR(
        io::write_ros_map(out / "detections", io::detections_to_ros_map(*detections, box)));
  }
  if (any_sonar) {
    STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(out / "sonar", io::sonar_to_ros_map(*sonar, box)));
  }
  picture.overlay = &*occupancy;
  picture.detections = any_detections ? &*detections : nullptr;
  picture.box = box;
  io::MapPngOptions png;
  png.pixels_per_cell = args.png_pixels_per_cell;
  STEREOMAP_RETURN_IF_ERROR(io::write_map_png(out / "map.png", picture, res_mm, png));
  std::printf("merged %zu maps of %g mm cells into %s: map.pgm/.yaml (%d x %d cells)%s%s, map.png\n",
              inputs.size(), res_mm, args.output.c_str(), box.width(), box.height(),
              any_detections ? ", detections.pgm/.yaml" : "", any_sonar ? ", sonar.pgm/.yaml" : "");
  return Status::ok();
}

const CommandSpec kMerge{
    "merge",
    "Merge maps of the same world frame: log-odds add, detections by union",
    [](CLI::App& sub) -> Runner {
      auto args = std::make_shared<MergeArgs>();
      sub.add_option("inputs", args->inputs, "run output folders or map.yaml files")
          ->required()
          ->expected(1, -1);
      sub.add_option("-o,--output", args->output, "output folder (created when missing)")
          ->required();
      sub.add_option("--png-scale", args->png_pixels_per_cell,
                     "map.png pixels per cell, 1..32")
          ->default_val(4);
      return [args] { return run_merge(*args); };
    }};

STEREOMAP_REGISTER_COMMAND(kMerge);

}  // namespace
}  // namespace stereomap::cli
