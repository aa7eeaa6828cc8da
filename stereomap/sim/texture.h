#pragma once
// Procedural albedo textures in world units. Each material's pattern is generated once into a
// periodic tile of 512×512 texels whose size is given in millimetres (so the pattern shrinks with
// distance like a real surface), then area-filtered into a rip-map: every combination of 2×
// reductions along u and along v, each texel the mean of the texels it covers. The renderer picks
// the level whose texels match a sample's footprint on the surface along each axis separately
// (walls seen at a grazing angle are compressed along u only) and samples it bilinearly.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "stereomap/sim/scene.h"

namespace stereomap::sim {

/// floor() without a library call (x86-64's baseline has no SSE4.1 rounding instruction);
/// exact for |x| < 2^62.
inline double fast_floor(double x) {
  const auto t = static_cast<double>(static_cast<std::int64_t>(x));
  return t > x ? t - 1.0 : t;
}

class Texture {
 public:
  static constexpr int kLog2Size = 9;  ///< 512 texels per side at level 0
  static constexpr int kSize = 1 << kLog2Size;

  /// Generates `material`'s tile and its rip-map.
  static Texture bake(const Material& material);

  /// The pattern's period along u and v, mm.
  [[nodiscard]] double tile_u_mm() const { return texel_u_mm_ * kSize; }
  [[nodiscard]] double tile_v_mm() const { return texel_v_mm_ * kSize; }
  [[nodiscard]] double texel_u_mm() const { return texel_u_mm_; }
  [[nodiscard]] double texel_v_mm() const { return texel_v_mm_; }
  [[nodiscard]] double mean_albedo() const { return mean_; }

  /// The rip-map level along u for a footprint `extent_mm` wide (0 = finest); likewise for v.
  [[nodiscard]] int level_u(double extent_mm) const { return level_for(extent_mm * inv_u_); }
  [[nodiscard]] int level_v(double extent_mm) const { return level_for(extent_mm * inv_v_); }

  /// The u half of a bilinear lookup at level lu, reusable down a column of constant u.
  struct UColumn {
    std::int64_t x0 = 0, x1 = 0;
    float ax = 0.0f;
    int lu = 0;
  };
  [[nodiscard]] UColumn u_column(double u_mm, int lu) const {
    const double x = u_mm * inv_u_ * levels_[static_cast<std::size_t>(lu * (kLog2Size + 1))].scale_u - 0.5;
    const double fx = fast_floor(x);
    const auto ix = static_cast<std::int64_t>(fx);
    const std::int64_t mask = (kSize >> lu) - 1;
    return {ix & mask, (ix + 1) & mask, static_cast<float>(x - fx), lu};
  }
  /// Bilinear albedo at (column, v mm) from rip-map level (column.lu, lv); the tile wraps. It
  /// reads the column-major copy, so a walk down a wall's column stays in a few cache lines.
  [[nodiscard]] float sample_v(const UColumn& c, double v_mm, int lv) const {
    const Level& L = levels_[static_cast<std::size_t>(c.lu * (kLog2Size + 1) + lv)];
    const double y = v_mm * inv_v_ * L.scale_v - 0.5;
    const double fy = fast_floor(y);
    const auto iy = static_cast<std::int64_t>(fy);
    const float ay = static_cast<float>(y - fy);
    const std::int64_t y0 = iy & L.mask_v, y1 = (iy + 1) & L.mask_v;
    const float* c0 = columns_.data() + L.offset + c.x0 * (L.mask_v + 1);
    const float* c1 = columns_.data() + L.offset + c.x1 * (L.mask_v + 1);
    const float top = u_half(c0, c1, c.ax, y0);
    const float bot = u_half(c0, c1, c.ax, y1);
    return top + ay * (bot - top);
  }
  /// Texel rows at level lv (along v).
  [[nodiscard]] static std::int64_t rows_at(int lv) { return kSize >> lv; }
  /// Bilinear albedo at (u, v) mm from rip-map level (lu, lv); the tile wraps. The same value
  /// as sample_v at u's column, read from the row-major levels.
  [[nodiscard]] float sample(double u_mm, double v_mm, int lu, int lv) const {
    const UColumn c = u_column(u_mm, lu);
    const Level& L = levels_[static_cast<std::size_t>(lu * (kLog2Size + 1) + lv)];
    const double y = v_mm * inv_v_ * L.scale_v - 0.5;
    const double fy = fast_floor(y);
    const auto iy = static_cast<std::int64_t>(fy);
    const float ay = static_cast<float>(y - fy);
    const std::int64_t y0 = iy & L.mask_v, y1 = (iy + 1) & L.mask_v;
    const float* base = storage_.data() + L.offset;
    const float* r0 = base + y0 * L.width;
    const float* r1 = base + y1 * L.width;
    const float top = r0[c.x0] + c.ax * (r0[c.x1] - r0[c.x0]);
    const float bot = r1[c.x0] + c.ax * (r1[c.x1] - r1[c.x0]);
    return top + ay * (bot - top);
  }

  /// Level-0 texel (i, j), for tests.
  [[nodiscard]] float texel(int i, int j) const {
    return storage_[static_cast<std::size_t>((j & (kSize - 1)) * kSize + (i & (kSize - 1)))];
  }

 private:
  Texture() = default;
  // Row y's u half between the column-major texel columns c0 and c1.
  static float u_half(const float* c0, const float* c1, float ax, std::int64_t y) {
    return c0[y] + ax * (c1[y] - c0[y]);
  }
  struct Level {
    std::size_t offset = 0;  // into storage_
    std::int64_t width = 0;
    std::int64_t mask_u = 0, mask_v = 0;
    double scale_u = 1, scale_v = 1;  // 2^-lu, 2^-lv
  };
  // floor(log2(x·√2)) clamped to [0, kLog2Size]: the nearest power-of-two level.
  static int level_for(double texels) {
    const double x = texels * 1.41421356;
    if (!(x >= 1.0)) return 0;
    // The binary exponent of a normal double is floor(log2 x): no library call in the hot loop.
    const int e = static_cast<int>((std::bit_cast<std::uint64_t>(x) >> 52) & 0x7ff) - 1023;
    return std::min(e, kLog2Size);
  }

  double texel_u_mm_ = 1.0, texel_v_mm_ = 1.0;
  double inv_u_ = 1.0, inv_v_ = 1.0;
  double mean_ = 0.0;
  std::vector<float> storage_;  // every level row-major, at its offset
  std::vector<float> columns_;  // the same levels column-major, at the same offsets
  std::vector<Level> levels_;
};

}  // namespace stereomap::sim
