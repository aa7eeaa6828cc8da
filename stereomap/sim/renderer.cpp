#include "stereomap/sim/renderer.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>

#include "stereomap/sim/rng.h"

namespace stereomap::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInvPi = 0.318309886f;
// Footprint points closer than this to the camera's vertical plane are clipped away when the
// angular bins are built (their tangent is unbounded).
constexpr double kClipForwardMm = 1e-3;

// One camera's geometry for one frame, plus the angular bins of prisms it can see.
struct View {
  Point2 o;       // optical centre on the floor plan
  double h = 0;   // its height
  Point2 F, R;    // forward and right unit vectors on the floor plan
  double cphi = 1, sphi = 0;
  double tan_lo = 0, inv_bin = 1;
  int nbins = 1;
  std::vector<int> bin_start;      // nbins + 1
  std::vector<int> bin_items;      // prism indices, nearest-first within a bin
  std::vector<double> fwd_min;     // per prism: a lower bound on its forward distance
  std::vector<int> counts;         // scratch
};

// One ray: P(t) = (o + t·d, h + t·dz). With the pixel's normalised coordinates (xn, yn) the
// camera-frame direction is (xn, yn, 1); un-tilting by φ gives forward cosφ + yn·sinφ and up
// sinφ − yn·cosφ, so t is the depth Z. Every render path builds its rays here, which is what
// makes them agree bit for bit: for a level camera fwd is exactly 1 and d depends on xn only.
struct SampleRay {
  Ray2 r;
  double fwd = 1;
  double dz = 0;
  double inv_dz = 0;
};

inline SampleRay make_ray(const View& v, double xn, double yn) {
  SampleRay s;
  s.fwd = v.cphi + yn * v.sphi;
  s.dz = v.sphi - yn * v.cphi;
  s.r.o = v.o;
  s.r.d = {s.fwd * v.F.x + xn * v.R.x, s.fwd * v.F.y + xn * v.R.y};
  s.inv_dz = s.dz != 0.0 ? 1.0 / s.dz : kInf;
  return s;
}


// The nearest hit so far; floor and ceiling lose ties to prisms (a wall's foot wins).
struct Best {
  double t = std::numeric_limits<double>::infinity();
  HitKind kind = HitKind::kNone;
  int prism = INT_MAX;
  int edge = 0;
};

// A column's 2D ray crossing the footprint of a prism.
struct ColumnHit {
  FootprintCrossing c;
  int prism;
};

inline void floor_or_ceiling(const World& w, const View& v, const SampleRay& s, Best& b) {
  if (s.dz < 0.0) {
    b.t = (0.0 - v.h) * s.inv_dz;
    b.kind = HitKind::kFloor;
  } else if (s.dz > 0.0 && w.has_ceiling) {
    b.t = (w.ceiling_height_mm - v.h) * s.inv_dz;
    b.kind = HitKind::kCeiling;
  }
}

inline bool consider(const World& w, int pi, const FootprintCrossing& c, const View& v,
                     const SampleRay& s, Best& b) {
  double t = 0;
  HitKind kind = HitKind::kNone;
  if (World::enter(w.prisms[static_cast<std::size_t>(pi)], c, v.h, s.dz, s.inv_dz, t, kind) &&
      (t < b.t || (t == b.t && pi < b.prism))) {
    b = {t, kind, pi, c.edge};
    return true;
  }
  return false;
}

// What shading a vertical face needs beyond the ray's height: for a level camera all of it is
// What shading a vertical face needs beyond the ray's height: for a level camera all of it is
// the same down an image column, so the column path computes it once per (column, face).
struct SideInfo {
  struct Band {
    double z0, z1;  // a baseboard or decal covering this u, later ones win
    int material;
  };
  static constexpr int kMaxBands = 6;
  const Surface* surface = nullptr;
  double u = 0;     // texture u, mm
  double du = 0;    // footprint along u of one sub-sample, mm
  double dz_a = 0;  // footprint along z: dz_a + |dz|·dz_b, mm
  double dz_b = 0;
  LightMap::UColumn light;
  LightMap::VCache light_rows;  // the light rows last used down this column
  int nbands = 0;
  Band bands[kMaxBands];
  bool overflow = false;  // more bands than fit: look the material up per ray
  int wall = -1;
  bool ready = false;
  int cached_material = -1;  // the texture column below is for this material
  Texture::UColumn tex_column;
};

