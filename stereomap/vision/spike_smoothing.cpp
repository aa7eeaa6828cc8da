#include "stereomap/vision/spike_smoothing.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include "stereomap/vision/flag_scan.h"

namespace stereomap::vision {

namespace {

// Columns handled together: the per-column run state of one strip lives on the stack, and each
// row of the strip is one cache line, so the column scan of fig. A.1 becomes a row-major walk.
constexpr int kStrip = 64;

}  // namespace

Status validate(const SpikeSmoothingOptions& options) {
  if (options.max_run < 0 || options.max_run > 254) {
    return Status::error("spikes.max_run = " + std::to_string(options.max_run) +
                         ": must be in [0, 254]");
  }
  return Status::ok();
}

namespace {

template <typename T>
SpikeSmoothingStats smooth(const SpikeSmoothingOptions& options, ImageView<T> disparity) {
  SpikeSmoothingStats stats;
  if (options.max_run <= 0 || disparity.empty()) return stats;
  const auto max_run = static_cast<std::uint8_t>(std::min(options.max_run, 254));
  const int height = disparity.height();
  const std::ptrdiff_t stride = disparity.stride();

  // Erases the `length` rows above row `end` in the column starting at `top`.
  auto erase = [&](T* top, int end, int length) {
    T* p = top + (end - length) * stride;
    for (int k = 0; k < length; ++k, p += stride) *p = 0;
    stats.pixels_erased += length;
    ++stats.runs_erased;
  };

  // Fig. A.1 keeps, per column, the level and start of the open run and closes the run when the
  // level changes. Here the same state is kept for a strip of columns and updated a row at a
  // time, branch-free so that it vectorises; a run's length saturates at 255, beyond every
  // allowed max_run (<= 254), so a saturated run is never erased. A run decided to be a spike
  // is erased upwards at once: later decisions read the run state, never the erased pixels.
  for (int x0 = 0; x0 < disparity.width(); x0 += kStrip) {
    const int n = std::min(kStrip, disparity.width() - x0);
    T* strip_top = disparity.row(0) + x0;
    std::array<T, kStrip> level{};              // level of the open run in each column
    std::array<std::uint8_t, kStrip> length{};  // its length so far (saturating)
    std::array<std::uint8_t, kStrip> spike{};   // length of a spike closed at this row, or 0
    std::copy_n(strip_top, n, level.begin());
    std::fill_n(length.begin(), n, std::uint8_t{1});
    for (int y = 1; y < height; ++y) {
      const T* row = strip_top + y * stride;
      unsigned any = 0;
      for (int i = 0; i < n; ++i) {
        const T v = row[i];
        const std::uint8_t len = length[i];
        const bool changed = v != level[i];
        const bool is_spike = changed && level[i] != 0 && len <= max_run;
        spike[i] = is_spike ? len : std::uint8_t{0};
        any |= spike[i];
        length[i] = changed ? std::uint8_t{1} : static_cast<std::uint8_t>(len + (len != 255));
        level[i] = v;
      }
      if (any != 0) {
        detail::for_each_flag(spike.data(), n,
                              [&](int i) { erase(strip_top + i, y, spike[i]); });
      }
    }
    for (int i = 0; i < n; ++i) {
      if (level[i] != 0 && length[i] <= max_run) erase(strip_top + i, height, length[i]);
    }
  }
  return stats;
}

}  // namespace

SpikeSmoothingStats smooth_spikes(const SpikeSmoothingOptions& options, DisparityView disparity) {
  return smooth(options, disparity);
}

SpikeSmoothingStats smooth_spikes(const SpikeSmoothingOptions& options,
                                  ImageView<std::uint16_t> bins) {
  return smooth(options, bins);
}

}  // namespace stereomap::vision
