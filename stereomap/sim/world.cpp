#include "stereomap/sim/world.h"

#include <cmath>
#include <limits>

#include "stereomap/sim/grid_walk.h"

namespace stereomap::sim {

namespace {

Point2 unit(Point2 v) {
  const double n = std::hypot(v.x, v.y);
  return {v.x / n, v.y / n};
}

// Faces are lit at points this far in front of them, so a face never shadows itself.
constexpr double kLightOffsetMm = 1.0;
// Fixtures whose unshadowed contribution is below this are skipped (lux).
constexpr double kNegligibleLux = 0.02;

}  // namespace

Expected<std::shared_ptr<const World>> World::build(const Scene& scene) {
  STEREOMAP_RETURN_IF_ERROR(validate(scene));
  std::shared_ptr<World> w(new World());
  for (const Material& m : scene.materials) w->textures.push_back(Texture::bake(m));

  // Bounds of everything solid and of the path.
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  auto grow = [&](Point2 p) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  };
  for (const Wall& wall : scene.walls)
    for (Point2 p : wall.points) grow(p);
  for (const Box& b : scene.boxes)
    for (Point2 p : b.footprint) grow(p);
  for (Point2 p : scene.path.waypoints_mm) grow(p);
  w->bounds_min = {x0, y0};
  w->bounds_max = {x1, y1};

  // Walls: one segment prism per solid piece of each polyline segment, and one per lintel.
  w->wall_patches_.resize(scene.walls.size());
  for (std::size_t wi = 0; wi < scene.walls.size(); ++wi) {
    const Wall& wall = scene.walls[wi];
    const int base = scene.material_index(wall.material);
    auto& patches = w->wall_patches_[wi];
    if (wall.baseboard_height_mm > 0) {
      patches.push_back({-1e300, 1e300, -1e300, wall.baseboard_height_mm,
                         scene.material_index(wall.baseboard_material)});
    }
    for (const Decal& d : wall.decals) {
      patches.push_back({d.from_mm, d.to_mm, d.bottom_mm, d.top_mm,
                         scene.material_index(d.material)});
    }
    double along = 0;
    for (std::size_t k = 1; k < wall.points.size(); ++k) {
      const Point2 a = wall.points[k - 1], b = wall.points[k];
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      const Point2 t = unit(b - a);
      // Cut [along, along + len] at the doorways that overlap it.
      struct Piece { double lo, hi, z0; bool in_map; };
      std::vector<Piece> pieces{{along, along + len, 0.0, true}};
      for (const Doorway& d : wall.doorways) {
        std::vector<Piece> next;
        for (const Piece& pc : pieces) {
          if (!pc.in_map || d.to_mm <= pc.lo || d.from_mm >= pc.hi) {
            next.push_back(pc);
            continue;
          }
          const double lo = std::max(pc.lo, d.from_mm), hi = std::min(pc.hi, d.to_mm);
          if (lo > pc.lo) next.push_back({pc.lo, lo, 0.0, true});
          if (d.height_mm > 0 && d.height_mm < wall.height_mm) {
            next.push_back({lo, hi, d.height_mm, false});
          }
          if (hi < pc.hi) next.push_back({hi, pc.hi, 0.0, true});
        }
        pieces = std::move(next);
      }
      for (const Piece& pc : pieces) {
        if (pc.hi - pc.lo < 1e-6) continue;
        Prism pr;
        pr.shape = Prism::Shape::kSegment;
        pr.in_map = pc.in_map;
        pr.first_vertex = static_cast<int>(w->vertices.size());
        pr.vertex_count = 2;
        pr.z_bottom = pc.z0;
        pr.z_top = wall.height_mm;
        pr.wall = static_cast<int>(wi);
        const Point2 pa = a + (pc.lo - along) * t, pb = a + (pc.hi - along) * t;
        w->vertices.push_back(pa);
        w->vertices.push_back(pb);
        w->edge_u.push_back(pc.lo);
        w->edge_u.push_back(pc.hi);
        pr.first_surface = static_cast<int>(w->surfaces.size());
        for (int side = 0; side < 2; ++side) {
          Surface s;
          s.material = base;
          s.origin = pa;
          s.tangent = t;
          s.normal = side == 0 ? Point2{t.y, -t.x} : Point2{-t.y, t.x};
          s.u_origin = pc.lo;
          s.wall = static_cast<int>(wi);
          w->surfaces.push_back(s);
        }
        w->prisms.push_back(pr);
      }
      along += len;
    }
  }

