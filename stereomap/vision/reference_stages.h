#pragma once
// Plain, slow versions of the vision stages, written straight from their definitions for the
// tests (the fast stages must match them exactly on random images) and as the benchmarks' peers.
// Each reads its input and writes a separate output, so "decisions read the input" holds by
// construction. Not part of the library's interface.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <queue>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/vision/floor_removal.h"
#include "stereomap/vision/labelling.h"

namespace stereomap::vision::reference {

/// Fig. A.1 as a column scan: begin and end markers of each run of one non-zero level; runs of
/// at most max_run rows are erased.
inline Disparity smooth_spikes(ConstDisparityView in, int max_run) {
  Disparity out = Disparity::copy_of(in);
  if (max_run <= 0) return out;
  for (int x = 0; x < in.width(); ++x) {
    int begin = 0;
    while (begin < in.height()) {
      const std::uint8_t level = in(x, begin);
      int end = begin;  // inclusive
      while (end + 1 < in.height() && in(x, end + 1) == level) ++end;
      if (level != 0 && end - begin + 1 <= max_run) {
        for (int y = begin; y <= end; ++y) out(x, y) = 0;
      }
      begin = end + 1;
    }
  }
  return out;
}

/// Melding and masking pixel by pixel: a pixel below m looks for the nearest pixels >= m above
/// and below it in the input; it takes the larger of their levels when both exist, the gap
/// between them is at most p pixels, and they differ by at most v; otherwise it becomes 0.
inline Disparity meld_and_mask(ConstDisparityView in, int mask, int proximity, int variance) {
  Disparity out(in.width(), in.height(), 0);
  for (int y = 0; y < in.height(); ++y) {
    for (int x = 0; x < in.width(); ++x) {
      const int v = in(x, y);
      if (v >= mask) {
        out(x, y) = static_cast<std::uint8_t>(v);
        continue;
      }
      int above = y - 1;
      while (above >= 0 && in(x, above) < mask) --above;
      int below = y + 1;
      while (below < in.height() && in(x, below) < mask) ++below;
      if (above < 0 || below >= in.height()) continue;
      const int a = in(x, above), b = in(x, below);
      if (below - above - 1 <= proximity && std::abs(a - b) <= variance) {
        out(x, y) = static_cast<std::uint8_t>(std::max(a, b));
      }
    }
  }
  return out;
}

/// The thesis's labelling loop: for each level from the largest present down to min_level,
/// seeds in raster order, each filled breadth-first (4-connected). Labels are numbered in that
/// order, so object i has label i + 1.
inline Labelling label_objects(ConstDisparityView in, int min_level) {
  Labelling out;
  out.labels = Image<std::int32_t>(in.width(), in.height(), 0);
  int max_level = 0;
  for (int y = 0; y < in.height(); ++y) {
    for (int x = 0; x < in.width(); ++x) max_level = std::max(max_level, int{in(x, y)});
  }
  auto at = [&](int x, int y) { return in.contains(x, y) ? int{in(x, y)} : -1; };
  for (int level = max_level; level >= min_level && level > 0; --level) {
    for (int y = 0; y < in.height(); ++y) {
      for (int x = 0; x < in.width(); ++x) {
        if (at(x, y) != level || out.labels(x, y) != 0) continue;
        if (at(x - 1, y) != level || at(x + 1, y) != level || at(x, y - 1) != level ||
            at(x, y + 1) != level) {
          continue;
        }
        LabelledObject o;
        o.label = static_cast<std::int32_t>(out.objects.size() + 1);
        o.level = level;
        o.min_x = o.max_x = x;
        o.min_y = o.max_y = y;
        o.seed = {x, y};
        std::queue<PixelPoint> queue;
        queue.push({x, y});
        out.labels(x, y) = o.label;
        while (!queue.empty()) {
          const PixelPoint p = queue.front();
          queue.pop();
          ++o.pixel_count;
          o.min_x = std::min(o.min_x, p.x);
          o.max_x = std::max(o.max_x, p.x);
          o.min_y = std::min(o.min_y, p.y);
          o.max_y = std::max(o.max_y, p.y);
          const PixelPoint next[4] = {{p.x - 1, p.y}, {p.x + 1, p.y}, {p.x, p.y - 1}, {p.x, p.y + 1}};
          for (const PixelPoint& q : next) {
            if (at(q.x, q.y) == level && out.labels(q.x, q.y) == 0) {
              out.labels(q.x, q.y) = o.label;
              queue.push(q);
            }
          }
        }
        out.objects.push_back(o);
      }
    }
  }
  return out;
}

/// Floor removal pixel by pixel from the 3D point of each pixel: in a floor row it goes when its
/// disparity is within tolerance of (or below) the floor's, or when the point lies lower than
/// min_obstacle_height; in a ceiling row (kFloorAndCeiling) when it is within tolerance of (or
/// below) the ceiling's disparity.
inline Disparity remove_floor(ConstDisparityView in, const FloorOptions& options,
                              const FloorGeometry& geometry) {
  Disparity out = Disparity::copy_of(in);
  if (options.mode == FloorMode::kOff) return out;
  const double fxb = geometry.rig.intrinsics.fx * geometry.rig.baseline_mm;
  const double h = geometry.mount.height_mm;
  for (int y = 0; y < in.height(); ++y) {
    const double g = ray_descent(geometry, y);
    for (int x = 0; x < in.width(); ++x) {
      const int d = in(x, y);
      if (d == 0) continue;
      bool erase = false;
      if (g > 0) {
        const double height_above_floor = h - fxb / d * g;
        erase = d <= floor_disparity_px(geometry, y) + options.tolerance_levels ||
                height_above_floor < options.min_obstacle_height_mm;
      } else if (g < 0 && options.mode == FloorMode::kFloorAndCeiling) {
        erase = d <= ceiling_disparity_px(geometry, options.ceiling_height_mm, y) +
                         options.tolerance_levels;
      }
      if (erase) out(x, y) = 0;
    }
  }
  return out;
}

}  // namespace stereomap::vision::reference
