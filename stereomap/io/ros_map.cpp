#include "stereomap/io/ros_map.h"

#include <cmath>
#include <sstream>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"
#include "stereomap/io/images.h"

namespace stereomap::io {

namespace fs = std::filesystem;

Status write_ros_map(const fs::path& stem, const RosMap& map) {
  if (map.cells.empty()) return Status::error(stem.string() + ": map is empty");
  if (!(map.resolution_m > 0) || !std::isfinite(map.resolution_m)) {
    return Status::error(stem.string() + ": resolution must be > 0");
  }
  fs::path pgm = stem;
  pgm += ".pgm";
  fs::path yaml = stem;
  yaml += ".yaml";
  const int w = map.cells.width(), h = map.cells.height();
  // Binary PGM written by hand: the header is fixed and this keeps the flip in one place.
  std::string bytes = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  const std::size_t header = bytes.size();
  bytes.resize(header + static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int row = 0; row < h; ++row) {
    const std::uint8_t* src = map.cells.row(h - 1 - row);  // PGM row 0 = top = largest y
    std::copy(src, src + w, bytes.begin() + static_cast<std::ptrdiff_t>(header) +
                                static_cast<std::ptrdiff_t>(row) * w);
  }
  STEREOMAP_RETURN_IF_ERROR(write_file_atomically(pgm, bytes));
  std::ostringstream y;
  y.precision(10);
  y << "image: " << pgm.filename().string() << "\n"
    << "resolution: " << map.resolution_m << "\n"
    << "origin: [" << map.origin_x_m << ", " << map.origin_y_m << ", " << map.origin_yaw_rad
    << "]\n"
    << "negate: 0\n"
    << "occupied_thresh: " << map.occupied_thresh << "\n"
    << "free_thresh: " << map.free_thresh << "\n";
  return write_file_atomically(yaml, y.str());
}

Expected<RosMap> read_ros_map(const fs::path& yaml_path) {
  const std::string name = yaml_path.string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(name);
  } catch (const YAML::BadFile&) {
    return Status::error(name + ": cannot open");
  } catch (const YAML::Exception& e) {
    return Status::error(name + ": not valid YAML (line " + std::to_string(e.mark.line + 1) + ")");
  }
  RosMap map;
  try {
    if (!root["image"] || !root["resolution"] || !root["origin"]) {
      return Status::error(name + ": needs image, resolution and origin");
    }
    if (!root["image"].IsScalar()) return Status::error(name + ": image must be a file name");
    map.resolution_m = root["resolution"].as<double>();
    const YAML::Node o = root["origin"];
    if (!o.IsSequence() || o.size() != 3) {
      return Status::error(name + ": origin must be [x, y, yaw]");
    }
    map.origin_x_m = o[0].as<double>();
    map.origin_y_m = o[1].as<double>();
    map.origin_yaw_rad = o[2].as<double>();
    if (root["occupied_thresh"]) map.occupied_thresh = root["occupied_thresh"].as<double>();
    if (root["free_thresh"]) map.free_thresh = root["free_thresh"].as<double>();
    if (root["negate"] && root["negate"].as<int>() != 0) {
      return Status::error(name + ": negate: 1 is not supported");
    }
  } catch (const YAML::Exception&) {
    return Status::error(name + ": a field has the wrong type");
  }
  if (!(map.resolution_m > 0) || !std::isfinite(map.resolution_m)) {
    return Status::error(name + ": resolution must be a finite number > 0");
  }
  // NaN and infinity pass every `>` test below and then make an int cast undefined (fuzz/eval).
  if (!std::isfinite(map.origin_x_m) || !std::isfinite(map.origin_y_m) ||
      !std::isfinite(map.origin_yaw_rad)) {
    return Status::error(name + ": origin must be three finite numbers");
  }
  if (!(map.free_thresh >= 0 && map.free_thresh <= 1) ||
      !(map.occupied_thresh >= 0 && map.occupied_thresh <= 1)) {
    return Status::error(name + ": free_thresh and occupied_thresh must be in [0, 1]");
  }
  const std::string image_name = root["image"].as<std::string>();
  // A quoted YAML string can hold a line break; every error would then quote it (fuzz/map_yaml).
  for (const char ch : image_name) {
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
      return Status::error(name + ": image = \"" + field_text(image_name) +
                           "\": a file name without control characters");
    }
  }
  fs::path image = image_name;
  if (image.is_relative()) image = yaml_path.parent_path() / image;
  auto pgm = read_unchanged(image);
  if (!pgm) return pgm.status();
  if (pgm->type() != CV_8UC1) return Status::error(image.string() + ": must be 8-bit gray");
  map.cells = Image<std::uint8_t>(pgm->cols, pgm->rows);
  for (int row = 0; row < pgm->rows; ++row) {
    const auto* src = pgm->ptr<std::uint8_t>(row);
    std::copy(src, src + pgm->cols, map.cells.row(pgm->rows - 1 - row));
  }
  return map;
}

}  // namespace stereomap::io