  // Boxes: a convex prism each, with one surface per edge, then top and bottom.
  for (std::size_t bi = 0; bi < scene.boxes.size(); ++bi) {
    const Box& b = scene.boxes[bi];
    const int side_mat = scene.material_index(b.material);
    const int top_mat = b.top_material.empty() ? side_mat : scene.material_index(b.top_material);
    Prism pr;
    pr.shape = Prism::Shape::kConvex;
    pr.first_vertex = static_cast<int>(w->vertices.size());
    pr.vertex_count = static_cast<int>(b.footprint.size());
    pr.z_bottom = b.bottom_mm;
    pr.z_top = b.top_mm;
    pr.box = static_cast<int>(bi);
    pr.first_surface = static_cast<int>(w->surfaces.size());
    double perimeter = 0;
    const std::size_t n = b.footprint.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Point2 a = b.footprint[k], c = b.footprint[(k + 1) % n];
      w->vertices.push_back(a);
      w->edge_u.push_back(perimeter);
      const Point2 t = unit(c - a);
      Surface s;
      s.material = side_mat;
      s.origin = a;
      s.tangent = t;
      s.normal = {t.y, -t.x};
      s.u_origin = perimeter;
      w->surfaces.push_back(s);
      perimeter += std::hypot(c.x - a.x, c.y - a.y);
    }
    Surface top;
    top.material = top_mat;
    w->surfaces.push_back(top);
    w->surfaces.push_back(top);  // the underside, same material
    w->prisms.push_back(pr);
  }

  w->floor_material_ = scene.material_index(scene.floor.material);
  for (const FloorRegion& r : scene.floor.regions) {
    w->floor_patches_.push_back({r.min_mm, r.max_mm, scene.material_index(r.material)});
  }
  w->floor.material = w->floor_material_;
  w->has_ceiling = scene.ceiling.present;
  if (w->has_ceiling) {
    w->ceiling_height_mm = scene.ceiling.height_mm;
    w->ceiling.material = scene.material_index(scene.ceiling.material);
  }
  w->build_occlusion_grid();
  w->build_emitter_grid(scene);
  w->bake_light(scene);
  return std::shared_ptr<const World>(std::move(w));
}