// Footprint of one sub-sample on a vertical face from the derivatives of the hit point with
// respect to xn and yn (the face's normal n and tangent w, the ray d = fwd·F + xn·R):
//   ∂t/∂xn = −t (n·R)/(n·d),   ∂t/∂yn = −t sinφ (n·F)/(n·d)
//   ∂u/∂xn = t (w·R − (n·R)(w·d)/(n·d)),   ∂u/∂yn = t sinφ (w·F − (n·F)(w·d)/(n·d))
//   ∂z/∂yn = −t (cosφ + dz sinφ (n·F)/(n·d)),   ∂z/∂xn = dz ∂t/∂xn
SideInfo side_info(const World& w, const View& v, const SampleRay& s, const Best& b,
                   double dxn, double dyn) {
  const Prism& p = w.prisms[static_cast<std::size_t>(b.prism)];
  const Surface& S = w.surfaces[static_cast<std::size_t>(w.surface_of(p, HitKind::kSide, b.edge))];
  SideInfo info;
  info.surface = &S;
  info.wall = p.wall;
  const Point2 hit{s.r.o.x + b.t * s.r.d.x, s.r.o.y + b.t * s.r.d.y};
  info.u = S.u_origin + (hit.x - S.origin.x) * S.tangent.x + (hit.y - S.origin.y) * S.tangent.y;
  const Point2 n = S.normal, tg = S.tangent;
  const double nd = n.x * s.r.d.x + n.y * s.r.d.y;
  const double wd = tg.x * s.r.d.x + tg.y * s.r.d.y;
  const double nR = n.x * v.R.x + n.y * v.R.y, wR = tg.x * v.R.x + tg.y * v.R.y;
  const double nF = n.x * v.F.x + n.y * v.F.y, wF = tg.x * v.F.x + tg.y * v.F.y;
  const double q = nF / nd;
  info.du = std::abs(b.t * (wR - nR * wd / nd)) * dxn +
            std::abs(b.t * v.sphi * (wF - q * wd)) * dyn;
  info.dz_a = b.t * std::abs(v.cphi + s.dz * v.sphi * q) * dyn;
  info.dz_b = b.t * std::abs(nR / nd) * dxn;
  info.light = S.light.u_column(info.u);
  if (p.wall >= 0) {
    for (const WallPatch& wp : w.wall_patches(p.wall)) {
      if (!(info.u >= wp.u0 && info.u < wp.u1)) continue;
      if (info.nbands == SideInfo::kMaxBands) {
        info.overflow = true;
        break;
      }
      info.bands[info.nbands++] = {wp.z0, wp.z1, wp.material};
    }
  }
  info.ready = true;
  return info;
}

// A vertical face's radiance from its height-independent part `info`.
[[gnu::always_inline]] inline float shade_side(const World& w, const View& v, const SampleRay& s,
                                               const Best& b, SideInfo& info) {
  const double z = v.h + b.t * s.dz;
  const Surface& S = *info.surface;
  // The same rule as World::wall_material, over the patches that cover this u.
  int mat = S.material;
  if (info.overflow) {
    mat = w.wall_material(info.wall, S.material, info.u, z);
  } else {
    for (int k = 0; k < info.nbands; ++k) {
      if (z >= info.bands[k].z0 && z < info.bands[k].z1) mat = info.bands[k].material;
    }
  }
  const Texture& tex = w.textures[static_cast<std::size_t>(mat)];
  const double dz_fp = info.dz_a + std::abs(s.dz) * info.dz_b;
  if (info.cached_material != mat) {
    info.tex_column = tex.u_column(info.u, tex.level_u(info.du));
    info.cached_material = mat;
  }
  const float albedo = tex.sample_v(info.tex_column, z, tex.level_v(dz_fp));
  return albedo * S.light.sample_v(info.light, z, info.light_rows) * kInvPi;
}

// A horizontal face's radiance at `p` (where ray `s` hit it), in material `mat`.
[[gnu::always_inline]] inline float shade_horizontal(const World& w, const View& v,
                                                     const SampleRay& s, const Best& b, Point2 p,
                                                     const Surface& S, int mat, double dxn,
                                                     double dyn) {
  // ∂p/∂xn = t·R (t does not depend on xn for a horizontal plane);
  // ∂p/∂yn = (∂t/∂yn)·d + t·sinφ·F with ∂t/∂yn = t·cosφ / dz.
  const double dtdy = b.t * v.cphi * s.inv_dz;
  const double ex = std::abs(b.t * v.R.x) * dxn +
                    std::abs(dtdy * s.r.d.x + b.t * v.sphi * v.F.x) * dyn;
  const double ey = std::abs(b.t * v.R.y) * dxn +
                    std::abs(dtdy * s.r.d.y + b.t * v.sphi * v.F.y) * dyn;
  const Texture& tex = w.textures[static_cast<std::size_t>(mat)];
  const float albedo = tex.sample(p.x, p.y, tex.level_u(ex), tex.level_v(ey));
  return albedo * S.light.sample(p.x, p.y) * kInvPi;
}

// Radiance (cd/m²) seen along ray `s` that hit `b`. (The column path shades wall runs with a
// per-column memo instead: shade_side_run.)
inline float shade(const World& w, const View& v, const SampleRay& s, const Best& b, double dxn,
                   double dyn) {
  if (b.kind == HitKind::kNone) return 0.0f;
  if (b.kind == HitKind::kSide) {
    SideInfo local = side_info(w, v, s, b, dxn, dyn);
    return shade_side(w, v, s, b, local);
  }
  // Horizontal faces: the floor, the ceiling, box tops and undersides, textured in world x, y.
  const Point2 p{s.r.o.x + b.t * s.r.d.x, s.r.o.y + b.t * s.r.d.y};
  if (b.kind == HitKind::kFloor) {
    return shade_horizontal(w, v, s, b, p, w.floor, w.floor_material(p.x, p.y), dxn, dyn);
  }
  if (b.kind == HitKind::kCeiling) {
    const float e = w.emitted(p.x, p.y);
    if (e > 0.0f) return e;
    return shade_horizontal(w, v, s, b, p, w.ceiling, w.ceiling.material, dxn, dyn);
  }
  const Prism& pr = w.prisms[static_cast<std::size_t>(b.prism)];
  const Surface& S = w.surfaces[static_cast<std::size_t>(w.surface_of(pr, b.kind, b.edge))];
  return shade_horizontal(w, v, s, b, p, S, S.material, dxn, dyn);
}

