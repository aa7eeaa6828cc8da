#pragma once
// Melding and masking, the thesis's "smart mask" (§3.6.2, fig. 3.5 and 3.6). Masking keeps only
// close objects (levels >= m, and <= an optional upper limit); melding closes short vertical gaps that noise and spike smoothing
// cut into an object, so that labelling sees one object instead of several.

#include <cstdint>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::vision {

/// Options of melding and masking.
struct MeldMaskOptions {
  /// m: pixels at this level or above are kept, all others are erased unless melded.
  /// Disparity levels; range [1, 255]; default 17 (the thesis's corridor runs at D = 20).
  int mask_level = 17;
  /// The largest value kept: pixels above it are erased (and melded) as those below m. The
  /// thesis has no such limit; VisionStages sets it from range.min_range_mm. Range [m, 65535];
  /// default 65535 (none).
  int mask_max_level = 65535;
  /// p: the tallest vertical gap (run of pixels below m) that melding fills. 0 = mask only.
  /// Pixels; range [0, 254]; default 5.
  int proximity_px = 5;
  /// v: the most the levels just above and just below a gap may differ for it to be filled.
  /// Disparity levels; range [0, 255]; default 1.
  int variance_levels = 1;
};

/// What melding and masking changed (each pixel is counted once, against the input).
struct MeldMaskStats {
  int pixels_masked = 0;  ///< non-zero pixels below m that became 0
  int pixels_melded = 0;  ///< pixels below m (zero or not) filled with a neighbour's level
  int gaps_filled = 0;    ///< vertical gaps filled
  [[nodiscard]] int pixels_changed() const { return pixels_masked + pixels_melded; }
};

/// Checks every field; the message names field, value and rule.
[[nodiscard]] Status validate(const MeldMaskOptions& options);

/// In place. "Below m" reads "outside [m, mask_max_level]" throughout. In each column, a gap is
/// a maximal vertical run of pixels below m. A gap of at most
/// p pixels whose bounds (the pixels just above and just below it, both >= m) differ by at most
/// v is filled with the larger bound; every other pixel below m becomes 0. Gaps touching the top
/// or bottom row have one bound only and are erased. Every decision reads the input: a gap's
/// bounds are pixels >= m, which this stage never changes. O(W·H), one pass.
///
/// The thesis asks that a filled pixel finds both bounds "within p pixels above and below"; we
/// apply that to the whole gap (every one of its pixels must see both), which holds exactly when
/// the gap is at most p tall. Judging pixel by pixel would fill only the middle of gaps of
/// p+1 .. 2p-1 pixels and leave floating stripes.
MeldMaskStats meld_and_mask(const MeldMaskOptions& options, DisparityView disparity);
/// The same on disparity bins (DisparityBins); the options are then in bins, not levels, and
/// mask_level may be up to 65535.
MeldMaskStats meld_and_mask(const MeldMaskOptions& options, ImageView<std::uint16_t> bins);

}  // namespace stereomap::vision
