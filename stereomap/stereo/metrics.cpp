#include "stereomap/stereo/metrics.h"

#include <cmath>
#include <string>
#include <vector>

namespace stereomap::stereo {
namespace {

constexpr std::array<double, 3> kThresholdsPx = {1.0, 2.0, 4.0};

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

template <typename Est>
Expected<DisparityMetrics> evaluate(ImageView<const Est> estimate, ImageView<const float> truth,
                                    ImageView<const std::uint8_t> mask) {
  if (estimate.width() != truth.width() || estimate.height() != truth.height()) {
    return Status::error("estimate is " + size_text(estimate.width(), estimate.height()) +
                         " but ground truth is " + size_text(truth.width(), truth.height()) +
                         ": sizes must be equal");
  }
  const bool masked = !mask.empty();
  if (masked && (mask.width() != truth.width() || mask.height() != truth.height())) {
    return Status::error("mask is " + size_text(mask.width(), mask.height()) +
                         " but ground truth is " + size_text(truth.width(), truth.height()) +
                         ": sizes must be equal");
  }
  DisparityMetrics m;
  std::array<long, 3> bad{};
  double abs_sum = 0;
  for (int y = 0; y < truth.height(); ++y) {
    const Est* e = estimate.row(y);
    const float* t = truth.row(y);
    const std::uint8_t* k = masked ? mask.row(y) : nullptr;
    for (int x = 0; x < truth.width(); ++x) {
      if (k != nullptr && k[x] == 0) continue;
      const float tv = t[x];
      if (!(std::isfinite(tv) && tv > 0.0f)) continue;
      ++m.gt_pixels;
      const double ev = static_cast<double>(e[x]);
      if (!(std::isfinite(ev) && ev > 0.0)) continue;
      ++m.estimated_pixels;
      const double err = std::abs(ev - static_cast<double>(tv));
      abs_sum += err;
      for (std::size_t i = 0; i < kThresholdsPx.size(); ++i) {
        if (err > kThresholdsPx[i]) ++bad[i];
      }
    }
  }
  if (m.gt_pixels == 0) {
    return Status::error(masked ? "no pixel inside the mask has ground truth"
                                : "ground truth has no valid pixel (all 0 or not finite)");
  }
  const auto gt = static_cast<double>(m.gt_pixels);
  const auto est = static_cast<double>(m.estimated_pixels);
  const double missing = gt - est;
  m.density_percent = 100.0 * est / gt;
  m.mean_abs_error_px = est > 0 ? abs_sum / est : 0.0;
  for (std::size_t i = 0; i < kThresholdsPx.size(); ++i) {
    const auto b = static_cast<double>(bad[i]);
    m.bad[i].threshold_px = kThresholdsPx[i];
    m.bad[i].percent_with_missing = 100.0 * (b + missing) / gt;
    m.bad[i].percent_of_estimated = est > 0 ? 100.0 * b / est : 0.0;
  }
  return m;
}

}  // namespace

Expected<DisparityMetrics> evaluate_disparity(ImageView<const float> estimate,
                                              ImageView<const float> truth,
                                              ImageView<const std::uint8_t> mask) {
  return evaluate<float>(estimate, truth, mask);
}

Expected<DisparityMetrics> evaluate_disparity(ConstDisparityView estimate,
                                              ImageView<const float> truth,
                                              ImageView<const std::uint8_t> mask) {
  return evaluate<std::uint8_t>(estimate, truth, mask);
}

}  // namespace stereomap::stereo