// Weighted radiance of rays [r0, r1) of one column of a level camera, which all hit the wall face
// of `memo` where `b` did (a side hit's t is its entry into the footprint, the same on every
// row), into out[r0, r1). The same values as shade_side ray by ray.
void shade_side_run(const World& w, const View& v, const SampleRay* rows, const Best& b,
                           SideInfo& memo, float weight, std::size_t r0, std::size_t r1,
                           float* out) {
  for (std::size_t r = r0; r < r1; ++r) out[r] = weight * shade_side(w, v, rows[r], b, memo);
}


// One floor or ceiling ray of a level camera's column (`s`: the column's ray on row r),
// weighted: what shade gives for it.
inline float shade_plane_ray(const World& w, const View& v, const SampleRay& s, double t,
                             HitKind kind, float weight, double dxn, double dyn) {
  const Best b{t, kind, INT_MAX, 0};
  const Point2 p{s.r.o.x + b.t * s.r.d.x, s.r.o.y + b.t * s.r.d.y};
  if (kind == HitKind::kFloor) {
    return weight * shade_horizontal(w, v, s, b, p, w.floor, w.floor_material(p.x, p.y), dxn, dyn);
  }
  const float e = w.emitted(p.x, p.y);
  if (e > 0.0f) return weight * e;
  return weight * shade_horizontal(w, v, s, b, p, w.ceiling, w.ceiling.material, dxn, dyn);
}

// Floor or ceiling rays [r0, r1) of one column (`s`: its ray, each row's slope from `rows` and
// t from `t`), weighted, into out[r0, r1), one by one.
void shade_plane_run(const World& w, const View& v, const SampleRay& s, const SampleRay* rows,
                      const double* t, HitKind kind, float weight, double dxn, double dyn,
                      std::size_t r0, std::size_t r1, float* out) {
  for (std::size_t r = r0; r < r1; ++r) {
    SampleRay sq = s;
    sq.dz = rows[r].dz;
    sq.inv_dz = rows[r].inv_dz;
    out[r] = shade_plane_ray(w, v, sq, t[r], kind, weight, dxn, dyn);
  }
}

// The nearest hit of a level camera's ray among its column's crossings, sorted by entry into
// the footprint (which bounds the entry into the prism from below): once a footprint starts
// beyond the best hit so far, nothing later can win. `b` starts as the floor or ceiling hit.
// Returns the index of the winning crossing, or -1 when none beat `b`.
inline int nearest_in_column(const World& w, const View& v, const SampleRay& s,
                             const ColumnHit* first, const ColumnHit* last,
                             Best& b) {
  int best = -1;
  for (const ColumnHit* h = first; h != last; ++h) {
    if (h->c.t_in > b.t) break;
    if (consider(w, h->prism, h->c, v, s, b)) best = static_cast<int>(h - first);
  }
  return best;
}

// A walk's result for one row, as one integer: the kind of hit and the crossing that won (-1:
// none, the row's floor or ceiling hit stands). Equal keys down a column make one run to shade.
inline int hit_key(HitKind kind, int crossing) { return (crossing + 1) * 8 + static_cast<int>(kind); }
inline HitKind key_kind(int key) { return static_cast<HitKind>(key & 7); }
inline int key_crossing(int key) { return (key >> 3) - 1; }

// The first hits of rows [0, n) of one column (`s`: its ray; per row the slope `dz`, 1/slope
// `inv_dz` and the floor or ceiling hit `start`), as nearest_in_column finds them row by row:
// each row's t and key.
void walk_column(const World& w, const View& v, SampleRay s, const ColumnHit* first,
                        const ColumnHit* last, const double* dz, const double* inv_dz,
                        const Best* start, std::size_t n, double* t, int* key) {
  for (std::size_t r = 0; r < n; ++r) {
    s.dz = dz[r];
    s.inv_dz = inv_dz[r];
    Best b = start[r];
    const int k = nearest_in_column(w, v, s, first, last, b);
    t[r] = b.t;
    key[r] = hit_key(b.kind, k);
  }
}
inline int bin_of(const View& v, double tan) {
  const double f = fast_floor((tan - v.tan_lo) * v.inv_bin);
  if (!(f >= 0.0)) return 0;
  return f >= v.nbins ? v.nbins - 1 : static_cast<int>(f);
}

// The end of the run of equal keys that starts at keys[from], before n.
std::size_t run_end(const int* keys, std::size_t from, std::size_t n) {
  std::size_t e = from + 1;
  while (e < n && keys[e] == keys[from]) ++e;
  return e;
}

// The column path's buffers, reused from frame to frame: per column its crossings sorted by
// entry, one memo per crossing and its 2D ray; per row its ray and its floor or ceiling hit; and
// one column's walk.
struct Columns {
  std::vector<ColumnHit> hits;
  std::vector<int> start;       // column ci's crossings: hits[start[ci], start[ci + 1])
  std::vector<SideInfo> memos;  // one per crossing
  std::vector<Ray2> rays;       // per column
  std::vector<SampleRay> row_rays;
  std::vector<Best> row_best;   // per row: the floor or ceiling hit (or none)
  std::vector<double> row_dz, row_t, row_inv_dz;  // per row, contiguous: slope, floor or
                                                  // ceiling t, 1 / slope
  std::vector<double> run_t;    // one column's walk: each row's t and hit key
  std::vector<int> run_keys;
  std::vector<float> sub;       // kShade: each ray's weighted radiance, column-major
};

