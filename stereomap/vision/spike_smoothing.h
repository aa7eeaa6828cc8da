#pragma once
// Horizontal spike smoothing (thesis §3.6.1, fig. 3.3 and A.1): a mismatch of the scanline
// matcher shows up as a short horizontal streak, i.e. a few rows of equal disparity. Scanning each
// column, every vertical run of one non-zero level that is at most `max_run` pixels tall is erased.

#include <cstdint>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::vision {

/// Options of spike smoothing.
struct SpikeSmoothingOptions {
  /// s in the thesis: vertical runs of one level at most this many pixels tall are erased
  /// (set to 0); runs touching the top or bottom row count the same. 0 disables the stage.
  /// Pixels; range [0, 254]; default 10 (the thesis's corridor runs).
  int max_run = 10;
};

/// What spike smoothing changed.
struct SpikeSmoothingStats {
  int pixels_erased = 0;  ///< non-zero pixels set to 0
  int runs_erased = 0;    ///< vertical runs erased
};

/// Checks every field; the message names field, value and rule.
[[nodiscard]] Status validate(const SpikeSmoothingOptions& options);

/// Erases, in place, every vertical run of equal non-zero level that is at most
/// `options.max_run` pixels tall. Each maximal run is judged on the input image. O(W·H), one
/// pass; the result is idempotent (every surviving run is taller than `max_run`).
SpikeSmoothingStats smooth_spikes(const SpikeSmoothingOptions& options, DisparityView disparity);
/// The same on disparity bins (DisparityBins): runs are of one bin.
SpikeSmoothingStats smooth_spikes(const SpikeSmoothingOptions& options,
                                  ImageView<std::uint16_t> bins);

}  // namespace stereomap::vision
