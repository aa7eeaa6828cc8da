#include "stereomap/vision/meld_mask.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include "stereomap/core/range.h"
#include "stereomap/vision/flag_scan.h"

namespace stereomap::vision {

namespace {

// Columns handled together; their state lives on the stack (see spike_smoothing.cpp).
constexpr int kStrip = 64;

Status check_range(const char* field, int value, int lo, int hi) {
  return check_in(std::string("meld.") + field, value, closed(lo, hi));
}

}  // namespace

Status validate(const MeldMaskOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(check_range("mask_level", options.mask_level, 1, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("proximity_px", options.proximity_px, 0, 254));
  STEREOMAP_RETURN_IF_ERROR(check_range("variance_levels", options.variance_levels, 0, 255));
  STEREOMAP_RETURN_IF_ERROR(
      check_range("mask_max_level", options.mask_max_level, options.mask_level, 65535));
  return Status::ok();
}

namespace {

template <typename T>
MeldMaskStats meld(const MeldMaskOptions& options, ImageView<T> disparity) {
  MeldMaskStats stats;
  if (disparity.empty()) return stats;
  constexpr int kMax = std::numeric_limits<T>::max();
  const int height = disparity.height();
  const std::ptrdiff_t stride = disparity.stride();
  const auto mask = static_cast<T>(std::clamp(options.mask_level, 1, kMax));
  const auto mask_max = static_cast<T>(std::clamp(options.mask_max_level, 1, kMax));
  const auto proximity = static_cast<std::uint8_t>(std::clamp(options.proximity_px, 0, 254));
  const auto variance = static_cast<T>(std::clamp(options.variance_levels, 0, kMax));

  // Row-major walk over strips of columns, with the state of each column's open gap. Each row
  // is handled in two vectorisable loops and a scalar step for the marked columns only:
  //  1. mark the columns where a gap ends here (a pixel >= m under a run below m) and
  //     qualifies: bounded above, at most p long, bounds within v; the marked gaps are then
  //     filled upwards with the larger bound;
  //  2. erase the row's pixels below m and update the state. Erasing at once is what makes
  //     this one pass; `gap_nonzero` remembers how many non-zero pixels an open gap erased, so
  //     that a later fill takes them back out of `pixels_masked` and every pixel is counted once
  //     against the input.
  // The state is one byte per column so that the loops run on full-width byte vectors:
  // `gap_length` saturates at 255, beyond every allowed p (<= 254), so a saturated gap is never
  // filled, and `gap_nonzero` (<= gap_length) is only read for gaps that are filled.
  for (int x0 = 0; x0 < disparity.width(); x0 += kStrip) {
    const int n = std::min(kStrip, disparity.width() - x0);
    T* strip_top = disparity.row(0) + x0;
    std::array<T, kStrip> bound_level{};             // level of the last pixel >= m; 0 = none
    std::array<std::uint8_t, kStrip> gap_length{};   // pixels below m since then
    std::array<std::uint8_t, kStrip> gap_nonzero{};  // of those, how many were non-zero
    std::array<T, kStrip> fill{};                    // level to fill a gap ending here, or 0
    std::array<std::uint8_t, kStrip> fills{};        // fill[i] != 0
    for (int y = 0; y < height; ++y) {
      T* row = strip_top + y * stride;
      if (proximity > 0) {
        unsigned any = 0;
        for (int i = 0; i < n; ++i) {
          const T v = row[i];
          const T above = bound_level[i];
          const std::uint8_t len = gap_length[i];
          const T hi = std::max(v, above);
          const T lo = std::min(v, above);
          const bool qualifies = v >= mask && v <= mask_max && len != 0 && len <= proximity &&
                                 above != 0 && static_cast<T>(hi - lo) <= variance;
          fill[i] = qualifies ? hi : T{0};
          fills[i] = qualifies;
          any |= fills[i];
        }
        if (any != 0) {
          detail::for_each_flag(fills.data(), n, [&](int i) {
            const int len = gap_length[i];
            T* p = row + i - len * stride;
            for (int k = 0; k < len; ++k, p += stride) *p = fill[i];
            stats.pixels_melded += len;
            stats.pixels_masked -= gap_nonzero[i];
            ++stats.gaps_filled;
          });
        }
      }
      // Written with byte masks (keep = 0xFF or 0) rather than branches so that it vectorises.
      unsigned masked = 0;
      for (int i = 0; i < n; ++i) {
        const T v = row[i];
        const bool kept = (v >= mask) & (v <= mask_max);
        const auto keep = static_cast<std::uint8_t>(0u - static_cast<unsigned>(kept));
        const auto keep_value = static_cast<T>(0u - static_cast<unsigned>(kept));
        const auto erased_nonzero = static_cast<std::uint8_t>((v != 0) & !kept);
        masked += erased_nonzero;
        const std::uint8_t len = gap_length[i];
        gap_nonzero[i] = static_cast<std::uint8_t>((gap_nonzero[i] + erased_nonzero) & ~keep);
        gap_length[i] = static_cast<std::uint8_t>((len + (len != 255)) & ~keep);
        bound_level[i] = static_cast<T>((v & keep_value) | (bound_level[i] & ~keep_value));
        row[i] = static_cast<T>(v & keep_value);
      }
      stats.pixels_masked += static_cast<int>(masked);
    }
  }
  return stats;
}

}  // namespace

MeldMaskStats meld_and_mask(const MeldMaskOptions& options, DisparityView disparity) {
  return meld(options, disparity);
}

MeldMaskStats meld_and_mask(const MeldMaskOptions& options, ImageView<std::uint16_t> bins) {
  return meld(options, bins);
}

}  // namespace stereomap::vision
