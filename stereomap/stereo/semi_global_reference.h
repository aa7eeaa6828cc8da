#pragma once
// The semi-global matcher written the obvious way, for the tests: the whole cost volume and each
// path's volume in plain int arrays, every path walked pixel by pixel in its own direction. The
// fast matcher (semi_global.cpp) must give exactly the same disparities.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

#include "stereomap/core/cv_interop.h"

#include "stereomap/core/image.h"
#include "stereomap/stereo/birchfield_tomasi.h"
#include "stereomap/stereo/semi_global.h"

namespace stereomap::stereo::reference {

/// Levels the matcher carries per pixel: D + 1 rounded up to 8; those above D cost
/// kSgmInvalidCost (they take part in each path's minimum, as in the fast code).
inline int sgm_levels(int max_disparity) { return (max_disparity + 1 + 7) / 8 * 8; }

/// Census of pixel (x, y) with clamped coordinates.
inline std::uint64_t census_at(GrayView img, CensusWindow window, int x, int y) {
  const CensusShape s = census_shape(window);
  const auto at = [&img](int xx, int yy) {
    return img(std::clamp(xx, 0, img.width() - 1), std::clamp(yy, 0, img.height() - 1));
  };
  std::uint64_t bits = 0;
  int bit = 0;
  const int c = at(x, y);
  for (int dy = -s.height / 2; dy <= s.height / 2; ++dy) {
    for (int dx = -s.width / 2; dx <= s.width / 2; ++dx) {
      if (dx == 0 && dy == 0) continue;
      if (at(x + dx, y + dy) < c) bits |= std::uint64_t{1} << bit;
      ++bit;
    }
  }
  return bits;
}

/// Disparity × 16 (0 = none) before median, speckle removal and fill. Vertical and diagonal
/// paths start at row `path_row_begin` (going down) and at row `path_row_end − 1` (going up),
/// as they do at a band's overlap rows; only rows in [path_row_begin, path_row_end) are valid.
inline Image<std::uint16_t> semi_global(GrayView left, GrayView right, int max_disparity,
                                        const SemiGlobalOptions& o, int path_row_begin,
                                        int path_row_end) {
  const int w = left.width();
  const int h = left.height();
  const int n = sgm_levels(max_disparity);
  auto idx = [w, n](int x, int y, int d) {
    return (static_cast<std::size_t>(y) * w + x) * n + d;
  };
  // The census sees the images smoothed when asked (OpenCV's Gaussian, as in the fast code);
  // the intensity term sees them as they are.
  cv::Mat smooth_left = as_mat(left).clone();
  cv::Mat smooth_right = as_mat(right).clone();
  if (o.prefilter_sigma_px > 0) {
    cv::GaussianBlur(as_mat(left), smooth_left, cv::Size(0, 0), o.prefilter_sigma_px);
    cv::GaussianBlur(as_mat(right), smooth_right, cv::Size(0, 0), o.prefilter_sigma_px);
  }
  const GrayView census_left_image = as_view<std::uint8_t>(std::as_const(smooth_left));
  const GrayView census_right_image = as_view<std::uint8_t>(std::as_const(smooth_right));
  std::vector<int> cost(static_cast<std::size_t>(w) * h * n);
  std::vector<std::uint64_t> census_right(static_cast<std::size_t>(w));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) census_right[x] = census_at(census_right_image, o.census, x, y);
    for (int x = 0; x < w; ++x) {
      const std::uint64_t cl = census_at(census_left_image, o.census, x, y);
      for (int d = 0; d < n; ++d) {
        if (d > max_disparity || d > x) {
          cost[idx(x, y, d)] = kSgmInvalidCost;
          continue;
        }
        const int bt = bt_dissimilarity(left.row(y), right.row(y), w, x, d,
                                        DissimilarityMode::kSymmetric);
        cost[idx(x, y, d)] = std::popcount(cl ^ census_right[x - d]) +
                             std::min(o.intensity_weight * bt, o.intensity_cap);
      }
    }
  }
  std::vector<int> sum(cost.size(), 0);
  std::vector<int> path(cost.size(), 0);
  const int dirs8[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  for (int k = 0; k < o.paths; ++k) {
    const int dx = dirs8[k][0];
    const int dy = dirs8[k][1];
    // Visit pixels so that p − r comes first: rows in the direction of dy, columns of dx.
    for (int yi = 0; yi < h; ++yi) {
      const int y = dy >= 0 ? yi : h - 1 - yi;
      for (int xi = 0; xi < w; ++xi) {
        const int x = dx >= 0 ? xi : w - 1 - xi;
        const int px = x - dx;
        const int py = y - dy;
        const bool start = px < 0 || px >= w || py < path_row_begin || py >= path_row_end ||
                           y < path_row_begin || y >= path_row_end;
        if (start) {
          for (int d = 0; d < n; ++d) path[idx(x, y, d)] = cost[idx(x, y, d)];
        } else {
          int prev_min = path[idx(px, py, 0)];
          for (int d = 1; d < n; ++d) prev_min = std::min(prev_min, path[idx(px, py, d)]);
          const int p2 =
              sgm_jump_penalty(o.p1, o.p2, o.p2_adaptation, std::abs(left(x, y) - left(px, py)));
          for (int d = 0; d < n; ++d) {
            int best = std::min(path[idx(px, py, d)], prev_min + p2);
            if (d > 0) best = std::min(best, path[idx(px, py, d - 1)] + o.p1);
            if (d + 1 < n) best = std::min(best, path[idx(px, py, d + 1)] + o.p1);
            path[idx(x, y, d)] = cost[idx(x, y, d)] + best - prev_min;
          }
        }
        for (int d = 0; d < n; ++d) sum[idx(x, y, d)] += path[idx(x, y, d)];
      }
    }
  }
  Image<std::uint16_t> out(w, h, 0);
  std::vector<int> level(static_cast<std::size_t>(w));
  std::vector<int> right_level(static_cast<std::size_t>(w));
  for (int y = path_row_begin; y < path_row_end; ++y) {
    for (int x = 0; x < w; ++x) {
      const int top = std::min(max_disparity, x);
      int d = 0;
      for (int k = 1; k <= top; ++k) {
        if (sum[idx(x, y, k)] < sum[idx(x, y, d)]) d = k;
      }
      level[x] = d;
      const int best = sum[idx(x, y, d)];
      bool unique = d < top;  // a winner at the search's end gives no estimate
      if (o.uniqueness_ratio > 0) {
        for (int k = 0; k <= top; ++k) {
          if (std::abs(k - d) > 1 && sum[idx(x, y, k)] * (100 - o.uniqueness_ratio) < best * 100) {
            unique = false;
          }
        }
      }
      int value = d * 16;
      if (o.subpixel == SubpixelMode::kParabola && d > 0 && d < top) {
        const int minus = sum[idx(x, y, d - 1)];
        const int plus = sum[idx(x, y, d + 1)];
        const int curvature = std::max(minus + plus - 2 * best, 1);
        const int num = (minus - plus) * 16;
        const int den = 2 * curvature;
        const int offset = num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
        value += std::clamp(offset, -8, 8);
      }
      out(x, y) = unique ? static_cast<std::uint16_t>(std::max(value, 0)) : std::uint16_t{0};
    }
    if (o.lr_max_diff < 0) continue;
    for (int xr = 0; xr < w; ++xr) {
      const int top = std::min(max_disparity, w - 1 - xr);
      int d = 0;
      for (int k = 1; k <= top; ++k) {
        if (sum[idx(xr + k, y, k)] < sum[idx(xr + d, y, d)]) d = k;
      }
      right_level[xr] = d;
    }
    for (int x = 0; x < w; ++x) {
      if (out(x, y) != 0 && std::abs(right_level[x - level[x]] - level[x]) > o.lr_max_diff) {
        out(x, y) = 0;
      }
    }
  }
  return out;
}

}  // namespace stereomap::stereo::reference
