#include "stereomap/vision/floor_removal.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <sstream>
#include <string>

#include "stereomap/core/number_text.h"

namespace stereomap::vision {

namespace {

Status bad(const std::string& field, double value, const std::string& rule) {
  return Status::error(field + " = " + number_text(value) + ": " + rule);
}

// Rounds a threshold down to a level; the small slack keeps a threshold that is an integer in
// exact arithmetic (e.g. 4.0) from becoming 3 through rounding error.
std::uint8_t to_level(double threshold) {
  if (!(threshold > 0.0)) return 0;
  return static_cast<std::uint8_t>(std::min(255.0, std::floor(threshold + 1e-9)));
}

}  // namespace

std::string_view floor_mode_name(FloorMode mode) {
  switch (mode) {
    case FloorMode::kOff: return "off";
    case FloorMode::kFloor: return "floor";
    case FloorMode::kFloorAndCeiling: return "floor+ceiling";
  }
  return "?";
}

Status validate(const FloorOptions& options) {
  if (options.mode != FloorMode::kOff && options.mode != FloorMode::kFloor &&
      options.mode != FloorMode::kFloorAndCeiling) {
    return bad("floor.mode", static_cast<int>(options.mode), "must be off, floor or ceiling");
  }
  if (!(options.tolerance_levels >= 0.0 && options.tolerance_levels <= 255.0)) {
    return bad("floor.tolerance_levels", options.tolerance_levels, "must be in [0, 255]");
  }
  if (!(options.min_obstacle_height_mm >= 0.0 && std::isfinite(options.min_obstacle_height_mm))) {
    return bad("floor.min_obstacle_height_mm", options.min_obstacle_height_mm,
               "must be >= 0 and finite");
  }
  if (!(options.ceiling_height_mm > 0.0 && std::isfinite(options.ceiling_height_mm))) {
    return bad("floor.ceiling_height_mm", options.ceiling_height_mm, "must be > 0 and finite");
  }
  return Status::ok();
}

double ray_descent(const FloorGeometry& geometry, double row) {
  const Intrinsics& in = geometry.rig.intrinsics;
  const double tilt = geometry.mount.tilt_rad;
  return (row - in.cy) / in.fy * std::cos(tilt) - std::sin(tilt);
}

double floor_disparity_px(const FloorGeometry& geometry, double row) {
  return geometry.rig.intrinsics.fx * geometry.rig.baseline_mm * ray_descent(geometry, row) /
         geometry.mount.height_mm;
}

double ceiling_disparity_px(const FloorGeometry& geometry, double ceiling_height_mm, double row) {
  return geometry.rig.intrinsics.fx * geometry.rig.baseline_mm * -ray_descent(geometry, row) /
         (ceiling_height_mm - geometry.mount.height_mm);
}

Expected<FloorModel> FloorModel::create(const FloorOptions& options,
                                        const FloorGeometry& geometry) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  const Intrinsics& in = geometry.rig.intrinsics;
  const Mount& mount = geometry.mount;
  if (in.height < 1 || in.height > 65535) {
    return bad("rig.intrinsics.height", in.height, "must be in [1, 65535] (image rows)");
  }
  FloorModel model;
  model.mode_ = options.mode;
  model.max_removed_level_.assign(static_cast<std::size_t>(in.height), 0);
  model.max_removed_px_.assign(static_cast<std::size_t>(in.height), 0.0);
  model.first_floor_row_ = in.height;
  if (options.mode == FloorMode::kOff) return model;

  if (!(in.fx > 0.0 && std::isfinite(in.fx))) return bad("rig.intrinsics.fx", in.fx, "must be > 0");
  if (!(in.fy > 0.0 && std::isfinite(in.fy))) return bad("rig.intrinsics.fy", in.fy, "must be > 0");
  if (!std::isfinite(in.cy)) return bad("rig.intrinsics.cy", in.cy, "must be finite");
  if (!(geometry.rig.baseline_mm > 0.0 && std::isfinite(geometry.rig.baseline_mm))) {
    return bad("rig.baseline_mm", geometry.rig.baseline_mm, "must be > 0");
  }
  if (!(mount.height_mm > 0.0 && std::isfinite(mount.height_mm))) {
    return bad("mount.height_mm", mount.height_mm, "must be > 0 for floor removal");
  }
  if (!(std::abs(mount.tilt_rad) < kPi / 2)) {
    return bad("mount.tilt_deg", rad_to_deg(mount.tilt_rad), "must be in (-90, 90)");
  }
  if (!(options.min_obstacle_height_mm < mount.height_mm)) {
    return bad("floor.min_obstacle_height_mm", options.min_obstacle_height_mm,
               "must be below the camera (mount.height_mm = " + number_text(mount.height_mm) + ")");
  }
  const bool ceiling = options.mode == FloorMode::kFloorAndCeiling;
  if (ceiling && !(options.ceiling_height_mm > mount.height_mm)) {
    return bad("floor.ceiling_height_mm", options.ceiling_height_mm,
               "must be above the camera (mount.height_mm = " + number_text(mount.height_mm) + ")");
  }

