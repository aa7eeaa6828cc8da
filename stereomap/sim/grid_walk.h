#pragma once
// Walking the cells of a uniform grid that a 2D segment passes through (Amanatides & Woo's
// traversal): used for shadow rays through the occlusion grid and for rasterising walls into the
// ground-truth map.

#include <cmath>
#include <cstdint>

#include "stereomap/core/geometry.h"

namespace stereomap::sim {

/// Calls `visit(i, j)` for each cell (i, j) of side `cell` (cell (i, j) covers
/// [i·cell, (i+1)·cell) × [j·cell, (j+1)·cell) in coordinates relative to `origin`) that the
/// segment a→b passes through, in order from a; stops early when `visit` returns false.
template <typename Visit>
void walk_cells(Point2 a, Point2 b, Point2 origin, double cell, Visit&& visit) {
  const double ax = (a.x - origin.x) / cell, ay = (a.y - origin.y) / cell;
  const double bx = (b.x - origin.x) / cell, by = (b.y - origin.y) / cell;
  auto i = static_cast<std::int64_t>(std::floor(ax));
  auto j = static_cast<std::int64_t>(std::floor(ay));
  const auto ie = static_cast<std::int64_t>(std::floor(bx));
  const auto je = static_cast<std::int64_t>(std::floor(by));
  const double dx = bx - ax, dy = by - ay;
  const int sx = dx > 0 ? 1 : (dx < 0 ? -1 : 0);
  const int sy = dy > 0 ? 1 : (dy < 0 ? -1 : 0);
  // Parameter along the segment (0..1) at which the next x / y cell boundary is crossed.
  double tx = sx != 0 ? ((sx > 0 ? std::floor(ax) + 1 : std::floor(ax)) - ax) / dx : INFINITY;
  double ty = sy != 0 ? ((sy > 0 ? std::floor(ay) + 1 : std::floor(ay)) - ay) / dy : INFINITY;
  const double dtx = sx != 0 ? std::abs(1.0 / dx) : INFINITY;
  const double dty = sy != 0 ? std::abs(1.0 / dy) : INFINITY;
  // The number of steps is known exactly, which keeps the walk finite under rounding.
  std::int64_t steps = std::abs(ie - i) + std::abs(je - j);
  if (!visit(static_cast<int>(i), static_cast<int>(j))) return;
  while (steps-- > 0) {
    // Rounding may disagree with the exact step count; never walk past the last row or column.
    if ((tx < ty && i != ie) || j == je) {
      i += sx;
      tx += dtx;
    } else {
      j += sy;
      ty += dty;
    }
    if (!visit(static_cast<int>(i), static_cast<int>(j))) return;
  }
}

}  // namespace stereomap::sim
