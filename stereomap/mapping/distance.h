#pragma once
// Disparity level → range (thesis §3.6.5). Two models: the thesis's empirical lookup table
// (Table 3.3, or a user's own) and the pinhole relation Z = f·B / (d + d0), where d0 is the stereo
// head's disparity offset (0 for a plain rectified pair). `fit_distance` recovers f·B and d0 from
// measured (disparity, distance) pairs, the way the thesis built its table.

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"

namespace stereomap::mapping {

/// Highest disparity level a model covers (levels are 8-bit).
inline constexpr int kMaxDisparityLevel = 255;

enum class DistanceModelKind {
  kTable,    ///< a range per level, from `table_mm`
  kPinhole,  ///< Z = f·B / (d + d0)
};

struct DistanceModelOptions {
  DistanceModelKind kind = DistanceModelKind::kPinhole;
  /// kTable: range in mm of level k at index k-1 (level 1 first); 1..255 entries, each finite and
  /// > 0, not increasing with the level. Levels past the end have no range.
  std::vector<double> table_mm;
  /// kPinhole: f·B, focal length in pixels times baseline in mm; range (0, 1e9].
  double focal_baseline_px_mm = 0.0;
  /// kPinhole: d0, pixels added to the disparity before dividing; range [-255, 255].
  double disparity_offset_px = 0.0;
};

/// Messages name the field: `distance.table_mm[3] = -1: must be > 0`.
[[nodiscard]] Status validate(const DistanceModelOptions& options);

/// The thesis's Table 3.3: level 1 → 10.6 ft down to level 20 → 3.0 ft, 0.4 ft per level, in mm.
DistanceModelOptions thesis_distance_table();

/// The pinhole model of a rectified rig: f·B = fx · baseline_mm, with offset `d0_px`.
DistanceModelOptions pinhole_distance(const StereoRig& rig, double d0_px = 0.0);

/// A validated model with its ranges precomputed per level (a lookup per plane).
class DistanceModel {
 public:
  [[nodiscard]] static Expected<DistanceModel> create(const DistanceModelOptions& options);

  /// Range in mm of disparity level `level`; nothing for level 0 ("no disparity"), levels outside
  /// the table, or d + d0 <= 0.
  [[nodiscard]] std::optional<double> range_mm(int level) const {
    if (level < 1 || level > kMaxDisparityLevel) return std::nullopt;
    const double r = range_[static_cast<std::size_t>(level)];
    if (!(r > 0)) return std::nullopt;
    return r;
  }
  /// Range in mm of a sub-pixel disparity: at whole values exactly range_mm(level); between
  /// them the pinhole model's f·B / (d + d0), and a table's ranges interpolated linearly between
  /// the two levels around d. Nothing where range_mm has nothing at either neighbour, for
  /// d <= 0 or d + d0 <= 0, or for a value that is not finite.
  [[nodiscard]] std::optional<double> range_at_mm(double disparity_px) const;
  [[nodiscard]] const DistanceModelOptions& options() const { return options_; }

 private:
  DistanceModelOptions options_;
  std::array<double, kMaxDisparityLevel + 1> range_{};  // 0 = no range
};

/// One measurement: an object at `distance_mm` gave disparity `disparity_px`.
struct DistanceSample {
  double disparity_px = 0.0;
  double distance_mm = 0.0;
};

/// One row of the fitted table: the samples whose disparity rounds to `level`.
struct DistanceFitLevel {
  int level = 0;
  int samples = 0;
  double measured_mean_mm = 0.0;  ///< mean measured distance (the thesis's table entry)
  double model_mm = 0.0;          ///< the fitted pinhole model at `level`
  double residual_mm = 0.0;       ///< measured_mean_mm - model_mm
};

/// The result of fit_distance.
struct DistanceFit {
  double focal_baseline_px_mm = 0.0;  ///< f·B
  double disparity_offset_px = 0.0;   ///< d0
  std::vector<double> residual_mm;    ///< per sample, in input order: measured - model
  double rms_residual_mm = 0.0;
  double max_abs_residual_mm = 0.0;
  std::vector<DistanceFitLevel> levels;  ///< by increasing level

  /// The fitted pinhole model as options.
  [[nodiscard]] DistanceModelOptions as_pinhole() const;
};

/// Least squares on 1/Z: 1/Z = d/(f·B) + d0/(f·B) is linear in d, so an ordinary straight-line
/// fit of 1/Z against d gives slope 1/(f·B) and intercept d0/(f·B). Needs at least two distinct
/// disparities, finite values, distances > 0 and a fit where distance falls as disparity grows.
[[nodiscard]] Expected<DistanceFit> fit_distance(std::span<const DistanceSample> samples);

}  // namespace stereomap::mapping
