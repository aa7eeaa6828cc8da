#pragma once
// Floor (and ceiling) removal, new in stereomap: the thesis's worst failure was carpet seen as a
// close obstacle "below the horizon" (§4.4.3), avoided there only by tilting the camera up 20°.
// With the camera's height and tilt known, the disparity the floor must have in each image row
// follows from the pinhole model; pixels at or beyond it are not obstacles and are erased.
//
// The model (docs/vision.md#floor-removal). Camera frame x right, y down, z forward; the camera
// is tilted up by θ, its optical centre h above a flat floor. The ray through image row v
// (principal point cy, focal length fy, in pixels) descends by g(v) per unit of depth:
//     g(v) = (v − cy) / fy · cos θ − sin θ
// It meets the floor (h below the centre) at depth Z = h / g(v) when g(v) > 0 (below the
// horizon), where the disparity d = fx·B / Z is
//     d_floor(v) = fx · B · g(v) / h.
// A point seen in row v with disparity d lies h − fx·B·g(v)/d above the floor. A ceiling at
// height H_c is met, where g(v) < 0, at d_ceiling(v) = fx · B · (−g(v)) / (H_c − h).

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/image.h"
#include "stereomap/core/status.h"
#include "stereomap/vision/disparity_bins.h"

namespace stereomap::vision {

/// Which planes are removed.
enum class FloorMode {
  kOff,              ///< nothing (the thesis presets, to reproduce its behaviour)
  kFloor,            ///< the floor and everything below min_obstacle_height_mm
  kFloorAndCeiling,  ///< also the ceiling at ceiling_height_mm and anything beyond it
};

/// "off", "floor" or "floor+ceiling", as in statistics and configuration.
[[nodiscard]] std::string_view floor_mode_name(FloorMode mode);

/// Options of floor removal.
struct FloorOptions {
  FloorMode mode = FloorMode::kFloor;
  /// Pixels up to this many levels above the expected floor (or ceiling) disparity count as
  /// floor (ceiling): the matcher's error. Disparity levels; range [0, 255]; default 1.
  double tolerance_levels = 1.0;
  /// Points lower than this above the floor are no obstacle (a robot drives over them), and are
  /// erased as well. Millimetres; range [0, camera height); default 50.
  double min_obstacle_height_mm = 50.0;
  /// Height of the ceiling above the floor, used in kFloorAndCeiling only. Millimetres; must be
  /// above the camera; default 2400.
  double ceiling_height_mm = 2400.0;
};

/// The camera that floor removal needs: intrinsics (fx, fy, cy, image height), baseline, and
/// the mount's height above the floor and tilt (up positive).
struct FloorGeometry {
  StereoRig rig;
  Mount mount;
};

/// What floor removal erased.
struct FloorStats {
  int floor_pixels_removed = 0;    ///< in rows below the horizon
  int ceiling_pixels_removed = 0;  ///< in rows above it
  [[nodiscard]] int pixels_removed() const { return floor_pixels_removed + ceiling_pixels_removed; }
};

/// Checks the fields that do not depend on the camera; the message names field, value and rule.
[[nodiscard]] Status validate(const FloorOptions& options);

/// g(v) of the model above: the depth-normalised drop of the ray through row v; > 0 below the
/// horizon.
[[nodiscard]] double ray_descent(const FloorGeometry& geometry, double row);

/// d_floor(v) in pixels of disparity; <= 0 at and above the horizon (the floor is not seen).
[[nodiscard]] double floor_disparity_px(const FloorGeometry& geometry, double row);

/// d_ceiling(v) for a ceiling `ceiling_height_mm` above the floor; <= 0 at and below the horizon.
[[nodiscard]] double ceiling_disparity_px(const FloorGeometry& geometry, double ceiling_height_mm,
                                          double row);

/// The per-row thresholds of one camera, computed once (one byte per image row).
class FloorModel {
 public:
  /// Checks options and geometry together (e.g. min_obstacle_height_mm below the camera) and
  /// computes the thresholds for rig.intrinsics.height rows.
  static Expected<FloorModel> create(const FloorOptions& options, const FloorGeometry& geometry);

  /// Image rows the model was made for.
  [[nodiscard]] int rows() const { return static_cast<int>(max_removed_level_.size()); }
  /// Pixels of `row` with 0 < level <= this are erased; 0 = none. In a floor row this is
  /// max(d_floor + tolerance, d_floor · h / (h − min_obstacle_height)) rounded down, the second
  /// term being the disparity of a point min_obstacle_height above the floor; in a ceiling row
  /// d_ceiling + tolerance rounded down; clamped to [0, 255].
  [[nodiscard]] int max_removed_level(int row) const { return max_removed_level_[row]; }
  /// The threshold of `row` before rounding: pixels of disparity at or below it are erased;
  /// 0 = none.
  [[nodiscard]] double max_removed_px(int row) const { return max_removed_px_[row]; }
  /// The same thresholds as bins, one per row: the largest bin whose centre is at or below
  /// max_removed_px (equal to max_removed_level for level bins).
  [[nodiscard]] std::vector<std::uint16_t> bin_thresholds(const DisparityBins& bins) const;
  /// The same thresholds on disparity × 16, one per row: floor(16 · max_removed_px).
  [[nodiscard]] std::vector<std::uint16_t> sixteenths_thresholds() const;
  /// The first row below the horizon (rows() when the floor is not seen).
  [[nodiscard]] int first_floor_row() const { return first_floor_row_; }
  [[nodiscard]] FloorMode mode() const { return mode_; }

 private:
  FloorModel() = default;
  FloorMode mode_ = FloorMode::kOff;
  std::vector<std::uint8_t> max_removed_level_;
  std::vector<double> max_removed_px_;
  int first_floor_row_ = 0;
};

/// Erases, in place, the pixels the model attributes to the floor (and ceiling). The image must
/// have model.rows() rows (VisionStages checks this; here it is asserted in debug builds, and
/// extra rows are left alone).
FloorStats remove_floor(const FloorModel& model, DisparityView disparity);
/// The same on disparity bins with model.bin_thresholds(bins) as `thresholds`.
FloorStats remove_floor(const FloorModel& model, std::span<const std::uint16_t> thresholds,
                        ImageView<std::uint16_t> bins);

}  // namespace stereomap::vision
