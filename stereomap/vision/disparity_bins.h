#pragma once
// The steps the vision stages work on (docs/vision.md#disparity-bins). The thesis labels objects
// by whole disparity level; a sub-pixel matcher's output is finer than that, and at the default
// rig one level is about 30 cm at 2 m, three map cells. DisparityBins turns disparity × 16 (the
// matchers' sub-pixel output) into bin numbers 1, 2, … that grow with the disparity, so that the
// stages (floor removal, spike smoothing, melding and masking, labelling) run unchanged on
// bins instead of levels:
//   levels  bin = the disparity rounded to a whole level (the thesis; what Matcher::compute gives)
//   fixed   bins `step_px` wide (e.g. a quarter pixel), bin b centred on b · step_px
//   depth   bins of constant depth step: bin edges `depth_step_mm` apart in range Z = f·B/(d + d0)
//           (wide in disparity near the camera, narrow far away, one sixteenth at the least)

#include <cstdint>
#include <string_view>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::vision {

enum class BinMode { kLevels, kFixed, kDepth };

/// "levels", "fixed" or "depth", as in configuration.
[[nodiscard]] std::string_view bin_mode_name(BinMode mode);
[[nodiscard]] Expected<BinMode> parse_bin_mode(std::string_view name);

struct BinOptions {
  BinMode mode = BinMode::kFixed;
  /// kFixed: bin width; px, a multiple of 1/16 in [1/16, 4]; default 0.25.
  double step_px = 0.25;
  /// kDepth: bin width in range; mm, [1, 10000]; default 50 (half the default cell).
  double depth_step_mm = 50.0;
};

/// Checks every field; the message names field, value and rule.
[[nodiscard]] Status validate(const BinOptions& options);

/// The camera numbers depth bins and range masks need: Z = f·B / (d + d0).
struct DisparityToRange {
  double focal_baseline_px_mm = 0.0;  ///< fx · baseline; 0 = unknown (depth bins then fail)
  double disparity_offset_px = 0.0;   ///< d0
  /// Range in mm of disparity d, or +inf when d + d0 <= 0.
  [[nodiscard]] double range_mm(double disparity_px) const;
  /// Disparity of range z_mm (> 0).
  [[nodiscard]] double disparity_px(double z_mm) const;
};

/// A bin table for one matcher search range: a lookup per sixteenth of a pixel.
class DisparityBins {
 public:
  /// `max_disparity` is the matcher's D (sixteenths above 16·D go to D's bin).
  static Expected<DisparityBins> create(const BinOptions& options, int max_disparity,
                                        const DisparityToRange& camera = {});

  [[nodiscard]] BinMode mode() const { return mode_; }
  /// The largest bin number (bins are 1..count(); 0 = no estimate).
  [[nodiscard]] int count() const { return static_cast<int>(centre_px_.size()) - 1; }
  /// Bin of a disparity × 16; 0 for 0.
  [[nodiscard]] std::uint16_t of_sixteenths(std::uint16_t s) const {
    return lut_[s < lut_.size() ? s : lut_.size() - 1];
  }
  /// A bin's representative disparity, px: its centre (its level for levels).
  [[nodiscard]] double centre_px(int bin) const { return centre_px_[static_cast<std::size_t>(bin)]; }
  /// The largest bin whose centre is <= px (0 when none): "erase up to px".
  [[nodiscard]] int last_at_or_below(double px) const;
  /// The smallest bin whose centre is >= px (count() + 1 when none): "keep from px".
  [[nodiscard]] int first_at_or_above(double px) const;
  /// Bins per pixel of disparity around `px` (1 for levels, 1 / step for fixed).
  [[nodiscard]] double per_px(double px) const;

  /// out(x, y) = of_sixteenths(in(x, y)); sizes must match.
  void quantize(ImageView<const std::uint16_t> in, ImageView<std::uint16_t> out) const;

 private:
  BinMode mode_ = BinMode::kLevels;
  std::vector<std::uint16_t> lut_;  // index: sixteenths 0..16·D
  std::vector<double> centre_px_;   // index: bin 0..count (0 unused)
};

}  // namespace stereomap::vision