enum class TraceMode { kShade, kTruth };

// What one trace writes: kShade adds n×n weighted rays per pixel into `radiance`; kTruth writes
// one ray per pixel centre into `disparity`, `depth` and `hits` (each but disparity may be null).
struct Target {
  TraceMode mode = TraceMode::kShade;
  Image<float>* radiance = nullptr;
  Image<float>* disparity = nullptr;
  Image<float>* depth = nullptr;
  std::vector<PixelHit>* hits = nullptr;
};

// One trace of one view: the rays xs × ys (normalised image coordinates), the pixel of each,
// and what they write.
struct Tracer {
  const World& w;
  const View& v;
  const std::vector<double>& xs;
  const std::vector<double>& ys;
  const std::vector<int>& px;  // looked up: an integer division per ray would cost as much as
  const std::vector<int>& py;  // shading it
  Target target;
  int n = 1;                   // rays per pixel side
  double dxn = 0, dyn = 0;     // the footprint used for texture filtering: the rays' spacing
  float weight = 1;
  double fb = 0;               // fx · baseline
  int width = 0, height = 0;

  void emit(std::size_t ci, std::size_t ri, const SampleRay& s, const Best& b) const {
    const int x = px[ci], y = py[ri];
    if (target.mode == TraceMode::kShade) {
      target.radiance->row(y)[x] += weight * shade(w, v, s, b, dxn, dyn);
      return;
    }
    const bool hit = b.kind != HitKind::kNone;
    target.disparity->row(y)[x] = hit ? static_cast<float>(fb / b.t) : 0.0f;
    if (target.depth != nullptr) target.depth->row(y)[x] = hit ? static_cast<float>(b.t) : 0.0f;
    if (target.hits != nullptr) {
      PixelHit& ph = (*target.hits)[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                                    static_cast<std::size_t>(x)];
      ph.kind = b.kind;
      ph.x_mm = static_cast<float>(s.r.o.x + b.t * s.r.d.x);
      ph.y_mm = static_cast<float>(s.r.o.y + b.t * s.r.d.y);
      ph.in_map = b.prism != INT_MAX && w.prisms[static_cast<std::size_t>(b.prism)].in_map;
      if (!hit) ph.x_mm = ph.y_mm = 0.0f;
    }
  }

  // kPerSample and kBruteForce: every ray on its own, row by row.
  void per_sample(bool brute) const {
    for (std::size_t ri = 0; ri < ys.size(); ++ri) {
      for (std::size_t ci = 0; ci < xs.size(); ++ci) {
        const SampleRay s = make_ray(v, xs[ci], ys[ri]);
        Best b;
        floor_or_ceiling(w, v, s, b);
        if (brute) {
          for (std::size_t pi = 0; pi < w.prisms.size(); ++pi) {
            const FootprintCrossing c = w.cross(w.prisms[pi], s.r);
            if (c.hit) consider(w, static_cast<int>(pi), c, v, s, b);
          }
        } else {
          const int bin = bin_of(v, xs[ci] / s.fwd);
          for (int k = v.bin_start[static_cast<std::size_t>(bin)];
               k < v.bin_start[static_cast<std::size_t>(bin) + 1]; ++k) {
            const int pi = v.bin_items[static_cast<std::size_t>(k)];
            // t·fwd is the forward distance of the point at t: no hit nearer than fwd_min/fwd.
            if (v.fwd_min[static_cast<std::size_t>(pi)] > b.t * s.fwd) break;
            const FootprintCrossing c = w.cross(w.prisms[static_cast<std::size_t>(pi)], s.r);
            if (c.hit) consider(w, pi, c, v, s, b);
          }
        }
        emit(ci, ri, s, b);
      }
    }
  }

  // kColumns, pass 1: each column's 2D ray crosses the floor plan once; keep its crossings
  // sorted by entry. For a level camera a ray's 2D part depends on its column only and its slope
  // on its row only: each is built once. (make_ray gives these same values: fwd is exactly 1.)
  void prepare_columns(Columns& c) const {
    c.start.assign(xs.size() + 1, 0);
    c.hits.clear();
    for (std::size_t ci = 0; ci < xs.size(); ++ci) {
      const double xn = xs[ci];
      const SampleRay s0 = make_ray(v, xn, 0.0);
      const int bin = bin_of(v, xn / s0.fwd);
      const std::size_t first = c.hits.size();
      for (int k = v.bin_start[static_cast<std::size_t>(bin)];
           k < v.bin_start[static_cast<std::size_t>(bin) + 1]; ++k) {
        const int pi = v.bin_items[static_cast<std::size_t>(k)];
        const FootprintCrossing x = w.cross(w.prisms[static_cast<std::size_t>(pi)], s0.r);
        if (x.hit) c.hits.push_back({x, pi});
      }
      std::sort(c.hits.begin() + static_cast<std::ptrdiff_t>(first), c.hits.end(),
                [](const ColumnHit& a, const ColumnHit& b) {
                  return a.c.t_in < b.c.t_in || (a.c.t_in == b.c.t_in && a.prism < b.prism);
                });
      c.start[ci + 1] = static_cast<int>(c.hits.size());
    }
    c.memos.resize(c.hits.size());  // each column marks its own as not ready
    c.rays.resize(xs.size());
    for (std::size_t ci = 0; ci < xs.size(); ++ci) c.rays[ci] = make_ray(v, xs[ci], 0.0).r;
    const std::size_t nrows = ys.size();
    for (auto* a : {&c.row_dz, &c.row_t, &c.row_inv_dz, &c.run_t}) a->resize(nrows);
    c.row_rays.resize(nrows);
    c.row_best.resize(nrows);
    c.run_keys.resize(nrows);
    for (std::size_t ri = 0; ri < nrows; ++ri) {
      c.row_rays[ri] = make_ray(v, 0.0, ys[ri]);
      c.row_dz[ri] = c.row_rays[ri].dz;
      c.row_best[ri] = Best{};
      floor_or_ceiling(w, v, c.row_rays[ri], c.row_best[ri]);
      c.row_t[ri] = c.row_best[ri].t;
      c.row_inv_dz[ri] = c.row_rays[ri].inv_dz;
    }
  }

