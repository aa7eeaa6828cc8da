#include "stereomap/sim/ground_truth.h"

#include <algorithm>
#include <cmath>

#include "stereomap/sim/grid_walk.h"

namespace stereomap::sim {

namespace {
constexpr std::uint8_t kUnknown = 0, kFree = 1, kOccupied = 2;
// Walls are rasterised as if this much thicker, so that a wall lying exactly on a cell boundary
// marks both neighbours and a hit point rounded across the boundary still lands in the map.
constexpr double kDilateMm = 0.5;
}  // namespace

GroundTruth GroundTruth::create(const World& world, const Scene& scene) {
  GroundTruth g;
  g.res_ = scene.ground_truth.resolution_mm;
  g.range_mm_ = scene.ground_truth.visible_range_mm;
  const double margin = 1000.0;
  g.oi_ = static_cast<int>(std::floor((world.bounds_min.x - margin) / g.res_));
  g.oj_ = static_cast<int>(std::floor((world.bounds_min.y - margin) / g.res_));
  g.w_ = static_cast<int>(std::floor((world.bounds_max.x + margin) / g.res_)) - g.oi_ + 1;
  g.h_ = static_cast<int>(std::floor((world.bounds_max.y + margin) / g.res_)) - g.oj_ + 1;
  g.full_ = Image<std::uint8_t>(g.w_, g.h_, kUnknown);
  g.visible_ = Image<std::uint8_t>(g.w_, g.h_, kUnknown);
  const Point2 origin{g.oi_ * g.res_, g.oj_ * g.res_};
  auto mark = [&](int i, int j) {
    if (i >= 0 && j >= 0 && i < g.w_ && j < g.h_) g.full_(i, j) = kOccupied;
    return true;
  };
  // Thickened across the segment only, so a wall ending at a doorway does not creep into it.
  auto mark_segment = [&](Point2 a, Point2 b) {
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const Point2 n{-(b.y - a.y) / len * kDilateMm, (b.x - a.x) / len * kDilateMm};
    walk_cells(a, b, origin, g.res_, mark);
    walk_cells(a + n, b + n, origin, g.res_, mark);
    walk_cells(a - n, b - n, origin, g.res_, mark);
  };
  for (const Prism& p : world.prisms) {
    if (!p.in_map) continue;
    const Point2* v = world.vertices.data() + p.first_vertex;
    if (p.shape == Prism::Shape::kSegment) {
      mark_segment(v[0], v[1]);
      continue;
    }
    // A convex footprint: its boundary's cells, plus every cell whose centre is inside.
    double lx = 1e300, ly = 1e300, hx = -1e300, hy = -1e300;
    for (int k = 0; k < p.vertex_count; ++k) {
      mark_segment(v[k], v[(k + 1) % p.vertex_count]);
      lx = std::min(lx, v[k].x);
      ly = std::min(ly, v[k].y);
      hx = std::max(hx, v[k].x);
      hy = std::max(hy, v[k].y);
    }
    const int i0 = static_cast<int>(std::floor((lx - origin.x) / g.res_));
    const int i1 = static_cast<int>(std::floor((hx - origin.x) / g.res_));
    const int j0 = static_cast<int>(std::floor((ly - origin.y) / g.res_));
    const int j1 = static_cast<int>(std::floor((hy - origin.y) / g.res_));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Point2 c{origin.x + (i + 0.5) * g.res_, origin.y + (j + 0.5) * g.res_};
        bool inside = true;
        for (int k = 0; k < p.vertex_count && inside; ++k) {
          const Point2 a = v[k], b = v[(k + 1) % p.vertex_count];
          inside = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x) >= 0;
        }
        if (inside) mark(i, j);
      }
    }
  }
  // Free space: flood fill from the path's waypoints through cells no wall or box touches, kept
  // within the extent of the walls (a doorway to nowhere must not make the outside free).
  std::vector<std::pair<int, int>> stack;
  for (Point2 p : scene.path.waypoints_mm) {
    const int i = static_cast<int>(std::floor((p.x - origin.x) / g.res_));
    const int j = static_cast<int>(std::floor((p.y - origin.y) / g.res_));
    if (i >= 0 && j >= 0 && i < g.w_ && j < g.h_ && g.full_(i, j) == kUnknown) {
      g.full_(i, j) = kFree;
      stack.emplace_back(i, j);
    }
  }
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    const int ni[4] = {i + 1, i - 1, i, i};
    const int nj[4] = {j, j, j + 1, j - 1};
    for (int k = 0; k < 4; ++k) {
      if (ni[k] < 0 || nj[k] < 0 || ni[k] >= g.w_ || nj[k] >= g.h_) continue;
      if (g.full_(ni[k], nj[k]) != kUnknown) continue;
      const double cx = origin.x + (ni[k] + 0.5) * g.res_, cy = origin.y + (nj[k] + 0.5) * g.res_;
      if (cx < world.bounds_min.x || cx > world.bounds_max.x || cy < world.bounds_min.y ||
          cy > world.bounds_max.y) {
        continue;
      }
      g.full_(ni[k], nj[k]) = kFree;
      stack.emplace_back(ni[k], nj[k]);
    }
  }
  return g;
}

void GroundTruth::add_view(const StereoRender& frame) {
  const double cx = frame.left_camera.x_mm, cy = frame.left_camera.y_mm;
  const double r2 = range_mm_ * range_mm_;
  const double ox = oi_ * res_, oy = oj_ * res_;
  for (const PixelHit& h : frame.left_hits) {
    const bool solid = h.kind == HitKind::kSide || h.kind == HitKind::kTop ||
                       h.kind == HitKind::kBottom;
    if (!(solid && h.in_map) && h.kind != HitKind::kFloor) continue;
    const double dx = h.x_mm - cx, dy = h.y_mm - cy;
    if (dx * dx + dy * dy > r2) continue;
    const int i = static_cast<int>(std::floor((h.x_mm - ox) / res_));
    const int j = static_cast<int>(std::floor((h.y_mm - oy) / res_));
    if (i < 0 || j < 0 || i >= w_ || j >= h_) continue;
    if (solid) {
      if (full_(i, j) != kOccupied) ++outside_;
      visible_(i, j) = kOccupied;
    } else if (visible_(i, j) == kUnknown && full_(i, j) == kFree) {
      visible_(i, j) = kFree;
    }
  }
}

VisibilityStats GroundTruth::stats() const {
  VisibilityStats s;
  for (int j = 0; j < h_; ++j)
    for (int i = 0; i < w_; ++i) {
      s.cells_seen_occupied += visible_(i, j) == kOccupied;
      s.cells_seen_free += visible_(i, j) == kFree;
    }
  s.seen_outside_map = outside_;
  return s;
}

io::RosMap GroundTruth::to_ros(const Image<std::uint8_t>& cells) const {
  io::RosMap m;
  m.cells = Image<std::uint8_t>(w_, h_, io::kPgmUnknown);
  for (int j = 0; j < h_; ++j)
    for (int i = 0; i < w_; ++i) {
      const std::uint8_t c = cells(i, j);
      m.cells(i, j) = c == kOccupied ? io::kPgmOccupied : (c == kFree ? io::kPgmFree : io::kPgmUnknown);
    }
  m.resolution_m = res_ / 1000.0;
  m.origin_x_m = oi_ * res_ / 1000.0;
  m.origin_y_m = oj_ * res_ / 1000.0;
  return m;
}

io::RosMap GroundTruth::full_map() const { return to_ros(full_); }
io::RosMap GroundTruth::visible_map() const { return to_ros(visible_); }

}  // namespace stereomap::sim
