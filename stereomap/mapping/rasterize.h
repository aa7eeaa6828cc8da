#pragma once
// Bresenham line traversal over cells (thesis §3.6.8, fig. A.3), kept apart from what is done at
// each cell: the caller passes a functor, as Nav2's costmap raytraceLine does, so one traversal
// serves segments (hits), rays (misses) and drawing, and the per-cell action is inlined.

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <cstdlib>

#include "stereomap/mapping/grid.h"

namespace stereomap::mapping {

/// Whether the last cell of a line is visited: segments include it, rays to a hit stop before it.
enum class LineEnd { kInclude, kExclude };

namespace detail {
inline std::int64_t floor_div(std::int64_t n, std::int64_t d) {  // d > 0
  return n >= 0 ? n / d : -((-n + d - 1) / d);
}
inline std::int64_t ceil_div(std::int64_t n, std::int64_t d) {  // d > 0
  return n >= 0 ? (n + d - 1) / d : -((-n) / d);
}
}  // namespace detail

/// Visits the cells of the Bresenham line from `a` to `b` that lie inside `clip`, in order from
/// `a`, calling visit(CellIndex) once per cell. A zero-length line is the single cell `a` (none
/// with LineEnd::kExclude). Indexes must lie within ±kMaxCellIndex (GridGeometry::cell_of
/// guarantees it). The cost is the number of cells inside `clip`, not the length of the line.
///
/// The line in closed form: along the driving axis (the larger |Δ|, x on ties) step k moves the
/// driving coordinate by k and the passive one by m(k) = floor((2k·|Δp| + |Δd|) / (2|Δd|)), that
/// is k·|Δp|/|Δd| rounded to the nearest cell, halves away from `a`. The loop keeps the remainder
/// e = 2k·|Δp| + |Δd| − 2|Δd|·m(k) in [0, 2|Δd|), so each step is two additions and a compare;
/// clipping only has to solve for the first and last k inside the box.
template <typename Visit>
void trace_line(CellIndex a, CellIndex b, const CellBox& clip, LineEnd end, Visit&& visit) {
  using I = std::int64_t;
  assert(std::abs(a.x) <= kMaxCellIndex && std::abs(a.y) <= kMaxCellIndex);
  assert(std::abs(b.x) <= kMaxCellIndex && std::abs(b.y) <= kMaxCellIndex);
  if (clip.empty()) return;
  const I dx = std::abs(static_cast<I>(b.x) - a.x);
  const I dy = std::abs(static_cast<I>(b.y) - a.y);
  if (dx == 0 && dy == 0) {
    if (end == LineEnd::kInclude && clip.contains(a)) visit(a);
    return;
  }
  const bool x_drives = dx >= dy;
  const I dd = x_drives ? dx : dy;  // driving length, > 0
  const I dp = x_drives ? dy : dx;  // passive length, <= dd
  const I sd = (x_drives ? b.x - a.x : b.y - a.y) >= 0 ? 1 : -1;
  const I sp = (x_drives ? b.y - a.y : b.x - a.x) >= 0 ? 1 : -1;
  const I d0 = x_drives ? a.x : a.y;
  const I p0 = x_drives ? a.y : a.x;
  const I dlo = x_drives ? clip.min_x : clip.min_y, dhi = x_drives ? clip.max_x : clip.max_y;
  const I plo = x_drives ? clip.min_y : clip.min_x, phi = x_drives ? clip.max_y : clip.max_x;

  I kmin = 0;
  I kmax = end == LineEnd::kInclude ? dd : dd - 1;
  // Driving axis: d0 + sd·k in [dlo, dhi].
  if (sd > 0) {
    kmin = std::max(kmin, dlo - d0);
    kmax = std::min(kmax, dhi - d0);
  } else {
    kmin = std::max(kmin, d0 - dhi);
    kmax = std::min(kmax, d0 - dlo);
  }
  // Passive axis: p0 + sp·m(k) in [plo, phi], i.e. m(k) in [mlo, mhi]; m is non-decreasing.
  const I mlo = sp > 0 ? plo - p0 : p0 - phi;
  const I mhi = sp > 0 ? phi - p0 : p0 - plo;
  if (mlo > mhi) return;
  if (dp == 0) {
    if (mlo > 0 || mhi < 0) return;
  } else {
    // m(k) >= mlo  <=>  2k·dp + dd >= 2dd·mlo;  m(k) <= mhi  <=>  2k·dp + dd <= 2dd·(mhi+1) - 1.
    kmin = std::max(kmin, detail::ceil_div(2 * dd * mlo - dd, 2 * dp));
    kmax = std::min(kmax, detail::floor_div(2 * dd * (mhi + 1) - dd - 1, 2 * dp));
  }
  if (kmin > kmax) return;

  const I num = 2 * kmin * dp + dd;
  const I m = detail::floor_div(num, 2 * dd);
  I e = num - 2 * dd * m;
  I d = d0 + sd * kmin;
  I p = p0 + sp * m;
  for (I k = kmin; k <= kmax; ++k) {
    if (x_drives) {
      visit(CellIndex{static_cast<int>(d), static_cast<int>(p)});
    } else {
      visit(CellIndex{static_cast<int>(p), static_cast<int>(d)});
    }
    d += sd;
    e += 2 * dp;
    if (e >= 2 * dd) {
      e -= 2 * dd;
      p += sp;
    }
  }
}

/// The same line without clipping.
template <typename Visit>
void trace_line(CellIndex a, CellIndex b, LineEnd end, Visit&& visit) {
  trace_line(a, b, CellBox::everything(), end, static_cast<Visit&&>(visit));
}

}  // namespace stereomap::mapping