  // kColumns, pass 2 for one column: each row's t and hit key (walk_column).
  static void walk(const World& w, const View& v, Columns& c, std::size_t ci) {
    SampleRay s;
    s.r = c.rays[ci];
    const ColumnHit* first = c.hits.data() + c.start[ci];
    const ColumnHit* last = c.hits.data() + c.start[ci + 1];
    walk_column(w, v, s, first, last, c.row_dz.data(), c.row_inv_dz.data(), c.row_best.data(),
                c.row_rays.size(), c.run_t.data(), c.run_keys.data());
  }

  // The hit that row ri of column ci's last walk found.
  static Best hit_of(const Columns& c, std::size_t ci, std::size_t ri) {
    const int k = key_crossing(c.run_keys[ri]);
    if (k < 0) return c.row_best[ri];
    const ColumnHit& h = c.hits[static_cast<std::size_t>(c.start[ci] + k)];
    return Best{c.run_t[ri], key_kind(c.run_keys[ri]), h.prism, h.c.edge};
  }

  // kColumns, kTruth: one ray per pixel centre, walked by columns.
  void columns_truth(Columns& c) const {
    for (std::size_t ci = 0; ci < xs.size(); ++ci) {
      walk(w, v, c, ci);
      SampleRay s;
      s.r = c.rays[ci];
      for (std::size_t ri = 0; ri < ys.size(); ++ri) emit(ci, ri, s, hit_of(c, ci, ri));
    }
  }

  // kColumns, kShade. Shading runs down each column, so a face's height-independent part (its
  // memo) serves a whole run of rows. Each ray's weighted radiance goes to `sub` (column-major)
  // and is then added into its pixel in the order a row-by-row walk would take, so the sums are
  // the same bit for bit as every other path's.
  void columns_shade(Columns& c) const {
    const std::size_t nrows = ys.size();
    c.sub.resize(xs.size() * nrows);
    for (std::size_t ci = 0; ci < xs.size(); ++ci) {
      SideInfo* memos = c.memos.data() + c.start[ci];
      for (int k = c.start[ci]; k < c.start[ci + 1]; ++k) {
        c.memos[static_cast<std::size_t>(k)].ready = false;
      }
      float* out = c.sub.data() + ci * nrows;
      SampleRay s;
      s.r = c.rays[ci];
      // Walk first, then shade each run of rays that hit one face (or the floor, or the
      // ceiling) in one go.
      walk(w, v, c, ci);
      for (std::size_t ri = 0; ri < nrows;) {
        const int key = c.run_keys[ri];
        const std::size_t end = run_end(c.run_keys.data(), ri, nrows);
        const Best b = hit_of(c, ci, ri);
        const SampleRay& row = c.row_rays[ri];
        s.fwd = row.fwd;
        s.dz = row.dz;
        s.inv_dz = row.inv_dz;
        if (b.kind == HitKind::kSide) {  // then its crossing is >= 0: only prisms have sides
          SideInfo& memo = memos[key_crossing(key)];
          if (!memo.ready) memo = side_info(w, v, s, b, dxn, dyn);
          shade_side_run(w, v, c.row_rays.data(), b, memo, weight, ri, end, out);
          ri = end;
          continue;
        }
        if (b.kind == HitKind::kFloor || b.kind == HitKind::kCeiling) {
          shade_plane_run(w, v, s, c.row_rays.data(), c.row_t.data(), b.kind, weight, dxn, dyn,
                          ri, end, out);
          ri = end;
          continue;
        }
        for (; ri < end; ++ri) {  // box tops and undersides: t changes down the run
          const SampleRay& rr = c.row_rays[ri];
          s.fwd = rr.fwd;
          s.dz = rr.dz;
          s.inv_dz = rr.inv_dz;
          out[ri] = weight * shade(w, v, s, hit_of(c, ci, ri), dxn, dyn);
        }
      }
    }
    // Each pixel's sum in row-walk order: its rays row by row, each row left to right.
    const auto nn = static_cast<std::size_t>(n);
    Image<float>& radiance = *target.radiance;
    for (int x = 0; x < width; ++x) {
      const float* cols = c.sub.data() + static_cast<std::size_t>(x) * nn * nrows;
      for (int y = 0; y < height; ++y) {
        float sum = radiance.row(y)[x];
        const std::size_t r = static_cast<std::size_t>(y) * nn;
        for (std::size_t k = 0; k < nn; ++k) {
          for (std::size_t j = 0; j < nn; ++j) sum += cols[j * nrows + r + k];
        }
        radiance.row(y)[x] = sum;
      }
    }
  }
};

}  // namespace

