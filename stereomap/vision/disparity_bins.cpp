#include "stereomap/vision/disparity_bins.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

#include "stereomap/core/number_text.h"

namespace stereomap::vision {

std::string_view bin_mode_name(BinMode mode) {
  switch (mode) {
    case BinMode::kLevels: return "levels";
    case BinMode::kFixed: return "fixed";
    case BinMode::kDepth: return "depth";
  }
  return "?";
}

Expected<BinMode> parse_bin_mode(std::string_view name) {
  for (BinMode m : {BinMode::kLevels, BinMode::kFixed, BinMode::kDepth}) {
    if (name == bin_mode_name(m)) return m;
  }
  return Status::error("bins.mode = '" + std::string(name) + "': must be levels, fixed or depth");
}

Status validate(const BinOptions& o) {
  if (o.mode != BinMode::kLevels && o.mode != BinMode::kFixed && o.mode != BinMode::kDepth) {
    return Status::error("bins.mode = " + std::to_string(static_cast<int>(o.mode)) +
                         ": must be levels, fixed or depth");
  }
  const double sixteenths = o.step_px * 16.0;
  if (!(o.step_px >= 1.0 / 16 && o.step_px <= 4.0) || sixteenths != std::round(sixteenths)) {
    return Status::error("bins.step_px = " + number_text(o.step_px) +
                         ": must be a multiple of 1/16 (0.0625) in [0.0625, 4]");
  }
  if (!(o.depth_step_mm >= 1.0 && o.depth_step_mm <= 10000.0)) {
    return Status::error("bins.depth_step_mm = " + number_text(o.depth_step_mm) +
                         ": must be in [1, 10000]");
  }
  return Status::ok();
}

double DisparityToRange::range_mm(double disparity_px) const {
  const double d = disparity_px + disparity_offset_px;
  return d > 0 ? focal_baseline_px_mm / d : std::numeric_limits<double>::infinity();
}

double DisparityToRange::disparity_px(double z_mm) const {
  return focal_baseline_px_mm / z_mm - disparity_offset_px;
}

Expected<DisparityBins> DisparityBins::create(const BinOptions& options, int max_disparity,
                                              const DisparityToRange& camera) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  if (max_disparity < 1 || max_disparity > 255) {
    return Status::error("matcher.max_disparity = " + std::to_string(max_disparity) +
                         ": must be in [1, 255]");
  }
  DisparityBins b;
  b.mode_ = options.mode;
  const int top = 16 * max_disparity;
  b.lut_.assign(static_cast<std::size_t>(top) + 1, 0);
  b.centre_px_.assign(1, 0.0);
  switch (options.mode) {
    case BinMode::kLevels:
      // As stereo::sixteenths_to_levels: rounded, in [1, D].
      for (int s = 1; s <= top; ++s) {
        b.lut_[static_cast<std::size_t>(s)] =
            static_cast<std::uint16_t>(std::clamp((s + 8) >> 4, 1, max_disparity));
      }
      for (int level = 1; level <= max_disparity; ++level) b.centre_px_.push_back(level);
      break;
    case BinMode::kFixed: {
      const int k = static_cast<int>(std::lround(options.step_px * 16));
      const int count = std::max(1, (top + k / 2) / k);
      for (int s = 1; s <= top; ++s) {
        b.lut_[static_cast<std::size_t>(s)] =
            static_cast<std::uint16_t>(std::clamp((s + k / 2) / k, 1, count));
      }
      for (int bin = 1; bin <= count; ++bin) b.centre_px_.push_back(bin * options.step_px);
      break;
    }
    case BinMode::kDepth: {
      if (!(camera.focal_baseline_px_mm > 0)) {
        return Status::error("bins.mode = depth: needs the camera's fx and baseline");
      }
      // Walk the sixteenths from far to near; a new bin starts whenever the range crosses into
      // another depth_step_mm slot. Where the slots are narrower than a sixteenth, each
      // sixteenth is its own bin.
      long slot = std::numeric_limits<long>::max();
      int first = 1;
      auto close = [&](int last) {
        b.centre_px_.push_back((first + last) / 32.0);
      };
      for (int s = 1; s <= top; ++s) {
        const double z = camera.range_mm(s / 16.0);
        const long here = std::isfinite(z) ? static_cast<long>(std::floor(z / options.depth_step_mm))
                                           : std::numeric_limits<long>::max();
        if (s == 1 || here != slot) {
          if (s > 1) close(s - 1);
          first = s;
          slot = here;
        }
        b.lut_[static_cast<std::size_t>(s)] = static_cast<std::uint16_t>(b.centre_px_.size());
      }
      close(top);
      break;
    }
  }
  return b;
}

int DisparityBins::last_at_or_below(double px) const {
  int bin = 0;
  // Slack so that a threshold that is a whole level in exact arithmetic keeps that level.
  while (bin < count() && centre_px_[static_cast<std::size_t>(bin) + 1] <= px + 1e-9) ++bin;
  return bin;
}

int DisparityBins::first_at_or_above(double px) const {
  int bin = 1;
  while (bin <= count() && centre_px_[static_cast<std::size_t>(bin)] < px - 1e-9) ++bin;
  return bin;
}

double DisparityBins::per_px(double px) const {
  if (mode_ == BinMode::kLevels) return 1.0;
  if (mode_ == BinMode::kFixed) return 1.0 / centre_px_[1];
  const auto s = static_cast<std::uint16_t>(std::clamp(std::lround(px * 16), 1L,
                                                       static_cast<long>(lut_.size()) - 1));
  const std::uint16_t bin = lut_[s];
  int lo = s, hi = s;
  while (lo > 1 && lut_[static_cast<std::size_t>(lo) - 1] == bin) --lo;
  while (hi + 1 < static_cast<int>(lut_.size()) && lut_[static_cast<std::size_t>(hi) + 1] == bin) ++hi;
  return 16.0 / (hi - lo + 1);
}

void DisparityBins::quantize(ImageView<const std::uint16_t> in, ImageView<std::uint16_t> out) const {
  assert(in.width() == out.width() && in.height() == out.height());
  const std::uint16_t* lut = lut_.data();
  const auto last = static_cast<std::uint16_t>(lut_.size() - 1);
  for (int y = 0; y < in.height(); ++y) {
    const std::uint16_t* s = in.row(y);
    std::uint16_t* d = out.row(y);
    for (int x = 0; x < in.width(); ++x) d[x] = lut[std::min(s[x], last)];
  }
}

}  // namespace stereomap::vision