  // A point min_obstacle_height above the floor on the ray of a floor row has disparity
  // fx·B·g / (h − min_height) = d_floor · h / (h − min_height): anything farther (smaller
  // disparity) is lower and goes too.
  const double low_factor = mount.height_mm / (mount.height_mm - options.min_obstacle_height_mm);
  for (int v = 0; v < in.height; ++v) {
    const double g = ray_descent(geometry, v);
    double threshold = 0.0;
    if (g > 0.0) {
      const double d_floor = floor_disparity_px(geometry, v);
      threshold = std::max(d_floor + options.tolerance_levels, d_floor * low_factor);
      model.first_floor_row_ = std::min(model.first_floor_row_, v);
    } else if (g < 0.0 && ceiling) {
      threshold = ceiling_disparity_px(geometry, options.ceiling_height_mm, v) +
                  options.tolerance_levels;
    }
    model.max_removed_level_[static_cast<std::size_t>(v)] = to_level(threshold);
    model.max_removed_px_[static_cast<std::size_t>(v)] = std::max(0.0, threshold);
  }
  return model;
}

std::vector<std::uint16_t> FloorModel::bin_thresholds(const DisparityBins& bins) const {
  std::vector<std::uint16_t> out(max_removed_px_.size(), 0);
  for (std::size_t v = 0; v < out.size(); ++v) {
    if (max_removed_px_[v] > 0) {
      out[v] = static_cast<std::uint16_t>(bins.last_at_or_below(max_removed_px_[v]));
    }
  }
  return out;
}

std::vector<std::uint16_t> FloorModel::sixteenths_thresholds() const {
  std::vector<std::uint16_t> out(max_removed_px_.size(), 0);
  for (std::size_t v = 0; v < out.size(); ++v) {
    out[v] = static_cast<std::uint16_t>(
        std::clamp(std::floor(16.0 * max_removed_px_[v] + 1e-9), 0.0, 65535.0));
  }
  return out;
}

namespace {

template <typename T, typename Threshold>
FloorStats remove(const FloorModel& model, Threshold threshold_of, ImageView<T> disparity) {
  assert(disparity.height() == model.rows());
  FloorStats stats;
  const int rows = std::min(disparity.height(), model.rows());
  const int width = disparity.width();
  for (int y = 0; y < rows; ++y) {
    const auto threshold = static_cast<T>(threshold_of(y));
    if (threshold == 0) continue;
    T* row = disparity.row(y);
    int removed = 0;
    // 0 < v <= threshold  <=>  (v − 1) mod 2^bits < threshold: one unsigned compare, vectorised.
    for (int x = 0; x < width; ++x) {
      const T v = row[x];
      const bool erase = static_cast<T>(v - 1) < threshold;
      removed += erase;
      row[x] = erase ? T{0} : v;
    }
    if (y >= model.first_floor_row()) {
      stats.floor_pixels_removed += removed;
    } else {
      stats.ceiling_pixels_removed += removed;
    }
  }
  return stats;
}

}  // namespace

FloorStats remove_floor(const FloorModel& model, DisparityView disparity) {
  return remove(model, [&](int y) { return model.max_removed_level(y); }, disparity);
}

FloorStats remove_floor(const FloorModel& model, std::span<const std::uint16_t> thresholds,
                        ImageView<std::uint16_t> bins) {
  assert(thresholds.size() == static_cast<std::size_t>(model.rows()));
  return remove(model, [&](int y) { return thresholds[static_cast<std::size_t>(y)]; }, bins);
}

}  // namespace stereomap::vision