// The rays of the camera's pixels, the two views and the column path's buffers.
struct Renderer::Scratch {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> sub_x, sub_y;  // xn, yn of the sub-pixel rays
  std::vector<double> centre_x, centre_y;
  std::vector<int> pixel_of_sub_x, pixel_of_sub_y, identity_x, identity_y;
  NormalTable normal;
  View left, right;
  Columns columns;

  void setup_view(const World& w, const CameraRig& camera, View& v, Point2 origin) const;
  void trace(const World& w, const CameraRig& camera, RenderPath path, const View& v,
             Target target);
  void apply_sensor(const CameraRig& camera, const Image<float>& radiance, double exposure_ms,
                    double gain, std::uint64_t seed, RngStream stream, std::int64_t frame,
                    Image<std::uint8_t>& out) const;
};

Status validate(const RenderOptions& o, const CameraRig& c) {
  if (o.path == RenderPath::kColumns && c.tilt_deg != 0.0) {
    return Status::error("render.path = columns: needs a level camera (camera.tilt_deg = 0)");
  }
  return Status::ok();
}

namespace {

// One image axis's rays, as normalised coordinates (i − c) / f: n evenly spread sub-pixel rays
// per pixel (sub-pixel k of pixel i sits at i − 1/2 + (k + 1/2)/n, so n×n rays a pixel with both
// axes) with the pixel each belongs to, and the pixel centres with the identity map.
void axis_rays(int pixels, int n, double c, double f, std::vector<double>& sub,
               std::vector<int>& pixel_of_sub, std::vector<int>& identity,
               std::vector<double>& centre) {
  for (int i = 0; i < pixels; ++i) {
    for (int k = 0; k < n; ++k) {
      sub.push_back((i - 0.5 + (k + 0.5) / n - c) / f);
      pixel_of_sub.push_back(i);
    }
    identity.push_back(i);
    centre.push_back((i - c) / f);
  }
}

}  // namespace

Renderer::Renderer() : scratch_(std::make_unique<Scratch>()) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

Expected<Renderer> Renderer::create(std::shared_ptr<const World> world, const CameraRig& camera,
                                    const RenderOptions& options) {
  if (!world) return Status::error("renderer: no world");
  STEREOMAP_RETURN_IF_ERROR(validate(options, camera));
  Renderer r;
  r.world_ = std::move(world);
  r.camera_ = camera;
  r.options_ = options;
  r.path_ = options.path == RenderPath::kAuto
                ? (camera.tilt_deg == 0.0 ? RenderPath::kColumns : RenderPath::kPerSample)
                : options.path;
  const StereoRig rig = camera.rig();
  Scratch& sc = *r.scratch_;
  sc.fx = rig.intrinsics.fx;
  sc.fy = rig.intrinsics.fy;
  sc.cx = rig.intrinsics.cx;
  sc.cy = rig.intrinsics.cy;
  const int n = camera.supersample;
  axis_rays(camera.width, n, sc.cx, sc.fx, sc.sub_x, sc.pixel_of_sub_x, sc.identity_x,
            sc.centre_x);
  axis_rays(camera.height, n, sc.cy, sc.fy, sc.sub_y, sc.pixel_of_sub_y, sc.identity_y,
            sc.centre_y);
  return r;
}

