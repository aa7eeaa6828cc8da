#pragma once
// A scene compiled for ray casting. Every solid is a vertical prism: a 2D footprint (a wall
// segment of zero thickness, or a convex box) extruded between two heights. A ray is written as
// P(t) = C + t·(d.x, d.y, dz) with an unnormalised direction whose camera-z component is 1, so t
// is the depth Z of the hit in the camera that cast it. Its 2D shadow o + t·d crosses a prism's
// footprint over [t_in, t_out]; it is inside the prism where that overlaps the t-range in which
// z(t) lies between the prism's bottom and top. The first hit is the smallest such entry.
//
// Light is baked once per scene into irradiance grids (lux) on every surface: Lambertian
// emitters from the ceiling fixtures with inverse-square falloff and hard shadows, plus a uniform
// ambient term for interreflection.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/sim/scene.h"
#include "stereomap/sim/texture.h"

namespace stereomap::sim {

/// What a ray hit. kSide is a vertical face, kTop / kBottom a box's horizontal faces.
enum class HitKind : std::uint8_t { kNone, kFloor, kCeiling, kSide, kTop, kBottom };

/// A 2D ray o + t·d, t >= 0, d not normalised.
struct Ray2 {
  Point2 o;
  Point2 d;
};

/// A vertical prism (see the file comment).
struct Prism {
  enum class Shape : std::uint8_t { kSegment, kConvex };
  Shape shape = Shape::kSegment;
  bool in_map = true;     ///< false for a doorway's lintel: not an obstacle on the floor plan
  int first_vertex = 0;   ///< into World::vertices (a segment has 2, a box its footprint)
  int vertex_count = 0;
  double z_bottom = 0.0;
  double z_top = 0.0;
  int first_surface = 0;  ///< segment: +0 the side right of a→b, +1 the other; box: +k edge k,
                          ///< +n top, +n+1 bottom
  int wall = -1;          ///< owning wall, or -1
  int box = -1;           ///< owning box, or -1
};

/// Where a 2D ray crosses a footprint.
struct FootprintCrossing {
  double t_in = 0.0;
  double t_out = 0.0;
  int edge = 0;  ///< segment: 0 or 1 (the side hit); convex: the edge entered
  bool hit = false;
};

/// An irradiance grid over a surface's (u, v) coordinates, bilinear, clamped at the borders.
struct LightMap {
  double u0 = 0.0, v0 = 0.0;
  double inv_su = 0.01, inv_sv = 0.01;  ///< 1 / node spacing along u and v
  int nu = 1, nv = 1;
  std::vector<float> lux{0.0f};

  /// The u half of a bilinear lookup, reusable down a column of constant u.
  struct UColumn {
    int ix = 0, ix1 = 0;
    float ax = 0.0f;
  };
  [[nodiscard]] UColumn u_column(double u) const {
    double x = (u - u0) * inv_su;
    x = x < 0.0 ? 0.0 : (x > nu - 1 ? nu - 1 : x);
    UColumn c;
    c.ix = std::min(static_cast<int>(x), std::max(nu - 2, 0));
    c.ix1 = std::min(c.ix + 1, nu - 1);
    c.ax = static_cast<float>(x - c.ix);
    return c;
  }
  /// The v half's last row pair, kept down a column: sample_v(c, v, cache) gives the same
  /// value as sample_v(c, v) and skips the row lookups while v stays between the same rows.
  struct VCache {
    int iy = -1;
    float top = 0.0f, bot = 0.0f;
  };
  /// The u half of the bilinear lookup on grid row iy: what sample_v interpolates along v.
  [[nodiscard]] float u_half(const UColumn& c, int iy) const {
    const float* r = lux.data() + static_cast<std::ptrdiff_t>(iy) * nu;
    return r[c.ix] + c.ax * (r[c.ix1] - r[c.ix]);
  }
  [[nodiscard]] float sample_v(const UColumn& c, double v, VCache& cache) const {
    double y = (v - v0) * inv_sv;
    y = y < 0.0 ? 0.0 : (y > nv - 1 ? nv - 1 : y);
    const int iy = std::min(static_cast<int>(y), std::max(nv - 2, 0));
    if (iy != cache.iy) {
      cache.top = u_half(c, iy);
      cache.bot = u_half(c, std::min(iy + 1, nv - 1));
      cache.iy = iy;
    }
    const auto ay = static_cast<float>(y - iy);
    return cache.top + ay * (cache.bot - cache.top);
  }
  [[nodiscard]] float sample_v(const UColumn& c, double v) const {
    VCache fresh;
    return sample_v(c, v, fresh);
  }
  /// Bilinear irradiance at (u, v), clamped to the grid.
  [[nodiscard]] float sample(double u, double v) const { return sample_v(u_column(u), v); }
};

/// One face that light and texture are looked up on. Vertical faces use u = distance along the
/// face from `origin` (plus `u_origin`, so textures run on across a polyline's corners) and
/// v = height; horizontal faces use world x and y.
struct Surface {
  int material = 0;      ///< index into World::textures
  Point2 origin;         ///< where u = u_origin (vertical faces)
  Point2 tangent;        ///< unit, direction of increasing u
  Point2 normal;         ///< unit, pointing out of this side
  double u_origin = 0.0;
  int wall = -1;         ///< for baseboard/decal lookups
  LightMap light;
};

/// A rectangle of another material on a wall, in (u, z).
struct WallPatch {
  double u0, u1, z0, z1;
  int material;
};

struct FloorPatch {
  Point2 min, max;
  int material;
};

/// A fixture's glowing panel on the ceiling.
struct Emitter {
  Point2 min, max;
  float luminance_nit;
};

/// The compiled scene.
class World {
 public:
  /// Compiles a validated scene: prisms, textures, baked light.
  static Expected<std::shared_ptr<const World>> build(const Scene& scene);

