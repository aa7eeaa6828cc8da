#include "stereomap/vision/meld_mask.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace stereomap::vision {

namespace {

// Columns handled together; their state lives on the stack (see spike_smoothing.cpp).
constexpr int kStrip = 64;

Status check_range(const char* field, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    return Status::error(std::string("meld.") + field + " = " + std::to_string(value) +
                         ": must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return Status::ok();
}

}  // namespace

Status validate(const MeldMaskOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(check_range("mask_level", options.mask_level, 1, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("proximity_px", options.proximity_px, 0, 1024));
  STEREOMAP_RETURN_IF_ERROR(check_range("variance_levels", options.variance_levels, 0, 255));
  return Status::ok();
}

MeldMaskStats meld_and_mask(const MeldMaskOptions& options, DisparityView disparity) {
  MeldMaskStats stats;
  if (disparity.empty()) return stats;
  const int width = disparity.width();
  const int height = disparity.height();
  const std::ptrdiff_t stride = disparity.stride();
  const auto mask = static_cast<std::uint8_t>(std::clamp(options.mask_level, 1, 255));
  const int proximity = options.proximity_px;
  const int variance = options.variance_levels;

  // Row-major walk over strips of columns. Each row is handled in two loops:
  //  1. only where a gap ends (a pixel >= m under a pixel < m): decide the gap from the state,
  //     i.e. from its upper bound's level and its length, and fill it upwards if it qualifies;
  //  2. for every pixel, branch-free so that it vectorises: erase pixels below m and update the
  //     per-column state. Erasing at once is what makes this one pass; `gap_nonzero` remembers
  //     how many non-zero pixels an open gap erased, so a later fill can take them back out of
  //     `pixels_masked` and every pixel is counted once against the input.
  // The state uses 16 bits so the vector loop stays narrow: `gap_length` saturates at 65535,
  // beyond every allowed proximity (<= 1024), so a saturated gap is never filled.
  for (int x0 = 0; x0 < width; x0 += kStrip) {
    const int n = std::min(kStrip, width - x0);
    std::uint8_t* strip_top = disparity.row(0) + x0;
    std::array<std::uint8_t, kStrip> bound_level{};   // level of the last pixel >= m; 0 = none
    std::array<std::uint16_t, kStrip> gap_length{};   // pixels below m since then
    std::array<std::uint16_t, kStrip> gap_nonzero{};  // of those, how many were non-zero
    for (int y = 0; y < height; ++y) {
      std::uint8_t* row = strip_top + y * stride;
      if (proximity > 0) {
        unsigned gap_ends = 0;
        for (int i = 0; i < n; ++i) {
          gap_ends |= static_cast<unsigned>(row[i] >= mask) & static_cast<unsigned>(gap_length[i] != 0);
        }
        if (gap_ends != 0) {
          for (int i = 0; i < n; ++i) {
            const int level = row[i];
            const int length = gap_length[i];
            const int above = bound_level[i];
            if (level < mask || length == 0 || above == 0 || length > proximity ||
                std::abs(level - above) > variance) {
              continue;
            }
            const auto fill = static_cast<std::uint8_t>(std::max(level, above));
            std::uint8_t* p = row + i - length * stride;
            for (int k = 0; k < length; ++k, p += stride) *p = fill;
            stats.pixels_melded += length;
            stats.pixels_masked -= gap_nonzero[i];
            ++stats.gaps_filled;
          }
        }
      }
      int masked = 0;
      for (int i = 0; i < n; ++i) {
        const std::uint8_t v = row[i];
        const bool keep = v >= mask;
        const auto erased_nonzero = static_cast<std::uint16_t>(!keep && v != 0);
        masked += erased_nonzero;
        gap_nonzero[i] = keep ? std::uint16_t{0}
                              : static_cast<std::uint16_t>(gap_nonzero[i] + erased_nonzero);
        gap_length[i] = keep ? std::uint16_t{0}
                             : static_cast<std::uint16_t>(gap_length[i] + (gap_length[i] != 0xFFFF));
        bound_level[i] = keep ? v : bound_level[i];
        row[i] = keep ? v : std::uint8_t{0};
      }
      stats.pixels_masked += masked;
    }
  }
  return stats;
}

}  // namespace stereomap::vision