void Renderer::Scratch::setup_view(const World& w, const CameraRig& camera, View& v,
                                   Point2 origin) const {
  v.o = origin;
  v.h = camera.mount_height_mm;
  const double tilt = deg_to_rad(camera.tilt_deg);
  v.cphi = std::cos(tilt);
  v.sphi = std::sin(tilt);
  // The range of lateral/forward ratios of all rays: at the extreme xn and forward components.
  const double xlo = std::min(sub_x.front(), centre_x.front());
  const double xhi = std::max(sub_x.back(), centre_x.back());
  const double ylo = std::min(sub_y.front(), centre_y.front());
  const double yhi = std::max(sub_y.back(), centre_y.back());
  const double f1 = v.cphi + ylo * v.sphi, f2 = v.cphi + yhi * v.sphi;
  const double t1 = std::min({xlo / f1, xlo / f2}), t2 = std::max({xhi / f1, xhi / f2});
  const double margin = 1e-6 * (1.0 + std::max(std::abs(t1), std::abs(t2)));
  v.tan_lo = t1 - margin;
  const double tan_hi = t2 + margin;
  v.nbins = static_cast<int>(sub_x.size());
  v.inv_bin = v.nbins / (tan_hi - v.tan_lo);
  v.fwd_min.assign(w.prisms.size(), kInf);
  v.counts.assign(static_cast<std::size_t>(v.nbins) + 1, 0);
  struct Span { int b0, b1; };
  std::vector<Span> spans(w.prisms.size(), {1, 0});
  for (std::size_t pi = 0; pi < w.prisms.size(); ++pi) {
    const Prism& p = w.prisms[pi];
    const Point2* vert = w.vertices.data() + p.first_vertex;
    const int nv = p.vertex_count;
    double lo = kInf, hi = -kInf, fmin = kInf;
    auto add = [&](double f, double l) {
      lo = std::min(lo, l / f);
      hi = std::max(hi, l / f);
      fmin = std::min(fmin, f);
    };
    bool inside = p.shape == Prism::Shape::kConvex;
    const int edges = p.shape == Prism::Shape::kSegment ? 1 : nv;
    for (int k = 0; k < edges; ++k) {
      const Point2 a = vert[k] - origin, b = vert[(k + 1) % nv] - origin;
      const double fa = a.x * v.F.x + a.y * v.F.y, la = a.x * v.R.x + a.y * v.R.y;
      const double fb = b.x * v.F.x + b.y * v.F.y, lb = b.x * v.R.x + b.y * v.R.y;
      if (p.shape == Prism::Shape::kConvex && (a.x * (b.y - a.y) - a.y * (b.x - a.x)) <= 0) {
        inside = false;  // the origin is not left of this counter-clockwise edge
      }
      // Clip the edge to the half-plane in front of the camera.
      if (fa >= kClipForwardMm) add(fa, la);
      if (p.shape == Prism::Shape::kSegment && fb >= kClipForwardMm) add(fb, lb);
      if ((fa < kClipForwardMm) != (fb < kClipForwardMm)) {
        const double s = (kClipForwardMm - fa) / (fb - fa);
        add(kClipForwardMm, la + s * (lb - la));
      }
    }
    if (inside) {
      lo = -kInf;
      hi = kInf;
      fmin = -kInf;
    }
    if (!(lo <= hi)) continue;  // entirely behind the camera
    const double slack = 1e-9 * (1.0 + std::max(std::abs(lo), std::abs(hi)));
    const int b0 = bin_of(v, lo - slack);
    const int b1 = bin_of(v, hi + slack);
    if (hi + slack < v.tan_lo || lo - slack > tan_hi) continue;
    spans[pi] = {b0, b1};
    // A lower bound on the forward distance of any point of the footprint, kept a micrometre
    // low so rounding can never make it exceed a true hit's.
    v.fwd_min[pi] = fmin - 1e-3 * (1.0 + std::abs(fmin));
    for (int b = b0; b <= b1; ++b) ++v.counts[static_cast<std::size_t>(b)];
  }
  v.bin_start.assign(static_cast<std::size_t>(v.nbins) + 1, 0);
  for (int b = 0; b < v.nbins; ++b) {
    v.bin_start[static_cast<std::size_t>(b) + 1] =
        v.bin_start[static_cast<std::size_t>(b)] + v.counts[static_cast<std::size_t>(b)];
  }
  v.bin_items.assign(static_cast<std::size_t>(v.bin_start.back()), 0);
  std::fill(v.counts.begin(), v.counts.end(), 0);
  for (std::size_t pi = 0; pi < w.prisms.size(); ++pi) {
    for (int b = spans[pi].b0; b <= spans[pi].b1; ++b) {
      const auto bb = static_cast<std::size_t>(b);
      v.bin_items[static_cast<std::size_t>(v.bin_start[bb] + v.counts[bb]++)] = static_cast<int>(pi);
    }
  }
  for (int b = 0; b < v.nbins; ++b) {
    auto first = v.bin_items.begin() + v.bin_start[static_cast<std::size_t>(b)];
    auto last = v.bin_items.begin() + v.bin_start[static_cast<std::size_t>(b) + 1];
    std::sort(first, last, [&](int a, int c) {
      const double fa = v.fwd_min[static_cast<std::size_t>(a)];
      const double fc = v.fwd_min[static_cast<std::size_t>(c)];
      return fa < fc || (fa == fc && a < c);
    });
  }
}

void Renderer::Scratch::trace(const World& w, const CameraRig& camera, RenderPath path,
                              const View& v, Target target) {
  const bool shade = target.mode == TraceMode::kShade;
  const std::vector<double>& xs = shade ? sub_x : centre_x;
  const std::vector<double>& ys = shade ? sub_y : centre_y;
  const int n = shade ? camera.supersample : 1;
  const Tracer t{w,
                 v,
                 xs,
                 ys,
                 n == 1 ? identity_x : pixel_of_sub_x,
                 n == 1 ? identity_y : pixel_of_sub_y,
                 target,
                 n,
                 1.0 / (fx * camera.supersample),
                 1.0 / (fy * camera.supersample),
                 1.0f / static_cast<float>(n * n),
                 fx * camera.baseline_mm,
                 camera.width,
                 camera.height};
  if (path != RenderPath::kColumns) {
    t.per_sample(path == RenderPath::kBruteForce);
    return;
  }
  t.prepare_columns(columns);
  if (shade) {
    t.columns_shade(columns);
  } else {
    t.columns_truth(columns);
  }
}

