#pragma once
// Disparity quality against ground truth, the Middlebury/KITTI way: the share of bad pixels
// (error above a threshold) over pixels with ground truth, counted once with missing estimates
// as bad and once over estimated pixels only, plus mean absolute error and density.

#include <array>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::stereo {

/// Bad-pixel rates for one threshold.
struct BadPixelRate {
  double threshold_px = 0;          ///< a pixel is bad when |estimate − truth| > threshold_px
  double percent_with_missing = 0;  ///< bad or missing, in % of the pixels with ground truth
  double percent_of_estimated = 0;  ///< bad, in % of the pixels with ground truth and estimate
};

/// Figures of one disparity image. Pixels with ground truth: truth > 0 and finite, inside the
/// mask when one is given; an estimate is missing where it is ≤ 0 or not finite.
struct DisparityMetrics {
  long gt_pixels = 0;                 ///< pixels with ground truth (inside the mask)
  long estimated_pixels = 0;          ///< of those, the ones with an estimate
  double density_percent = 0;         ///< estimated_pixels / gt_pixels, in %
  double mean_abs_error_px = 0;       ///< over estimated pixels with ground truth
  std::array<BadPixelRate, 3> bad{};  ///< thresholds 1, 2 and 4 px (bad-1, bad-2, bad-4)
};

/// Evaluates `estimate` against `truth` (same size, disparities in pixels, 0 = none). `mask`,
/// when not empty, must have the same size; only its nonzero pixels count. Errors: sizes differ,
/// or no pixel has ground truth.
Expected<DisparityMetrics> evaluate_disparity(ImageView<const float> estimate,
                                              ImageView<const float> truth,
                                              ImageView<const std::uint8_t> mask = {});

/// Same for integer levels (0 = no estimate).
Expected<DisparityMetrics> evaluate_disparity(ConstDisparityView estimate,
                                              ImageView<const float> truth,
                                              ImageView<const std::uint8_t> mask = {});

}  // namespace stereomap::stereo
