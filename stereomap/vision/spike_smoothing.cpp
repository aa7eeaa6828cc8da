#include "stereomap/vision/spike_smoothing.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

namespace stereomap::vision {

namespace {

// Columns handled together: the per-column run state of one strip lives on the stack, and each
// row of the strip is one cache line, so the column scan of fig. A.1 becomes a row-major walk.
constexpr int kStrip = 64;

// True when the n bytes are equal. Written as an OR of XORs (no early exit) so that the compiler
// turns it into a few vector instructions; most rows of a disparity image continue the runs of
// the row above, and this lets the scalar loop below skip them.
inline bool same_bytes(const std::uint8_t* a, const std::uint8_t* b, int n) {
  unsigned acc = 0;
  for (int i = 0; i < n; ++i) acc |= static_cast<unsigned>(a[i] ^ b[i]);
  return acc == 0;
}

}  // namespace

Status validate(const SpikeSmoothingOptions& options) {
  if (options.max_run < 0 || options.max_run > 65535) {
    return Status::error("spikes.max_run = " + std::to_string(options.max_run) +
                         ": must be in [0, 65535]");
  }
  return Status::ok();
}

SpikeSmoothingStats smooth_spikes(const SpikeSmoothingOptions& options, DisparityView disparity) {
  SpikeSmoothingStats stats;
  const int max_run = options.max_run;
  if (max_run <= 0 || disparity.empty()) return stats;
  const int width = disparity.width();
  const int height = disparity.height();
  const std::ptrdiff_t stride = disparity.stride();

  // Erases rows [begin, end) of column x when the run there is a spike. The run's level comes
  // from the state, not from the image, so erasing rows above never disturbs a later decision.
  auto close_run = [&](std::uint8_t* column_top, int begin, int end, std::uint8_t level) {
    const int length = end - begin;
    if (level == 0 || length > max_run) return;
    std::uint8_t* p = column_top + begin * stride;
    for (int k = 0; k < length; ++k, p += stride) *p = 0;
    stats.pixels_erased += length;
    ++stats.runs_erased;
  };

  for (int x0 = 0; x0 < width; x0 += kStrip) {
    const int n = std::min(kStrip, width - x0);
    std::uint8_t* strip_top = disparity.row(0) + x0;
    std::array<std::uint8_t, kStrip> run_level{};  // level of the open run in each column
    std::array<int, kStrip> run_begin{};           // its first row
    std::copy_n(strip_top, n, run_level.begin());
    for (int y = 1; y < height; ++y) {
      const std::uint8_t* row = disparity.row(y) + x0;
      if (same_bytes(row, run_level.data(), n)) continue;
      for (int i = 0; i < n; ++i) {
        const std::uint8_t v = row[i];
        if (v == run_level[i]) continue;
        close_run(strip_top + i, run_begin[i], y, run_level[i]);
        run_level[i] = v;
        run_begin[i] = y;
      }
    }
    for (int i = 0; i < n; ++i) close_run(strip_top + i, run_begin[i], height, run_level[i]);
  }
  return stats;
}

}  // namespace stereomap::vision