void Renderer::Scratch::apply_sensor(const CameraRig& camera, const Image<float>& radiance,
                                     double exposure_ms, double gain, std::uint64_t seed,
                                     RngStream stream, std::int64_t frame,
                                     Image<std::uint8_t>& out) const {
  const Sensor& sn = camera.sensor;
  const auto k = static_cast<float>(sn.sensitivity_e_per_nit_ms * exposure_ms);
  const auto full = static_cast<float>(sn.full_well_e);
  const auto read = static_cast<float>(sn.read_noise_e);
  const auto dn_per_e = static_cast<float>(gain * 255.0 / sn.full_well_e);
  const auto black = static_cast<float>(sn.black_level_dn);
  const bool noisy = sn.noise == NoiseMode::kOn;
  // One hash of (seed, stream, frame) per frame, then SplitMix64 steps per pixel: a pure
  // function of the pixel index, so noise never depends on evaluation order.
  const std::uint64_t base = counter_hash(seed, static_cast<std::uint64_t>(stream),
                                          static_cast<std::uint64_t>(frame), 0);
  const int w = radiance.width(), h = radiance.height();
  for (int y = 0; y < h; ++y) {
    const float* L = radiance.row(y);
    std::uint8_t* o = out.row(y);
    const std::uint64_t row_base = base + static_cast<std::uint64_t>(y) * static_cast<std::uint64_t>(w) * 0x9e3779b97f4a7c15ULL;
    for (int x = 0; x < w; ++x) {
      float e = L[x] * k;  // mean photo-electrons
      if (noisy) {
        const std::uint64_t bits = mix64(row_base + static_cast<std::uint64_t>(x) * 0x9e3779b97f4a7c15ULL);
        // Shot noise: Poisson, here Gaussian with variance equal to the mean (the mean is tens
        // of electrons at least wherever it matters); then the well clips; then read noise.
        e += std::sqrt(e) * normal(static_cast<std::uint32_t>(bits));
        e = std::clamp(e, 0.0f, full);
        e += read * normal(static_cast<std::uint32_t>(bits >> 32));
      } else {
        e = std::min(e, full);
      }
      const float dn = black + dn_per_e * e;
      // Round to nearest after clamping (dn >= 0 here, so +0.5 and truncation round).
      o[x] = static_cast<std::uint8_t>(std::clamp(dn, 0.0f, 255.0f) + 0.5f);
    }
  }
}

void Renderer::render(const Pose2D& robot_pose, std::uint64_t seed, std::int64_t frame,
                      StereoRender& out) {
  const Pose2D cam = robot_pose.compose(camera_.mount().planar());
  const Point2 F{std::cos(cam.theta_rad), std::sin(cam.theta_rad)};
  const Point2 R{F.y, -F.x};  // the camera's +x (right) on the floor plan
  Scratch& sc = *scratch_;
  sc.left.F = sc.right.F = F;
  sc.left.R = sc.right.R = R;
  const Point2 lo{cam.x_mm, cam.y_mm};
  const Point2 ro = lo + camera_.baseline_mm * R;
  sc.setup_view(*world_, camera_, sc.left, lo);
  sc.setup_view(*world_, camera_, sc.right, ro);
  out.left_camera = cam;

  const int W = camera_.width, H = camera_.height;
  for (Image<float>* img : {&out.left_radiance, &out.right_radiance, &out.disparity, &out.depth_mm}) {
    if (img->width() != W || img->height() != H) img->resize(W, H);
  }
  for (Image<std::uint8_t>* img : {&out.left, &out.right}) {
    if (img->width() != W || img->height() != H) img->resize(W, H);
  }
  out.left_hits.resize(static_cast<std::size_t>(W) * static_cast<std::size_t>(H));
  out.left_radiance.fill(0.0f);
  out.right_radiance.fill(0.0f);
  const World& w = *world_;
  sc.trace(w, camera_, path_, sc.left, {TraceMode::kShade, &out.left_radiance});
  sc.trace(w, camera_, path_, sc.right, {TraceMode::kShade, &out.right_radiance});
  sc.trace(w, camera_, path_, sc.left,
           {TraceMode::kTruth, nullptr, &out.disparity, &out.depth_mm, &out.left_hits});
  if (options_.right_truth == RightTruth::kOn) {
    if (out.right_disparity.width() != W || out.right_disparity.height() != H) {
      out.right_disparity.resize(W, H);
    }
    sc.trace(w, camera_, path_, sc.right, {TraceMode::kTruth, nullptr, &out.right_disparity});
  }

  // Exposure: like the camera's auto exposure, meter the mean of the left view, lengthen the
  // exposure up to its limit, then raise the gain. In dim scenes that leaves few electrons per
  // pixel and the noise shows; that is the point.
  const Sensor& sn = camera_.sensor;
  double t_ms = sn.exposure_ms, gain = sn.gain;
  if (sn.exposure == ExposureMode::kAuto) {
    double sum = 0;
    for (int y = 0; y < H; ++y) {
      const float* r = out.left_radiance.row(y);
      for (int x = 0; x < W; ++x) sum += r[x];
    }
    const double mean_nit = sum / (static_cast<double>(W) * H);
    const double target_e = (sn.target_level_dn - sn.black_level_dn) * sn.full_well_e / 255.0;
    const double e_per_ms = mean_nit * sn.sensitivity_e_per_nit_ms;
    t_ms = e_per_ms > 0 ? std::min(sn.max_exposure_ms, target_e / e_per_ms) : sn.max_exposure_ms;
    gain = e_per_ms > 0 ? std::clamp(target_e / (e_per_ms * t_ms), 1.0, sn.max_gain) : sn.max_gain;
  }
  out.exposure_ms = t_ms;
  out.gain = gain;
  sc.apply_sensor(camera_, out.left_radiance, t_ms, gain, seed, RngStream::kLeftNoise, frame,
                  out.left);
  sc.apply_sensor(camera_, out.right_radiance, t_ms, gain, seed, RngStream::kRightNoise, frame,
                  out.right);
}

}  // namespace stereomap::sim