void World::build_occlusion_grid() {
  const double margin = 10.0;
  occ_origin_ = {bounds_min.x - margin, bounds_min.y - margin};
  const double wx = bounds_max.x - bounds_min.x + 2 * margin;
  const double wy = bounds_max.y - bounds_min.y + 2 * margin;
  occ_w_ = std::max(1, static_cast<int>(std::ceil(wx / occ_cell_mm_)));
  occ_h_ = std::max(1, static_cast<int>(std::ceil(wy / occ_cell_mm_)));
  occ_cells_.assign(static_cast<std::size_t>(occ_w_) * static_cast<std::size_t>(occ_h_), {});
  for (std::size_t pi = 0; pi < prisms.size(); ++pi) {
    const Prism& p = prisms[pi];
    double lx = 1e300, ly = 1e300, hx = -1e300, hy = -1e300;
    for (int k = 0; k < p.vertex_count; ++k) {
      const Point2 v = vertices[static_cast<std::size_t>(p.first_vertex + k)];
      lx = std::min(lx, v.x);
      ly = std::min(ly, v.y);
      hx = std::max(hx, v.x);
      hy = std::max(hy, v.y);
    }
    const int i0 = std::clamp(static_cast<int>(std::floor((lx - occ_origin_.x) / occ_cell_mm_)) - 1, 0, occ_w_ - 1);
    const int i1 = std::clamp(static_cast<int>(std::floor((hx - occ_origin_.x) / occ_cell_mm_)) + 1, 0, occ_w_ - 1);
    const int j0 = std::clamp(static_cast<int>(std::floor((ly - occ_origin_.y) / occ_cell_mm_)) - 1, 0, occ_h_ - 1);
    const int j1 = std::clamp(static_cast<int>(std::floor((hy - occ_origin_.y) / occ_cell_mm_)) + 1, 0, occ_h_ - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        occ_cells_[static_cast<std::size_t>(j * occ_w_ + i)].push_back(static_cast<int>(pi));
  }
  occ_stamp_.assign(prisms.size(), 0);
}

bool World::occluded(Point2 a, double za, Point2 b, double zb) const {
  ++occ_epoch_;
  const Ray2 ray{a, b - a};
  const double dz = zb - za;
  const double inv_dz = dz != 0 ? 1.0 / dz : std::numeric_limits<double>::infinity();
  bool blocked = false;
  walk_cells(a, b, occ_origin_, occ_cell_mm_, [&](int i, int j) {
    if (i < 0 || j < 0 || i >= occ_w_ || j >= occ_h_) return true;
    for (int pi : occ_cells_[static_cast<std::size_t>(j * occ_w_ + i)]) {
      if (occ_stamp_[static_cast<std::size_t>(pi)] == occ_epoch_) continue;
      occ_stamp_[static_cast<std::size_t>(pi)] = occ_epoch_;
      const Prism& p = prisms[static_cast<std::size_t>(pi)];
      const FootprintCrossing c = cross(p, ray);
      if (!c.hit) continue;
      double t = 0;
      HitKind kind = HitKind::kNone;
      if (enter(p, c, za, dz, inv_dz, t, kind) && t < 1.0 - 1e-9) {
        blocked = true;
        return false;
      }
    }
    return true;
  });
  return blocked;
}

void World::build_emitter_grid(const Scene& scene) {
  const double level = scene.lighting.level;
  for (const Fixture& f : scene.lighting.fixtures) {
    const bool at_ceiling = f.height_mm == 0 ||
                            (has_ceiling && std::abs(f.height_mm - ceiling_height_mm) < 1.0);
    if (!at_ceiling || !has_ceiling) continue;
    // A Lambertian panel of intensity I over area A has luminance I / A.
    const double area_m2 = f.size_mm.x * f.size_mm.y * 1e-6;
    emitters_.push_back({{f.center_mm.x - f.size_mm.x / 2, f.center_mm.y - f.size_mm.y / 2},
                         {f.center_mm.x + f.size_mm.x / 2, f.center_mm.y + f.size_mm.y / 2},
                         static_cast<float>(level * f.intensity_cd / area_m2)});
  }
  if (emitters_.empty()) return;
  double lx = 1e300, ly = 1e300, hx = -1e300, hy = -1e300;
  for (const Emitter& e : emitters_) {
    lx = std::min(lx, e.min.x);
    ly = std::min(ly, e.min.y);
    hx = std::max(hx, e.max.x);
    hy = std::max(hy, e.max.y);
  }
  em_origin_ = {lx, ly};
  em_w_ = std::max(1, static_cast<int>(std::ceil((hx - lx) / em_cell_mm_)) + 1);
  em_h_ = std::max(1, static_cast<int>(std::ceil((hy - ly) / em_cell_mm_)) + 1);
  em_cells_.assign(static_cast<std::size_t>(em_w_) * static_cast<std::size_t>(em_h_), {});
  for (std::size_t k = 0; k < emitters_.size(); ++k) {
    const Emitter& e = emitters_[k];
    const int i0 = static_cast<int>(std::floor((e.min.x - lx) / em_cell_mm_));
    const int i1 = std::min(em_w_ - 1, static_cast<int>(std::floor((e.max.x - lx) / em_cell_mm_)));
    const int j0 = static_cast<int>(std::floor((e.min.y - ly) / em_cell_mm_));
    const int j1 = std::min(em_h_ - 1, static_cast<int>(std::floor((e.max.y - ly) / em_cell_mm_)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        em_cells_[static_cast<std::size_t>(j * em_w_ + i)].push_back(static_cast<int>(k));
  }
}

float World::emitted(double x, double y) const {
  if (em_cells_.empty()) return 0.0f;
  const double fx = std::floor((x - em_origin_.x) / em_cell_mm_);
  const double fy = std::floor((y - em_origin_.y) / em_cell_mm_);
  if (fx < 0 || fy < 0 || fx >= em_w_ || fy >= em_h_) return 0.0f;
  for (int k : em_cells_[static_cast<std::size_t>(fy * em_w_ + fx)]) {
    const Emitter& e = emitters_[static_cast<std::size_t>(k)];
    if (x >= e.min.x && x < e.max.x && y >= e.min.y && y < e.max.y) return e.luminance_nit;
  }
  return 0.0f;
}

float World::irradiance(const Scene& scene, Point2 p, double z, Point2 n2, double nz) const {
  const double level = scene.lighting.level;
  double e = scene.lighting.ambient_lux * level;
  for (const Fixture& f : scene.lighting.fixtures) {
    const double fz = f.height_mm > 0 ? f.height_mm : ceiling_height_mm;
    const double dx = f.center_mm.x - p.x, dy = f.center_mm.y - p.y, dz = fz - z;
    if (dz <= 0) continue;
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double r = std::sqrt(r2);
    const double cos_emit = dz / r;
    const double cos_recv = (n2.x * dx + n2.y * dy + nz * dz) / r;
    if (cos_recv <= 0) continue;
    // Inverse-square falloff with both cosines: E = I·cosθe·cosθr / r² (r in metres).
    const double contrib = level * f.intensity_cd * cos_emit * cos_recv * 1e6 / r2;
    if (contrib < kNegligibleLux) continue;
    if (occluded(p, z, f.center_mm, fz - 1.0)) continue;
    e += contrib;
  }
  return static_cast<float>(e);
}

LightMap World::bake_face(const Scene& scene, Point2 origin, Point2 tangent, Point2 normal,
                          double length, double z0, double z1) const {
  LightMap m;
  m.nu = std::max(2, static_cast<int>(std::ceil(length / light_step_mm)) + 1);
  m.nv = std::max(2, static_cast<int>(std::ceil((z1 - z0) / light_step_mm)) + 1);
  const double su = length / (m.nu - 1), sv = (z1 - z0) / (m.nv - 1);
  m.u0 = 0.0;
  m.v0 = z0;
  m.inv_su = 1.0 / su;
  m.inv_sv = 1.0 / sv;
  m.lux.assign(static_cast<std::size_t>(m.nu) * static_cast<std::size_t>(m.nv), 0.0f);
  for (int j = 0; j < m.nv; ++j) {
    // Keep the sample heights strictly inside the face so the top row is not lit from above it.
    const double z = std::clamp(z0 + j * sv, z0 + 0.5, z1 - 0.5);
    for (int i = 0; i < m.nu; ++i) {
      const double u = std::clamp(i * su, 0.5, length - 0.5);
      const Point2 p = origin + u * tangent + kLightOffsetMm * normal;
      m.lux[static_cast<std::size_t>(j * m.nu + i)] = irradiance(scene, p, z, normal, 0.0);
    }
  }
  return m;
}

LightMap World::bake_horizontal(const Scene& scene, Point2 lo, Point2 hi, double z,
                                double normal_z) const {
  LightMap m;
  m.nu = std::max(2, static_cast<int>(std::ceil((hi.x - lo.x) / light_step_mm)) + 1);
  m.nv = std::max(2, static_cast<int>(std::ceil((hi.y - lo.y) / light_step_mm)) + 1);
  const double su = (hi.x - lo.x) / (m.nu - 1), sv = (hi.y - lo.y) / (m.nv - 1);
  m.u0 = lo.x;
  m.v0 = lo.y;
  m.inv_su = 1.0 / su;
  m.inv_sv = 1.0 / sv;
  m.lux.assign(static_cast<std::size_t>(m.nu) * static_cast<std::size_t>(m.nv), 0.0f);
  for (int j = 0; j < m.nv; ++j) {
    for (int i = 0; i < m.nu; ++i) {
      const Point2 p{lo.x + i * su, lo.y + j * sv};
      m.lux[static_cast<std::size_t>(j * m.nu + i)] =
          normal_z > 0 ? irradiance(scene, p, z + kLightOffsetMm, {0, 0}, 1.0)
                       : static_cast<float>(scene.lighting.ambient_lux * scene.lighting.level);
    }
  }
  return m;
}

void World::bake_light(const Scene& scene) {
  const float ambient = static_cast<float>(scene.lighting.ambient_lux * scene.lighting.level);
  for (std::size_t pi = 0; pi < prisms.size(); ++pi) {
    const Prism& p = prisms[pi];
    const Point2* v = vertices.data() + p.first_vertex;
    if (p.shape == Prism::Shape::kSegment) {
      const double len = std::hypot(v[1].x - v[0].x, v[1].y - v[0].y);
      for (int side = 0; side < 2; ++side) {
        Surface& s = surfaces[static_cast<std::size_t>(p.first_surface + side)];
        s.light = bake_face(scene, v[0], s.tangent, s.normal, len, p.z_bottom, p.z_top);
        s.light.u0 = s.u_origin;
      }
    } else {
      double lx = 1e300, ly = 1e300, hx = -1e300, hy = -1e300;
      for (int k = 0; k < p.vertex_count; ++k) {
        Surface& s = surfaces[static_cast<std::size_t>(p.first_surface + k)];
        const Point2 a = v[k], b = v[(k + 1) % p.vertex_count];
        s.light = bake_face(scene, a, s.tangent, s.normal, std::hypot(b.x - a.x, b.y - a.y),
                            p.z_bottom, p.z_top);
        s.light.u0 = s.u_origin;
        lx = std::min(lx, a.x);
        ly = std::min(ly, a.y);
        hx = std::max(hx, a.x);
        hy = std::max(hy, a.y);
      }
      surfaces[static_cast<std::size_t>(p.first_surface + p.vertex_count)].light =
          bake_horizontal(scene, {lx, ly}, {hx, hy}, p.z_top, 1.0);
      Surface& under = surfaces[static_cast<std::size_t>(p.first_surface + p.vertex_count + 1)];
      under.light = LightMap{};
      under.light.lux = {ambient};  // lights are above: the underside gets only indirect light
    }
  }
  floor.light = bake_horizontal(scene, bounds_min, bounds_max, 0.0, 1.0);
  ceiling.light = LightMap{};
  ceiling.light.lux = {ambient};  // fixtures point down: the ceiling gets only indirect light
}

}  // namespace stereomap::sim