  /// The 2D crossing of prism `p` by ray `r`. Inline: this is the inner loop of rendering.
  [[nodiscard]] FootprintCrossing cross(const Prism& p, const Ray2& r) const;

  /// The t at which a ray with vertical slope `dz` (and 1/dz `inv_dz`, ±inf when dz = 0) from
  /// height `h` enters prism `p` given its footprint crossing; `kind` says which face. Returns
  /// false when it misses. Shared by every render path so that they agree bit for bit.
  static bool enter(const Prism& p, const FootprintCrossing& c, double h, double dz,
                    double inv_dz, double& t, HitKind& kind) {
    double lo = c.t_in, hi = c.t_out;
    if (dz > 0) {
      lo = std::max(lo, (p.z_bottom - h) * inv_dz);
      hi = std::min(hi, (p.z_top - h) * inv_dz);
    } else if (dz < 0) {
      lo = std::max(lo, (p.z_top - h) * inv_dz);
      hi = std::min(hi, (p.z_bottom - h) * inv_dz);
    } else if (h < p.z_bottom || h > p.z_top) {
      return false;
    }
    if (lo < 0.0) lo = 0.0;  // the camera is inside the footprint (under a table top)
    if (!(lo <= hi)) return false;
    t = lo;
    kind = lo == c.t_in ? HitKind::kSide : (dz < 0 ? HitKind::kTop : HitKind::kBottom);
    return true;
  }

  /// The surface a hit on prism `p` lands on.
  [[nodiscard]] int surface_of(const Prism& p, HitKind kind, int edge) const {
    if (kind == HitKind::kSide) return p.first_surface + edge;
    if (kind == HitKind::kTop) return p.first_surface + p.vertex_count;
    return p.first_surface + p.vertex_count + 1;
  }

  /// Whether the 3D segment from `a` (height za) to `b` (height zb) is blocked by any prism.
  /// Used while baking light; not safe to call from several threads at once (scratch stamps).
  [[nodiscard]] bool occluded(Point2 a, double za, Point2 b, double zb) const;

  /// Material of the floor at (x, y) (regions, later ones win).
  [[nodiscard]] bool has_floor_patches() const { return !floor_patches_.empty(); }
  [[nodiscard]] int floor_material(double x, double y) const {
    int m = floor_material_;
    for (const FloorPatch& f : floor_patches_) {
      if (x >= f.min.x && x < f.max.x && y >= f.min.y && y < f.max.y) m = f.material;
    }
    return m;
  }
  /// Material of wall `w` at (u, z) (baseboard, then decals, later ones win).
  [[nodiscard]] const std::vector<WallPatch>& wall_patches(int w) const {
    return wall_patches_[static_cast<std::size_t>(w)];
  }
  [[nodiscard]] int wall_material(int w, int base, double u, double z) const {
    int m = base;
    for (const WallPatch& p : wall_patches_[static_cast<std::size_t>(w)]) {
      if (u >= p.u0 && u < p.u1 && z >= p.z0 && z < p.z1) m = p.material;
    }
    return m;
  }
  /// Luminance of a ceiling fixture at (x, y), or 0.
  [[nodiscard]] float emitted(double x, double y) const;
  std::vector<Point2> vertices;
  std::vector<double> edge_u;  ///< per vertex: u at that vertex (perimeter or polyline distance)
  std::vector<Prism> prisms;
  std::vector<Surface> surfaces;
  std::vector<Texture> textures;
  Surface floor;     ///< u = x, v = y
  Surface ceiling;   ///< u = x, v = y; ambient light only
  bool has_ceiling = false;
  double ceiling_height_mm = 0.0;
  Point2 bounds_min, bounds_max;  ///< of walls, boxes and the path
  double light_step_mm = 100.0;

 private:
  World() = default;
  void bake_light(const Scene& scene);
  void build_occlusion_grid();
  void build_emitter_grid(const Scene& scene);
  [[nodiscard]] LightMap bake_face(const Scene& scene, Point2 origin, Point2 tangent,
                                   Point2 normal, double length, double z0, double z1) const;
  [[nodiscard]] LightMap bake_horizontal(const Scene& scene, Point2 lo, Point2 hi, double z,
                                         double normal_z) const;
  [[nodiscard]] float irradiance(const Scene& scene, Point2 p, double z, Point2 n2,
                                 double nz) const;

  int floor_material_ = 0;
  std::vector<FloorPatch> floor_patches_;
  std::vector<std::vector<WallPatch>> wall_patches_;
  // Uniform grid of prism indices for shadow rays.
  double occ_cell_mm_ = 1000.0;
  Point2 occ_origin_;
  int occ_w_ = 0, occ_h_ = 0;
  std::vector<std::vector<int>> occ_cells_;
  mutable std::vector<std::uint32_t> occ_stamp_;
  mutable std::uint32_t occ_epoch_ = 0;
  // Uniform grid of emitters on the ceiling.
  std::vector<Emitter> emitters_;
  double em_cell_mm_ = 500.0;
  Point2 em_origin_;
  int em_w_ = 0, em_h_ = 0;
  std::vector<std::vector<int>> em_cells_;
};

inline FootprintCrossing World::cross(const Prism& p, const Ray2& r) const {
  FootprintCrossing c;
  const Point2* v = vertices.data() + p.first_vertex;
  if (p.shape == Prism::Shape::kSegment) {
    // o + t·d = a + s·(b − a): Cramer's rule; s is allowed a hair outside [0, 1] so that a ray
    // through the joint of two segments cannot slip between them.
    const Point2 e = v[1] - v[0];
    const double den = r.d.x * e.y - r.d.y * e.x;
    if (den == 0.0) return c;
    const Point2 ao = v[0] - r.o;
    const double inv = 1.0 / den;
    const double t = (ao.x * e.y - ao.y * e.x) * inv;
    const double s = (ao.x * r.d.y - ao.y * r.d.x) * inv;
    if (t < 0.0 || s < -1e-9 || s > 1.0 + 1e-9) return c;
    c.t_in = c.t_out = t;
    // The side whose normal (e.y, −e.x) faces the ray's origin is side 0.
    c.edge = den < 0.0 ? 0 : 1;
    c.hit = true;
    return c;
  }
  // Cyrus–Beck clipping against the convex counter-clockwise footprint's edges.
  double t_in = -1e300, t_out = 1e300;
  int edge = 0;
  const int n = p.vertex_count;
  for (int k = 0; k < n; ++k) {
    const Point2 a = v[k], b = v[k + 1 == n ? 0 : k + 1];
    const Point2 nrm{b.y - a.y, a.x - b.x};  // outward for a counter-clockwise polygon
    const double num = nrm.x * (a.x - r.o.x) + nrm.y * (a.y - r.o.y);
    const double den = nrm.x * r.d.x + nrm.y * r.d.y;
    if (den == 0.0) {
      if (num < 0.0) return c;  // parallel and outside this edge
      continue;
    }
    const double t = num / den;
    if (den < 0.0) {
      if (t > t_in) {
        t_in = t;
        edge = k;
      }
    } else if (t < t_out) {
      t_out = t;
    }
  }
  if (t_in > t_out || t_out < 0.0) return c;
  c.t_in = t_in;
  c.t_out = t_out;
  c.edge = edge;
  c.hit = true;
  return c;
}

}  // namespace stereomap::sim
