#include "stereomap/sim/renderer.h"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace stereomap::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInvPi = 0.318309886f;
// Footprint points closer than this to the camera's vertical plane are clipped away when the
// angular bins are built (their tangent is unbounded).
constexpr double kClipForwardMm = 1e-3;

using View = Renderer::View;

// One ray: P(t) = (o + t·d, h + t·dz). With the pixel's normalised coordinates (xn, yn) the
// camera-frame direction is (xn, yn, 1); un-tilting by φ gives forward cosφ + yn·sinφ and up
// sinφ − yn·cosφ, so t is the depth Z. Every render path builds its rays here, which is what
// makes them agree bit for bit: for a level camera fwd is exactly 1 and d depends on xn only.
using SampleRay = Renderer::SampleRay;

inline SampleRay make_ray(const View& v, double xn, double yn) {
  SampleRay s;
  s.fwd = v.cphi + yn * v.sphi;
  s.dz = v.sphi - yn * v.cphi;
  s.r.o = v.o;
  s.r.d = {s.fwd * v.F.x + xn * v.R.x, s.fwd * v.F.y + xn * v.R.y};
  s.inv_dz = s.dz != 0.0 ? 1.0 / s.dz : kInf;
  return s;
}

using Best = Renderer::Best;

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
// the same down an image column, so the column path computes it once per (column, face).
using SideInfo = Renderer::SideInfo;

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
void shade_side_run_scalar(const World& w, const View& v, const SampleRay* rows, const Best& b,
                           SideInfo& memo, float weight, std::size_t r0, std::size_t r1,
                           float* out) {
  for (std::size_t r = r0; r < r1; ++r) out[r] = weight * shade_side(w, v, rows[r], b, memo);
}

#if defined(__x86_64__) && defined(__GNUC__)
#define STEREOMAP_SIM_AVX2 1
// Per-lane level_for (Texture): 0 below one texel (or NaN), else the binary exponent of x (its
// sign bit is clear), at most 9; as 32-bit lanes.
__attribute__((target("avx2"))) inline __m128i levels4(__m256d x) {
  const __m256i e = _mm256_sub_epi64(_mm256_srli_epi64(_mm256_castpd_si256(x), 52),
                                     _mm256_set1_epi64x(1023));
  const __m256i top = _mm256_set1_epi64x(Texture::kLog2Size);
  __m256i lv = _mm256_blendv_epi8(e, top, _mm256_cmpgt_epi64(e, top));
  lv = _mm256_and_si256(lv, _mm256_castpd_si256(_mm256_cmp_pd(x, _mm256_set1_pd(1.0), _CMP_GE_OQ)));
  return _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(lv, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
}
// Whether all four lanes of v are equal; `first` gets lane 0.
__attribute__((target("avx2"))) inline bool all_same(__m128i v, int& first) {
  first = _mm_cvtsi128_si32(v);
  return _mm_movemask_epi8(_mm_cmpeq_epi32(v, _mm_set1_epi32(first))) == 0xffff;
}
__attribute__((target("avx2"))) inline bool same_level(__m256d x, int& level) {
  return all_same(levels4(x), level);
}

// The four 32-bit lanes of i, through two 64-bit moves (a store and four loads cost more).
struct Lanes4 {
  int k[4];
};
__attribute__((target("avx2"))) inline Lanes4 lanes4(__m128i i) {
  const auto k01 = static_cast<std::uint64_t>(_mm_cvtsi128_si64(i));
  const auto k23 = static_cast<std::uint64_t>(_mm_extract_epi64(i, 1));
  return {{static_cast<int>(static_cast<std::uint32_t>(k01)), static_cast<int>(k01 >> 32),
           static_cast<int>(static_cast<std::uint32_t>(k23)), static_cast<int>(k23 >> 32)}};
}
// Four floats at base[i]: scalar loads, which on the CPU measured beat vgatherdps.
__attribute__((target("avx2"))) inline __m128 gather4(const float* base, __m128i i) {
  const Lanes4 l = lanes4(i);
  return _mm_setr_ps(base[l.k[0]], base[l.k[1]], base[l.k[2]], base[l.k[3]]);
}

// base[i] and base[i + 1] for each lane of i, into lo and hi: one 64-bit load per lane.
__attribute__((target("avx2"))) inline void pairs4(const float* base, __m128i i, __m128& lo,
                                                   __m128& hi) {
  const Lanes4 k = lanes4(i);
  auto pair = [&](int l) {
    // movq through an unaligned-type pointer: the pair is only float-aligned.
    return _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i_u*>(base + k.k[l])));
  };
  const __m128 m01 = _mm_movelh_ps(pair(0), pair(1));
  const __m128 m23 = _mm_movelh_ps(pair(2), pair(3));
  lo = _mm_shuffle_ps(m01, m23, _MM_SHUFFLE(2, 0, 2, 0));
  hi = _mm_shuffle_ps(m01, m23, _MM_SHUFFLE(3, 1, 3, 1));
}
// True when b = a + 1 in every lane.
__attribute__((target("avx2"))) inline bool next4(__m128i a, __m128i b) {
  return _mm_movemask_epi8(_mm_cmpeq_epi32(_mm_add_epi32(a, _mm_set1_epi32(1)), b)) == 0xffff;
}

// fast_floor of four doubles, and as 32-bit integers; false when one is out of that range.
__attribute__((target("avx2"))) inline bool floor4(__m256d y, __m256d& fy, __m128i& iy) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  if (_mm256_movemask_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, y), _mm256_set1_pd(2147483647.0),
                                       _CMP_LT_OQ)) != 0xf) {
    return false;
  }
  fy = _mm256_floor_pd(y);  // fast_floor's value (it differs only on −0, which no use tells)
  iy = _mm256_cvttpd_epi32(fy);
  return true;
}

// LightMap::u_column / the v half's clamp, four at a time: index, next index, fraction.
__attribute__((target("avx2"))) inline void light_axis(__m256d q, double q0, double inv, int n,
                                                       __m128i& i0, __m128i& i1, __m128& a) {
  __m256d x = _mm256_mul_pd(_mm256_sub_pd(q, _mm256_set1_pd(q0)), _mm256_set1_pd(inv));
  const __m256d hi = _mm256_set1_pd(n - 1);
  x = _mm256_blendv_pd(x, hi, _mm256_cmp_pd(x, hi, _CMP_GT_OQ));
  x = _mm256_blendv_pd(x, _mm256_setzero_pd(), _mm256_cmp_pd(x, _mm256_setzero_pd(), _CMP_LT_OQ));
  i0 = _mm_min_epi32(_mm256_cvttpd_epi32(x), _mm_set1_epi32(std::max(n - 2, 0)));
  i1 = _mm_min_epi32(_mm_add_epi32(i0, _mm_set1_epi32(1)), _mm_set1_epi32(n - 1));
  a = _mm256_cvtpd_ps(_mm256_sub_pd(x, _mm256_cvtepi32_pd(i0)));
}

// Bilinear: rows r0/r1 (element offsets) and columns c0/c1 of `base`, fractions ax, ay.
__attribute__((target("avx2"))) inline __m128 bilinear4(const float* base, __m128i r0, __m128i r1,
                                                        __m128i c0, __m128i c1, __m128 ax,
                                                        __m128 ay) {
  const __m128i i00 = _mm_add_epi32(r0, c0), i01 = _mm_add_epi32(r0, c1);
  const __m128i i10 = _mm_add_epi32(r1, c0), i11 = _mm_add_epi32(r1, c1);
  __m128 a00, a01, a10, a11;
  if (next4(c0, c1)) {  // the cell's two columns side by side: load them in pairs
    pairs4(base, i00, a00, a01);
    pairs4(base, i10, a10, a11);
  } else {
    a00 = gather4(base, i00);
    a01 = gather4(base, i01);
    a10 = gather4(base, i10);
    a11 = gather4(base, i11);
  }
  const __m128 top = _mm_add_ps(a00, _mm_mul_ps(ax, _mm_sub_ps(a01, a00)));
  const __m128 bot = _mm_add_ps(a10, _mm_mul_ps(ax, _mm_sub_ps(a11, a10)));
  return _mm_add_ps(top, _mm_mul_ps(ay, _mm_sub_ps(bot, top)));
}

// shade_side_run four rays at a time: every operation is the scalar one, in the same order and
// precision (no fused multiply-adds), so the values are the same to the last bit. Groups of four
// whose rays differ in material or texture level, or whose texel coordinate exceeds 32 bits, go
// through the scalar code. `dz` holds each row's ray slope, `light_column` the face's light-map
// column at this u (its u half done), and `tex_columns` the column's texture columns at this u,
// to which this appends one per new (material, level) and whose place `memo` keeps.
__attribute__((target("avx2"))) void shade_side_run_avx2(
    const World& w, const View& v, const SampleRay* rows, const double* dz, const Best& b,
    SideInfo& memo, const float* light_column, std::vector<float>& tex_columns, float weight,
    std::size_t r0, std::size_t r1, float* out) {
  if (memo.overflow) {  // more bands than kept: the material per ray, by the scalar code
    shade_side_run_scalar(w, v, rows, b, memo, weight, r0, r1, out);
    return;
  }
  const Surface& S = *memo.surface;
  const LightMap& light = S.light;
  const __m256d h = _mm256_set1_pd(v.h), t = _mm256_set1_pd(b.t);
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d dz_a = _mm256_set1_pd(memo.dz_a), dz_b = _mm256_set1_pd(memo.dz_b);
  const __m128 wv = _mm_set1_ps(weight), inv_pi = _mm_set1_ps(kInvPi);
  const __m256d half = _mm256_set1_pd(0.5);
  const __m256d sqrt2 = _mm256_set1_pd(1.41421356);
  // In chunks of up to 64 rays, in two passes: first each group of four's texture and light
  // rows and fractions (or that it needs the scalar code), then the lookups. Short chains of
  // dependent steps let the CPU work on many groups at once.
  constexpr std::size_t kChunk = 64;
  alignas(16) int ty0[kChunk], ty1[kChunk], ly0s[kChunk], ly1s[kChunk];
  alignas(16) float tays[kChunk], lays[kChunk];
  std::size_t profiles[kChunk / 4];  // into tex_columns; kScalar: the scalar code
  constexpr std::size_t kScalar = ~std::size_t{0};
  std::size_t r = r0;
  while (r + 4 <= r1) {
    const std::size_t n = std::min(kChunk, (r1 - r) & ~std::size_t{3});
    for (std::size_t g = 0; g < n; g += 4) {
      profiles[g / 4] = kScalar;
      const __m256d d = _mm256_loadu_pd(dz + r + g);
      const __m256d z = _mm256_add_pd(h, _mm256_mul_pd(t, d));
      // The material of each ray, as shade_side picks it; four alike or the scalar code.
      int mat = S.material;
      // Band by band, later ones winning: a band over all four lanes makes them alike again;
      // one over some of them, in another material, makes them differ (perhaps until a later
      // band covers them all; otherwise the scalar code takes the four).
      bool mixed = false;
      for (int k = 0; k < memo.nbands; ++k) {
        const __m256d in = _mm256_and_pd(
            _mm256_cmp_pd(z, _mm256_set1_pd(memo.bands[k].z0), _CMP_GE_OQ),
            _mm256_cmp_pd(z, _mm256_set1_pd(memo.bands[k].z1), _CMP_LT_OQ));
        const int m = _mm256_movemask_pd(in);
        if (m == 0xf) {
          mat = memo.bands[k].material;
          mixed = false;
        } else if (m != 0 && (mixed || memo.bands[k].material != mat)) {
          mixed = true;
        }
      }
      if (mixed) continue;
      const Texture& tex = w.textures[static_cast<std::size_t>(mat)];
      if (memo.cached_material != mat) {
        memo.tex_column = tex.u_column(memo.u, tex.level_u(memo.du));
        memo.cached_material = mat;
      }
      // Texture level along v: level_for(dz_fp / texel), the binary exponent of x·√2.
      const __m256d dz_fp = _mm256_add_pd(dz_a, _mm256_mul_pd(_mm256_andnot_pd(sign, d), dz_b));
      const __m256d x = _mm256_mul_pd(_mm256_mul_pd(dz_fp, _mm256_set1_pd(tex.inv_v())), sqrt2);
      int lv = 0;
      if (!same_level(x, lv)) continue;
      if (memo.profile_material != mat || memo.profile_level != lv) {
        // This face's texture column at (u, level), the u half of each texel row's lookup done.
        const Texture::LevelView L = tex.level_view(memo.tex_column.lu, lv);
        memo.profile = tex_columns.size();
        tex_columns.resize(memo.profile + static_cast<std::size_t>(Texture::rows_at(lv)));
        tex.u_half_column(memo.tex_column, lv, tex_columns.data() + memo.profile);
        memo.profile_material = mat;
        memo.profile_level = lv;
        memo.profile_scale_v = L.scale_v;
        memo.profile_mask = L.mask_v;
      }
      const __m256d y = _mm256_sub_pd(
          _mm256_mul_pd(_mm256_mul_pd(z, _mm256_set1_pd(tex.inv_v())),
                        _mm256_set1_pd(memo.profile_scale_v)),
          half);
      __m256d fy;
      __m128i iy;
      if (!floor4(y, fy, iy)) continue;
      // The v half's rows down the texture column, and down the light-map column.
      const __m128i mask = _mm_set1_epi32(static_cast<int>(memo.profile_mask));
      _mm_store_si128(reinterpret_cast<__m128i*>(ty0 + g), _mm_and_si128(iy, mask));
      _mm_store_si128(reinterpret_cast<__m128i*>(ty1 + g),
                      _mm_and_si128(_mm_add_epi32(iy, _mm_set1_epi32(1)), mask));
      _mm_store_ps(tays + g, _mm256_cvtpd_ps(_mm256_sub_pd(y, fy)));
      __m128i ly0, ly1;
      __m128 lay;
      light_axis(z, light.v0, light.inv_sv, light.nv, ly0, ly1, lay);
      _mm_store_si128(reinterpret_cast<__m128i*>(ly0s + g), ly0);
      _mm_store_si128(reinterpret_cast<__m128i*>(ly1s + g), ly1);
      _mm_store_ps(lays + g, lay);
      profiles[g / 4] = memo.profile;
    }
    for (std::size_t g = 0; g < n; g += 4) {
      if (profiles[g / 4] == kScalar) {
        shade_side_run_scalar(w, v, rows, b, memo, weight, r + g, r + g + 4, out);
        continue;
      }
      const float* profile = tex_columns.data() + profiles[g / 4];
      const __m128i y0 = _mm_load_si128(reinterpret_cast<const __m128i*>(ty0 + g));
      const __m128i y1 = _mm_load_si128(reinterpret_cast<const __m128i*>(ty1 + g));
      __m128 top, bot;
      if (next4(y0, y1)) {  // no lane wraps: each lane's two texel rows side by side
        pairs4(profile, y0, top, bot);
      } else {
        top = gather4(profile, y0);
        bot = gather4(profile, y1);
      }
      const __m128 albedo = _mm_add_ps(top, _mm_mul_ps(_mm_load_ps(tays + g), _mm_sub_ps(bot, top)));
      // Irradiance: LightMap::sample_v down the face's light-map column, whose u half is done
      // once per column (light_column).
      const __m128i ly0 = _mm_load_si128(reinterpret_cast<const __m128i*>(ly0s + g));
      const __m128i ly1 = _mm_load_si128(reinterpret_cast<const __m128i*>(ly1s + g));
      __m128 l0, l1;
      if (next4(ly0, ly1)) {
        pairs4(light_column, ly0, l0, l1);
      } else {
        l0 = gather4(light_column, ly0);
        l1 = gather4(light_column, ly1);
      }
      const __m128 irr = _mm_add_ps(l0, _mm_mul_ps(_mm_load_ps(lays + g), _mm_sub_ps(l1, l0)));
      _mm_storeu_ps(out + r + g, _mm_mul_ps(wv, _mm_mul_ps(_mm_mul_ps(albedo, irr), inv_pi)));
    }
    r += n;
  }
  shade_side_run_scalar(w, v, rows, b, memo, weight, r, r1, out);
}
#endif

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
void shade_plane_rays(const World& w, const View& v, const SampleRay& s, const SampleRay* rows,
                      const double* t, HitKind kind, float weight, double dxn, double dyn,
                      std::size_t r0, std::size_t r1, float* out) {
  for (std::size_t r = r0; r < r1; ++r) {
    SampleRay sq = s;
    sq.dz = rows[r].dz;
    sq.inv_dz = rows[r].inv_dz;
    out[r] = shade_plane_ray(w, v, sq, t[r], kind, weight, dxn, dyn);
  }
}

// The parts of a floor or ceiling ray's texture footprint (shade_horizontal) that depend on its
// row only, computed once per view: ex = ax + |dtdy·d.x + bx|·dyn, ey likewise.
struct PlaneRows {
  const double* ax;    // |t·R.x|·dxn
  const double* ay;    // |t·R.y|·dxn
  const double* dtdy;  // t·cosφ / dz
  const double* bx;    // t·sinφ·F.x
  const double* by;    // t·sinφ·F.y
};

#ifdef STEREOMAP_SIM_AVX2

// Floor or ceiling rays (`kind`) [r0, r1) of one column (`s`: its ray; `t` and the row-only
// footprint parts `pr` per row), as shade_plane_ray, four at a time with the same operations in the same order. On a floor
// with patches of other materials, four rays in one material are shaded so too, others by the
// scalar code.
__attribute__((target("avx2"))) void shade_plane_run_avx2(
    const World& w, const View& v, SampleRay s, const SampleRay* rows, const double* t,
    const PlaneRows& pr, HitKind kind, float weight, double dxn, double dyn, std::size_t r0,
    std::size_t r1, float* out) {
  auto scalar_rays = [&](std::size_t from, std::size_t to) {
    shade_plane_rays(w, v, s, rows, t, kind, weight, dxn, dyn, from, to, out);
  };
  std::size_t r = r0;
  const bool ceiling = kind == HitKind::kCeiling;
  const bool patches = !ceiling && w.has_floor_patches();  // then each ray's floor material
  const Surface& S = ceiling ? w.ceiling : w.floor;
  int material = ceiling ? w.ceiling.material : w.floor_material(0.0, 0.0);
  const Texture* tex = &w.textures[static_cast<std::size_t>(material)];
  const LightMap& light = S.light;
  const float* texels = tex->level_view(0, 0).texels;  // every level's texels follow these
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m128 wv = _mm_set1_ps(weight), inv_pi = _mm_set1_ps(kInvPi);
  const __m128i one = _mm_set1_epi32(1);
  const World::EmitterGrid grid = w.emitter_grid();
  // The last rip-map level all four rays shared, and its numbers as vectors.
  int level_u = -1, level_v = -1;
  __m256d scale_u = _mm256_setzero_pd(), scale_v = scale_u;
  __m128i width = _mm_setzero_si128(), mv = width, offset = width;
  for (; r + 4 <= r1; r += 4) {
    const __m256d tv = _mm256_loadu_pd(t + r);
    const __m256d px = _mm256_add_pd(_mm256_set1_pd(s.r.o.x), _mm256_mul_pd(tv, _mm256_set1_pd(s.r.d.x)));
    const __m256d py = _mm256_add_pd(_mm256_set1_pd(s.r.o.y), _mm256_mul_pd(tv, _mm256_set1_pd(s.r.d.y)));
    // horizontal_footprint, its row-only parts from `pr`
    const __m256d dtdy = _mm256_loadu_pd(pr.dtdy + r);
    const __m256d ex = _mm256_add_pd(
        _mm256_loadu_pd(pr.ax + r),
        _mm256_mul_pd(_mm256_andnot_pd(sign, _mm256_add_pd(_mm256_mul_pd(dtdy, _mm256_set1_pd(s.r.d.x)),
                                                           _mm256_loadu_pd(pr.bx + r))),
                      _mm256_set1_pd(dyn)));
    const __m256d ey = _mm256_add_pd(
        _mm256_loadu_pd(pr.ay + r),
        _mm256_mul_pd(_mm256_andnot_pd(sign, _mm256_add_pd(_mm256_mul_pd(dtdy, _mm256_set1_pd(s.r.d.y)),
                                                           _mm256_loadu_pd(pr.by + r))),
                      _mm256_set1_pd(dyn)));
    const __m256d sqrt2 = _mm256_set1_pd(1.41421356);
    if (patches) {  // World::floor_material of each ray: four alike, or the scalar code
      alignas(32) double xs[4], ys[4];
      _mm256_store_pd(xs, px);
      _mm256_store_pd(ys, py);
      const int m = w.floor_material(xs[0], ys[0]);
      if (w.floor_material(xs[1], ys[1]) != m || w.floor_material(xs[2], ys[2]) != m ||
          w.floor_material(xs[3], ys[3]) != m) {
        scalar_rays(r, r + 4);
        continue;
      }
      if (m != material) {
        material = m;
        tex = &w.textures[static_cast<std::size_t>(material)];
        texels = tex->level_view(0, 0).texels;
        level_u = level_v = -1;  // the kept level's vectors were the other texture's
      }
    }
    // Each ray's rip-map level (they differ where the footprint crosses a power of two); mostly
    // the four share one, and the one before.
    const __m128i lu4 = levels4(_mm256_mul_pd(_mm256_mul_pd(ex, _mm256_set1_pd(tex->inv_u())), sqrt2));
    const __m128i lv4 = levels4(_mm256_mul_pd(_mm256_mul_pd(ey, _mm256_set1_pd(tex->inv_v())), sqrt2));
    int lu0 = 0, lv0 = 0;
    const bool one_level = all_same(lu4, lu0) && all_same(lv4, lv0);
    if (!one_level) {
      const Lanes4 lu = lanes4(lu4), lv = lanes4(lv4);
      Texture::LevelView L[4];
      for (int l = 0; l < 4; ++l) L[l] = tex->level_view(lu.k[l], lv.k[l]);
      scale_u = _mm256_setr_pd(L[0].scale_u, L[1].scale_u, L[2].scale_u, L[3].scale_u);
      scale_v = _mm256_setr_pd(L[0].scale_v, L[1].scale_v, L[2].scale_v, L[3].scale_v);
      auto lanes = [&](auto field) {
        return _mm_setr_epi32(static_cast<int>(field(L[0])), static_cast<int>(field(L[1])),
                              static_cast<int>(field(L[2])), static_cast<int>(field(L[3])));
      };
      width = lanes([](const Texture::LevelView& x) { return x.width; });
      mv = lanes([](const Texture::LevelView& x) { return x.mask_v; });
      offset = lanes([&](const Texture::LevelView& x) { return x.texels - texels; });
      level_u = level_v = -1;
    } else if (lu0 != level_u || lv0 != level_v) {
      const Texture::LevelView L = tex->level_view(lu0, lv0);
      scale_u = _mm256_set1_pd(L.scale_u);
      scale_v = _mm256_set1_pd(L.scale_v);
      width = _mm_set1_epi32(static_cast<int>(L.width));
      mv = _mm_set1_epi32(static_cast<int>(L.mask_v));
      offset = _mm_set1_epi32(static_cast<int>(L.texels - texels));
      level_u = lu0;
      level_v = lv0;
    }
    const __m256d half = _mm256_set1_pd(0.5);
    const __m256d xt = _mm256_sub_pd(_mm256_mul_pd(_mm256_mul_pd(px, _mm256_set1_pd(tex->inv_u())), scale_u), half);
    const __m256d yt = _mm256_sub_pd(_mm256_mul_pd(_mm256_mul_pd(py, _mm256_set1_pd(tex->inv_v())), scale_v), half);
    __m256d fxt, fyt;
    __m128i ixt, iyt;
    if (!floor4(xt, fxt, ixt) || !floor4(yt, fyt, iyt)) {
      scalar_rays(r, r + 4);
      continue;
    }
    const __m128i mu = _mm_sub_epi32(width, one);
    const __m128i x0 = _mm_and_si128(ixt, mu), x1 = _mm_and_si128(_mm_add_epi32(ixt, one), mu);
    const __m128i y0 = _mm_and_si128(iyt, mv), y1 = _mm_and_si128(_mm_add_epi32(iyt, one), mv);
    const __m128 albedo = bilinear4(
        texels, _mm_add_epi32(_mm_mullo_epi32(y0, width), offset),
        _mm_add_epi32(_mm_mullo_epi32(y1, width), offset), x0, x1,
        _mm256_cvtpd_ps(_mm256_sub_pd(xt, fxt)), _mm256_cvtpd_ps(_mm256_sub_pd(yt, fyt)));
    __m128i lx0, lx1, ly0, ly1;
    __m128 lax, lay;
    light_axis(px, light.u0, light.inv_su, light.nu, lx0, lx1, lax);
    light_axis(py, light.v0, light.inv_sv, light.nv, ly0, ly1, lay);
    const __m128i nu = _mm_set1_epi32(light.nu);
    const __m128 irr = bilinear4(light.lux.data(), _mm_mullo_epi32(ly0, nu), _mm_mullo_epi32(ly1, nu),
                                 lx0, lx1, lax, lay);
    __m128 value = _mm_mul_ps(_mm_mul_ps(albedo, irr), inv_pi);
    if (ceiling && grid.w > 0) {  // a light fixture's own luminance where a ray sees one
      // emitted()'s cell of each ray, the same arithmetic; only rays in occupied cells ask it.
      const __m256d cell = _mm256_set1_pd(grid.cell_mm);
      const __m256d fx = _mm256_floor_pd(_mm256_div_pd(_mm256_sub_pd(px, _mm256_set1_pd(grid.origin.x)), cell));
      const __m256d fy = _mm256_floor_pd(_mm256_div_pd(_mm256_sub_pd(py, _mm256_set1_pd(grid.origin.y)), cell));
      const __m256d zero = _mm256_setzero_pd();
      const __m256d inside = _mm256_and_pd(
          _mm256_and_pd(_mm256_cmp_pd(fx, zero, _CMP_GE_OQ), _mm256_cmp_pd(fy, zero, _CMP_GE_OQ)),
          _mm256_and_pd(_mm256_cmp_pd(fx, _mm256_set1_pd(grid.w), _CMP_LT_OQ),
                        _mm256_cmp_pd(fy, _mm256_set1_pd(grid.h), _CMP_LT_OQ)));
      if (int m = _mm256_movemask_pd(inside); m != 0) {
        const Lanes4 ix = lanes4(_mm256_cvttpd_epi32(fx)), iy = lanes4(_mm256_cvttpd_epi32(fy));
        alignas(32) double xs[4], ys[4];
        _mm256_store_pd(xs, px);
        _mm256_store_pd(ys, py);
        alignas(16) float e[4] = {0.0f, 0.0f, 0.0f, 0.0f};
        for (int l = 0; l < 4; ++l) {
          if (((m >> l) & 1) != 0 && w.emitter_in_cell(ix.k[l], iy.k[l])) {
            e[l] = w.emitted(xs[l], ys[l]);
          }
        }
        const __m128 ev = _mm_load_ps(e);
        value = _mm_blendv_ps(value, ev, _mm_cmpgt_ps(ev, _mm_setzero_ps()));
      }
    }
    _mm_storeu_ps(out + r, _mm_mul_ps(wv, value));
  }
  scalar_rays(r, r1);
}
#endif

// Floor or ceiling (`kind`) rays [r0, r1) of one column, weighted, into out[r0, r1).
void shade_plane_run(const World& w, const View& v, const SampleRay& s, const SampleRay* rows,
                     const double* t, const PlaneRows& pr, HitKind kind, float weight, double dxn,
                     double dyn, std::size_t r0, std::size_t r1, float* out, bool simd) {
#ifdef STEREOMAP_SIM_AVX2
  if (simd) {
    shade_plane_run_avx2(w, v, s, rows, t, pr, kind, weight, dxn, dyn, r0, r1, out);
    return;
  }
#endif
  (void)pr;
  (void)simd;
  shade_plane_rays(w, v, s, rows, t, kind, weight, dxn, dyn, r0, r1, out);
}

// Weighted radiance of rays [r0, r1) of one column of a level camera, which all hit the wall face
// of `memo` where `b` did, into out[r0, r1): the same values as shade_side ray by ray.
void shade_side_run(const World& w, const View& v, const SampleRay* rows, const double* dz,
                    const Best& b, SideInfo& memo, const float* light_column,
                    std::vector<float>& tex_columns, float weight, std::size_t r0, std::size_t r1,
                    float* out, bool simd) {
#ifdef STEREOMAP_SIM_AVX2
  if (simd) {
    shade_side_run_avx2(w, v, rows, dz, b, memo, light_column, tex_columns, weight, r0, r1, out);
    return;
  }
#endif
  (void)dz;
  (void)light_column;
  (void)tex_columns;
  (void)simd;
  shade_side_run_scalar(w, v, rows, b, memo, weight, r0, r1, out);
}

// The nearest hit of a level camera's ray among its column's crossings, sorted by entry into
// the footprint (which bounds the entry into the prism from below): once a footprint starts
// beyond the best hit so far, nothing later can win. `b` starts as the floor or ceiling hit.
// Returns the index of the winning crossing, or -1 when none beat `b`.
inline int nearest_in_column(const World& w, const View& v, const SampleRay& s,
                             const Renderer::ColumnHit* first, const Renderer::ColumnHit* last,
                             Best& b) {
  int best = -1;
  for (const Renderer::ColumnHit* h = first; h != last; ++h) {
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
void walk_column_scalar(const World& w, const View& v, SampleRay s, const Renderer::ColumnHit* first,
                        const Renderer::ColumnHit* last, const double* dz, const double* inv_dz,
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

#ifdef STEREOMAP_SIM_AVX2
// walk_column_scalar four rows at a time: World::enter and the comparisons of consider, lane by
// lane, to the bit. A lane that nearest_in_column would have stopped on can take no later crossing
// (each starts at or beyond its t_in > the lane's best t >= 0), so the four go on until all
// four would have stopped. `lists` holds the crossings' numbers as the walk needs them: four
// rising rays need only test those a rising ray can enter, four falling ones likewise (the others
// fail World::enter for them whatever their slope: hi < 0 <= lo). `start`
// rows are floor, ceiling or nothing (prism INT_MAX), their kinds also in `start_kind`.
__attribute__((target("avx2"))) void walk_column_avx2(
    const World& w, const View& v, SampleRay s, const Renderer::ColumnHit* first,
    const Renderer::ColumnHit* last, const Renderer::WalkLists& lists, const double* dz,
    const double* inv_dz, const Best* start, const double* start_t, const double* start_kind,
    std::size_t n, double* t, int* key) {
  const __m256d zero = _mm256_setzero_pd();
  std::size_t r = 0;
  for (; r + 4 <= n; r += 4) {
    const __m256d d = _mm256_loadu_pd(dz + r), id = _mm256_loadu_pd(inv_dz + r);
    const __m256d up = _mm256_cmp_pd(d, zero, _CMP_GT_OQ);
    const __m256d flat = _mm256_cmp_pd(d, zero, _CMP_EQ_OQ);  // level rays: none in the default rig
    const bool any_flat = _mm256_movemask_pd(flat) != 0;
    const __m256d down = _mm256_cmp_pd(d, zero, _CMP_LT_OQ);
    const int rising = _mm256_movemask_pd(up);
    const int falling = _mm256_movemask_pd(down);
    const Renderer::WalkCrossing* geo = lists.all;
    std::size_t count = lists.n_all;
    if (rising == 0xf) {
      geo = lists.up;
      count = lists.n_up;
    } else if (falling == 0xf) {
      geo = lists.down;
      count = lists.n_down;
    }
    __m256d bt = _mm256_loadu_pd(start_t + r);
    __m256d bprism = _mm256_set1_pd(INT_MAX);
    __m256d bidx = _mm256_set1_pd(-1.0);
    __m256d bside = zero;
    for (std::size_t k = 0; k < count; ++k) {
      const Renderer::WalkCrossing& g = geo[k];
      const __m256d t_in = _mm256_set1_pd(g.t_in);
      if (_mm256_movemask_pd(_mm256_cmp_pd(t_in, bt, _CMP_NGT_UQ)) == 0) break;
      const __m256d a = _mm256_mul_pd(_mm256_set1_pd(g.zb), id);
      const __m256d b = _mm256_mul_pd(_mm256_set1_pd(g.zt), id);
      const __m256d lo_z = _mm256_blendv_pd(b, a, up), hi_z = _mm256_blendv_pd(a, b, up);
      const __m256d t_out = _mm256_set1_pd(g.t_out);
      // max(x, y) is x > y ? x : y and min(x, y) is x < y ? x : y, so these are std::max(t_in,
      // lo_z), std::min(t_out, hi_z) and `if (lo < 0) lo = 0` to the bit, NaN and −0 included.
      __m256d lo = _mm256_max_pd(lo_z, t_in);
      __m256d hi = _mm256_min_pd(hi_z, t_out);
      if (any_flat) {
        lo = _mm256_blendv_pd(lo, t_in, flat);
        hi = _mm256_blendv_pd(hi, t_out, flat);
      }
      lo = _mm256_max_pd(zero, lo);
      __m256d ok = _mm256_cmp_pd(lo, hi, _CMP_LE_OQ);
      if (any_flat && (g.zb > 0.0 || g.zt < 0.0)) ok = _mm256_andnot_pd(flat, ok);  // h outside
      const __m256d pi = _mm256_set1_pd(g.prism);
      const __m256d better = _mm256_or_pd(
          _mm256_cmp_pd(lo, bt, _CMP_LT_OQ),
          _mm256_and_pd(_mm256_cmp_pd(lo, bt, _CMP_EQ_OQ), _mm256_cmp_pd(pi, bprism, _CMP_LT_OQ)));
      const __m256d take = _mm256_and_pd(ok, better);
      bt = _mm256_blendv_pd(bt, lo, take);
      bprism = _mm256_blendv_pd(bprism, pi, take);
      bidx = _mm256_blendv_pd(bidx, _mm256_set1_pd(g.index), take);
      bside = _mm256_blendv_pd(bside, _mm256_cmp_pd(lo, t_in, _CMP_EQ_OQ), take);
    }
    // World::enter's kind: the side where the entry is the footprint's, else top or bottom.
    const __m256d face = _mm256_blendv_pd(
        _mm256_blendv_pd(_mm256_set1_pd(static_cast<double>(HitKind::kBottom)),
                         _mm256_set1_pd(static_cast<double>(HitKind::kTop)), down),
        _mm256_set1_pd(static_cast<double>(HitKind::kSide)), bside);
    const __m256d kind = _mm256_blendv_pd(_mm256_loadu_pd(start_kind + r), face,
                                          _mm256_cmp_pd(bidx, zero, _CMP_GE_OQ));
    const __m256d k8 = _mm256_add_pd(_mm256_mul_pd(_mm256_add_pd(bidx, _mm256_set1_pd(1.0)),
                                                   _mm256_set1_pd(8.0)),
                                     kind);
    _mm256_storeu_pd(t + r, bt);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(key + r), _mm256_cvttpd_epi32(k8));
  }
  // Clear the upper halves before the scalar code: GCC 12 leaves them dirty on this tail call,
  // and the SSE code after it (the sensor model) then ran 4× slower on the machine measured.
  _mm256_zeroupper();
  walk_column_scalar(w, v, s, first, last, dz + r, inv_dz + r, start + r, n - r, t + r, key + r);
}
#endif

void walk_column(const World& w, const View& v, const SampleRay& s, const Renderer::ColumnHit* first,
                 const Renderer::ColumnHit* last, const Renderer::WalkLists& lists,
                 const double* dz, const double* inv_dz, const Best* start, const double* start_t,
                 const double* start_kind, std::size_t n, double* t, int* key, bool simd) {
#ifdef STEREOMAP_SIM_AVX2
  if (simd) {
    walk_column_avx2(w, v, s, first, last, lists, dz, inv_dz, start, start_t, start_kind, n, t,
                     key);
    return;
  }
#endif
  (void)lists;
  (void)start_t;
  (void)start_kind;
  (void)simd;
  walk_column_scalar(w, v, s, first, last, dz, inv_dz, start, n, t, key);
}

inline int bin_of(const View& v, double tan) {
  const double f = fast_floor((tan - v.tan_lo) * v.inv_bin);
  if (!(f >= 0.0)) return 0;
  return f >= v.nbins ? v.nbins - 1 : static_cast<int>(f);
}

#ifdef STEREOMAP_SIM_AVX2
// The kColumns path's last step for 2×2 rays per pixel, on blocks of 4×4 pixels: each pixel's
// four weighted rays (column-major in `sub`, `nrows` per ray column) added to it in row-walk
// order, ((p + r00) + r01) + r10) + r11 with r_kj sub-row k, sub-column j. Pixels past the
// last whole block are left to the caller.
__attribute__((target("avx2"))) void add_2x2_rays_avx2(const float* sub, std::size_t nrows,
                                                       int width, int height, Image<float>& out) {
  for (int x = 0; x + 4 <= width; x += 4) {
    for (int y = 0; y + 4 <= height; y += 4) {
      __m128 sums[4];
      for (int c = 0; c < 4; ++c) {  // pixel column x + c: its ray columns 2(x + c) and + 1
        const float* c0 = sub + static_cast<std::size_t>(2 * (x + c)) * nrows + 2 * static_cast<std::size_t>(y);
        const float* c1 = c0 + nrows;
        const __m256 a = _mm256_loadu_ps(c0), b = _mm256_loadu_ps(c1);  // sub-rows 2y .. 2y + 7
        // Even sub-rows (k = 0) and odd ones (k = 1) of each, in pixel-row order.
        const __m256i even = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
        const __m256 ae = _mm256_permutevar8x32_ps(a, even), be = _mm256_permutevar8x32_ps(b, even);
        // The pixels' present values (zero: the image is cleared before its view is traced).
        __m128 sum = _mm_setr_ps(out.row(y)[x + c], out.row(y + 1)[x + c], out.row(y + 2)[x + c],
                                 out.row(y + 3)[x + c]);
        sum = _mm_add_ps(sum, _mm256_castps256_ps128(ae));
        sum = _mm_add_ps(sum, _mm256_castps256_ps128(be));
        sum = _mm_add_ps(sum, _mm256_extractf128_ps(ae, 1));
        sum = _mm_add_ps(sum, _mm256_extractf128_ps(be, 1));
        sums[c] = sum;  // pixels (x + c, y .. y + 3)
      }
      _MM_TRANSPOSE4_PS(sums[0], sums[1], sums[2], sums[3]);
      for (int yy = 0; yy < 4; ++yy) _mm_storeu_ps(out.row(y + yy) + x, sums[yy]);
    }
  }
}
#endif

// The end of the run of equal keys that starts at keys[from], before n.
std::size_t run_end_scalar(const int* keys, std::size_t from, std::size_t n) {
  std::size_t e = from + 1;
  while (e < n && keys[e] == keys[from]) ++e;
  return e;
}
#ifdef STEREOMAP_SIM_AVX2
__attribute__((target("avx2"))) std::size_t run_end_avx2(const int* keys, std::size_t from,
                                                         std::size_t n) {
  const __m256i key = _mm256_set1_epi32(keys[from]);
  std::size_t e = from + 1;
  for (; e + 8 <= n; e += 8) {
    const __m256i k = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(keys + e));
    const auto same = static_cast<unsigned>(
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(k, key))));
    if (same != 0xffu) return e + static_cast<std::size_t>(std::countr_one(same));
  }
  _mm256_zeroupper();
  return run_end_scalar(keys, e - 1, n);  // keys[e - 1] is the run's key
}
#endif
inline std::size_t run_end(const int* keys, std::size_t from, std::size_t n, bool simd) {
#ifdef STEREOMAP_SIM_AVX2
  if (simd) return run_end_avx2(keys, from, n);
#endif
  (void)simd;
  return run_end_scalar(keys, from, n);
}

#ifdef STEREOMAP_SIM_AVX2
// 64-bit products of four lanes by a constant, modulo 2^64, from 32-bit multiplies.
__attribute__((target("avx2"))) inline __m256i mul64(__m256i a, std::uint64_t c) {
  const __m256i lo = _mm256_mul_epu32(a, _mm256_set1_epi64x(static_cast<std::int64_t>(c)));
  const __m256i m1 = _mm256_mul_epu32(a, _mm256_set1_epi64x(static_cast<std::int64_t>(c >> 32)));
  const __m256i m2 = _mm256_mul_epu32(_mm256_srli_epi64(a, 32),
                                      _mm256_set1_epi64x(static_cast<std::int64_t>(c)));
  return _mm256_add_epi64(lo, _mm256_slli_epi64(_mm256_add_epi64(m1, m2), 32));
}
// mix64 (rng.h) of four lanes.
__attribute__((target("avx2"))) inline __m256i mix64x4(__m256i z) {
  z = _mm256_add_epi64(z, _mm256_set1_epi64x(static_cast<std::int64_t>(0x9e3779b97f4a7c15ULL)));
  z = mul64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 30)), 0xbf58476d1ce4e5b9ULL);
  z = mul64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 27)), 0x94d049bb133111ebULL);
  return _mm256_xor_si256(z, _mm256_srli_epi64(z, 31));
}
// NormalTable::operator() of four 32-bit lanes.
__attribute__((target("avx2"))) inline __m128 normal4(const float* knots, __m128i bits) {
  const __m128i i = _mm_srli_epi32(bits, 20);
  const __m128 f = _mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(bits, _mm_set1_epi32(0xfffff))),
                              _mm_set1_ps(1.0f / 1048576.0f));
  __m128 t0, t1;
  pairs4(knots, i, t0, t1);  // knots i and i + 1 (i <= 4095, the table has 4097)
  return _mm_add_ps(t0, _mm_mul_ps(f, _mm_sub_ps(t1, t0)));
}
// The sensor model of Renderer::apply_sensor for pixels [0, x1) of one row, four at a time,
// with its operations in its order; returns where it stopped (the rest is left to the caller).
__attribute__((target("avx2"))) int sensor_row_avx2(const float* L, std::uint8_t* o, int x1,
                                                    std::uint64_t row_base, float k, float full,
                                                    float read, float dn_per_e, float black,
                                                    bool noisy, const float* knots) {
  constexpr std::uint64_t kStep = 0x9e3779b97f4a7c15ULL;
  const __m256i step4 = _mm256_set1_epi64x(static_cast<std::int64_t>(4 * kStep));
  __m256i counter = _mm256_setr_epi64x(static_cast<std::int64_t>(row_base),
                                       static_cast<std::int64_t>(row_base + kStep),
                                       static_cast<std::int64_t>(row_base + 2 * kStep),
                                       static_cast<std::int64_t>(row_base + 3 * kStep));
  const __m128 zero = _mm_setzero_ps(), fullv = _mm_set1_ps(full);
  // In chunks: first the hashes (long chains of multiplies, independent of each other), then the
  // rest, so that the CPU overlaps many pixels' chains instead of a few.
  alignas(16) std::uint32_t lo[64], hi[64];
  int x = 0;
  while (x + 4 <= x1) {
    const int n = std::min(64, (x1 - x) & ~3);
    if (noisy) {
      for (int i = 0; i < n; i += 4) {
        // Low words of the four hashes in the lower half, high words in the upper.
        const __m256i bits = _mm256_permutevar8x32_epi32(mix64x4(counter),
                                                         _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7));
        _mm_store_si128(reinterpret_cast<__m128i*>(lo + i), _mm256_castsi256_si128(bits));
        _mm_store_si128(reinterpret_cast<__m128i*>(hi + i), _mm256_extracti128_si256(bits, 1));
        counter = _mm256_add_epi64(counter, step4);
      }
    }
    for (int i = 0; i < n; i += 4) {
      __m128 e = _mm_mul_ps(_mm_loadu_ps(L + x + i), _mm_set1_ps(k));
      if (noisy) {
        const __m128i shot = _mm_load_si128(reinterpret_cast<const __m128i*>(lo + i));
        const __m128i readout = _mm_load_si128(reinterpret_cast<const __m128i*>(hi + i));
        e = _mm_add_ps(e, _mm_mul_ps(_mm_sqrt_ps(e), normal4(knots, shot)));
        e = _mm_blendv_ps(e, fullv, _mm_cmplt_ps(fullv, e));  // std::clamp(e, 0, full)
        e = _mm_blendv_ps(e, zero, _mm_cmplt_ps(e, zero));
        e = _mm_add_ps(e, _mm_mul_ps(_mm_set1_ps(read), normal4(knots, readout)));
      } else {
        e = _mm_blendv_ps(e, fullv, _mm_cmplt_ps(fullv, e));  // std::min(e, full)
      }
      __m128 dn = _mm_add_ps(_mm_set1_ps(black), _mm_mul_ps(_mm_set1_ps(dn_per_e), e));
      const __m128 top = _mm_set1_ps(255.0f);
      dn = _mm_blendv_ps(dn, top, _mm_cmplt_ps(top, dn));
      dn = _mm_blendv_ps(dn, zero, _mm_cmplt_ps(dn, zero));
      const __m128i q = _mm_cvttps_epi32(_mm_add_ps(dn, _mm_set1_ps(0.5f)));
      const __m128i q8 = _mm_packus_epi16(_mm_packus_epi32(q, q), _mm_setzero_si128());
      const int packed = _mm_cvtsi128_si32(q8);
      std::memcpy(o + x + i, &packed, 4);
    }
    x += n;
  }
  return x;
}
#endif

#ifdef STEREOMAP_SIM_AVX2
// The truth pass's output for one column `x` (rows [0, n) of the walk: t and key per row), four
// rows at a time, as Renderer::trace's emit writes it: disparity fb / t, depth t, and the hit's
// kind, floor-plan point and whether its prism is an obstacle (all zero where nothing is hit).
// Returns the rows done; the rest are the caller's.
__attribute__((target("avx2"))) std::size_t emit_truth_avx2(
    const World& w, const Ray2& ray, const Renderer::ColumnHit* first, const double* t,
    const int* key, std::size_t n, double fb, int x, int width, Image<float>& disparity,
    Image<float>* depth, PixelHit* hits) {
  if (n < 4) return 0;  // before any 256-bit work: GCC's exit on this path has no vzeroupper
  std::size_t r = 0;
  for (; r + 4 <= n; r += 4) {
    const __m256d tv = _mm256_loadu_pd(t + r);
    const __m128i keys = _mm_loadu_si128(reinterpret_cast<const __m128i*>(key + r));
    const __m128i kinds = _mm_and_si128(keys, _mm_set1_epi32(7));
    const __m128 none = _mm_castsi128_ps(_mm_cmpeq_epi32(kinds, _mm_setzero_si128()));
    const __m128 zero = _mm_setzero_ps();
    alignas(16) float disp[4], dep[4], xs[4], ys[4];
    _mm_store_ps(disp, _mm_blendv_ps(_mm256_cvtpd_ps(_mm256_div_pd(_mm256_set1_pd(fb), tv)), zero, none));
    _mm_store_ps(dep, _mm_blendv_ps(_mm256_cvtpd_ps(tv), zero, none));
    _mm_store_ps(xs, _mm_blendv_ps(_mm256_cvtpd_ps(_mm256_add_pd(
                                       _mm256_set1_pd(ray.o.x), _mm256_mul_pd(tv, _mm256_set1_pd(ray.d.x)))),
                                   zero, none));
    _mm_store_ps(ys, _mm_blendv_ps(_mm256_cvtpd_ps(_mm256_add_pd(
                                       _mm256_set1_pd(ray.o.y), _mm256_mul_pd(tv, _mm256_set1_pd(ray.d.y)))),
                                   zero, none));
    for (int l = 0; l < 4; ++l) {
      const std::size_t y = r + static_cast<std::size_t>(l);
      const int k = key_crossing(key[y]);
      disparity.row(static_cast<int>(y))[x] = disp[l];
      if (depth != nullptr) depth->row(static_cast<int>(y))[x] = dep[l];
      if (hits != nullptr) {
        PixelHit& ph = hits[y * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
        ph.kind = key_kind(key[y]);
        ph.x_mm = xs[l];
        ph.y_mm = ys[l];
        ph.in_map = k >= 0 && w.prisms[static_cast<std::size_t>(first[k].prism)].in_map;
      }
    }
  }
  return r;
}
#endif

}  // namespace

Status validate(const RenderOptions& o, const CameraRig& c) {
  if (o.path == RenderPath::kColumns && c.tilt_deg != 0.0) {
    return Status::error("render.path = columns: needs a level camera (camera.tilt_deg = 0)");
  }
  return Status::ok();
}

Expected<Renderer> Renderer::create(std::shared_ptr<const World> world, const CameraRig& camera,
                                    const RenderOptions& options) {
  if (!world) return Status::error("renderer: no world");
  STEREOMAP_RETURN_IF_ERROR(validate(options, camera));
  Renderer r;
  r.world_ = std::move(world);
  r.camera_ = camera;
  r.options_ = options;
#ifdef STEREOMAP_SIM_AVX2
  r.simd_ = options.vectorise && __builtin_cpu_supports("avx2");
#endif
  r.path_ = options.path == RenderPath::kAuto
                ? (camera.tilt_deg == 0.0 ? RenderPath::kColumns : RenderPath::kPerSample)
                : options.path;
  const StereoRig rig = camera.rig();
  r.fx_ = rig.intrinsics.fx;
  r.fy_ = rig.intrinsics.fy;
  r.cx_ = rig.intrinsics.cx;
  r.cy_ = rig.intrinsics.cy;
  const int n = camera.supersample;
  // Sub-pixel k of pixel x sits at x − 1/2 + (k + 1/2)/n: n×n evenly spread rays per pixel.
  for (int x = 0; x < camera.width; ++x) {
    for (int k = 0; k < n; ++k) {
      r.sub_x_.push_back((x - 0.5 + (k + 0.5) / n - r.cx_) / r.fx_);
      r.pixel_of_sub_x_.push_back(x);
    }
    r.identity_x_.push_back(x);
    r.centre_x_.push_back((x - r.cx_) / r.fx_);
  }
  for (int y = 0; y < camera.height; ++y) {
    for (int k = 0; k < n; ++k) {
      r.sub_y_.push_back((y - 0.5 + (k + 0.5) / n - r.cy_) / r.fy_);
      r.pixel_of_sub_y_.push_back(y);
    }
    r.identity_y_.push_back(y);
    r.centre_y_.push_back((y - r.cy_) / r.fy_);
  }
  return r;
}

void Renderer::setup_view(View& v, Point2 origin) const {
  const World& w = *world_;
  v.o = origin;
  v.h = camera_.mount_height_mm;
  const double tilt = deg_to_rad(camera_.tilt_deg);
  v.cphi = std::cos(tilt);
  v.sphi = std::sin(tilt);
  // The range of lateral/forward ratios of all rays: at the extreme xn and forward components.
  const double xlo = std::min(sub_x_.front(), centre_x_.front());
  const double xhi = std::max(sub_x_.back(), centre_x_.back());
  const double ylo = std::min(sub_y_.front(), centre_y_.front());
  const double yhi = std::max(sub_y_.back(), centre_y_.back());
  const double f1 = v.cphi + ylo * v.sphi, f2 = v.cphi + yhi * v.sphi;
  const double t1 = std::min({xlo / f1, xlo / f2}), t2 = std::max({xhi / f1, xhi / f2});
  const double margin = 1e-6 * (1.0 + std::max(std::abs(t1), std::abs(t2)));
  v.tan_lo = t1 - margin;
  const double tan_hi = t2 + margin;
  v.nbins = static_cast<int>(sub_x_.size());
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

void Renderer::trace(const View& v, const std::vector<double>& xs, const std::vector<double>& ys,
                     TraceMode mode, Image<float>* radiance, Image<float>* disparity,
                     Image<float>* depth, std::vector<PixelHit>* hits) {
  const World& w = *world_;
  const int n = mode == TraceMode::kShade ? camera_.supersample : 1;
  // The footprint used for texture filtering is the spacing of the sub-pixel rays.
  const double dxn = 1.0 / (fx_ * camera_.supersample);
  const double dyn = 1.0 / (fy_ * camera_.supersample);
  const float weight = 1.0f / static_cast<float>(n * n);
  const double fb = fx_ * camera_.baseline_mm;
  const int width = camera_.width;

  // Pixel of each ray, looked up: an integer division per ray would cost as much as shading.
  const std::vector<int>& px = n == 1 ? identity_x_ : pixel_of_sub_x_;
  const std::vector<int>& py = n == 1 ? identity_y_ : pixel_of_sub_y_;
  auto emit = [&](std::size_t ci, std::size_t ri, const SampleRay& s, const Best& b) {
    const int x = px[ci], y = py[ri];
    if (mode == TraceMode::kShade) {
      radiance->row(y)[x] += weight * shade(w, v, s, b, dxn, dyn);
      return;
    }
    const bool hit = b.kind != HitKind::kNone;
    disparity->row(y)[x] = hit ? static_cast<float>(fb / b.t) : 0.0f;
    if (depth != nullptr) depth->row(y)[x] = hit ? static_cast<float>(b.t) : 0.0f;
    if (hits != nullptr) {
      PixelHit& ph = (*hits)[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                             static_cast<std::size_t>(x)];
      ph.kind = b.kind;
      ph.x_mm = static_cast<float>(s.r.o.x + b.t * s.r.d.x);
      ph.y_mm = static_cast<float>(s.r.o.y + b.t * s.r.d.y);
      ph.in_map = b.prism != INT_MAX && w.prisms[static_cast<std::size_t>(b.prism)].in_map;
      if (!hit) ph.x_mm = ph.y_mm = 0.0f;
    }
  };

  if (path_ == RenderPath::kColumns) {
    // Pass 1: each column's 2D ray crosses the floor plan once; keep its crossings sorted by
    // entry. Pass 2 walks the rays, each testing only its column's list.
    column_start_.assign(xs.size() + 1, 0);
    column_hits_.clear();
    for (std::size_t ci = 0; ci < xs.size(); ++ci) {
      const double xn = xs[ci];
      const SampleRay s0 = make_ray(v, xn, 0.0);
      const int bin = bin_of(v, xn / s0.fwd);
      const std::size_t first = column_hits_.size();
      for (int k = v.bin_start[static_cast<std::size_t>(bin)];
           k < v.bin_start[static_cast<std::size_t>(bin) + 1]; ++k) {
        const int pi = v.bin_items[static_cast<std::size_t>(k)];
        const FootprintCrossing c = w.cross(w.prisms[static_cast<std::size_t>(pi)], s0.r);
        if (c.hit) column_hits_.push_back({c, pi});
      }
      std::sort(column_hits_.begin() + static_cast<std::ptrdiff_t>(first), column_hits_.end(),
                [](const ColumnHit& a, const ColumnHit& b) {
                  return a.c.t_in < b.c.t_in || (a.c.t_in == b.c.t_in && a.prism < b.prism);
                });
      column_start_[ci + 1] = static_cast<int>(column_hits_.size());
    }
    // What the vectorised walk needs of each crossing, in one place: per column all of them,
    // then those a rising ray can enter (top at or above the camera), then those a falling one
    // can (bottom at or below it), each in the column's order.
    walk_crossings_.clear();
    walk_start_.assign(3 * xs.size() + 1, 0);
    for (std::size_t ci = 0; ci < xs.size(); ++ci) {
      const auto k0 = static_cast<std::size_t>(column_start_[ci]);
      const auto k1 = static_cast<std::size_t>(column_start_[ci + 1]);
      for (int list = 0; list < 3; ++list) {
        for (std::size_t k = k0; k < k1; ++k) {
          const ColumnHit& h = column_hits_[k];
          const Prism& p = w.prisms[static_cast<std::size_t>(h.prism)];
          const double zb = p.z_bottom - v.h, zt = p.z_top - v.h;
          if ((list == 1 && zt < 0.0) || (list == 2 && zb > 0.0)) continue;
          walk_crossings_.push_back({h.c.t_in, h.c.t_out, zb, zt, static_cast<double>(h.prism),
                                     static_cast<double>(k - k0)});
        }
        walk_start_[3 * ci + static_cast<std::size_t>(list) + 1] = walk_crossings_.size();
      }
    }
    memos_.resize(column_hits_.size());  // each column marks its own as not ready
    // For a level camera a ray's 2D part depends on its column only and its slope on its row
    // only: build each once. (make_ray gives these same values: fwd is exactly 1.)
    column_rays_.resize(xs.size());
    for (std::size_t ci = 0; ci < xs.size(); ++ci) column_rays_[ci] = make_ray(v, xs[ci], 0.0).r;
    row_rays_.resize(ys.size());
    row_best_.resize(ys.size());
    row_dz_.resize(ys.size());
    row_t_.resize(ys.size());
    row_inv_dz_.resize(ys.size());
    row_kind_.resize(ys.size());
    for (std::size_t ri = 0; ri < ys.size(); ++ri) {
      row_rays_[ri] = make_ray(v, 0.0, ys[ri]);
      row_dz_[ri] = row_rays_[ri].dz;
      row_best_[ri] = Best{};
      floor_or_ceiling(w, v, row_rays_[ri], row_best_[ri]);
      row_t_[ri] = row_best_[ri].t;
      row_inv_dz_[ri] = row_rays_[ri].inv_dz;
      row_kind_[ri] = static_cast<double>(row_best_[ri].kind);
    }
    const std::size_t nrows = ys.size();
    run_t_.resize(nrows);
    run_keys_.resize(nrows);
    // One column's walk: each row's t and key, then its Best.
    auto walk = [&](std::size_t ci, const SampleRay& s) {
      const auto c0 = static_cast<std::size_t>(column_start_[ci]);
      const auto c1 = static_cast<std::size_t>(column_start_[ci + 1]);
      const std::size_t* at = walk_start_.data() + 3 * ci;
      const WalkCrossing* geo = walk_crossings_.data();
      const WalkLists lists{geo + at[0], at[1] - at[0], geo + at[1], at[2] - at[1],
                            geo + at[2], at[3] - at[2]};
      walk_column(w, v, s, column_hits_.data() + c0, column_hits_.data() + c1, lists,
                  row_dz_.data(), row_inv_dz_.data(),
                  row_best_.data(), row_t_.data(), row_kind_.data(), nrows, run_t_.data(),
                  run_keys_.data(), simd_);
    };
    auto hit_of = [&](std::size_t ci, std::size_t ri) {
      const int k = key_crossing(run_keys_[ri]);
      if (k < 0) return row_best_[ri];
      const ColumnHit& h = column_hits_[static_cast<std::size_t>(column_start_[ci] + k)];
      return Best{run_t_[ri], key_kind(run_keys_[ri]), h.prism, h.c.edge};
    };
    if (mode == TraceMode::kTruth) {
      for (std::size_t ci = 0; ci < xs.size(); ++ci) {
        SampleRay s;
        s.r = column_rays_[ci];
        walk(ci, s);
        std::size_t ri = 0;
#ifdef STEREOMAP_SIM_AVX2
        if (simd_) {
          ri = emit_truth_avx2(w, s.r, column_hits_.data() + column_start_[ci], run_t_.data(),
                               run_keys_.data(), nrows, fb, px[ci], width, *disparity, depth,
                               hits != nullptr ? hits->data() : nullptr);
        }
#endif
        for (; ri < nrows; ++ri) emit(ci, ri, s, hit_of(ci, ri));
      }
      return;
    }
    // Shading runs down each column, so a face's height-independent part (its memo) serves a
    // whole run of rows. Each ray's weighted radiance goes to `sub_` (column-major) and is then
    // added into its pixel in the order a row-by-row walk would take, so the sums are the same
    // bit for bit as every other path's.
    sub_.resize(xs.size() * nrows);
    // Floor and ceiling rows: the row-only parts of their footprints (as shade_horizontal
    // computes them).
    for (std::vector<double>* a : {&row_ax_, &row_ay_, &row_dtdy_, &row_bx_, &row_by_}) {
      a->resize(nrows);
    }
    for (std::size_t ri = 0; ri < nrows; ++ri) {
      const double t = row_t_[ri];
      row_ax_[ri] = std::abs(t * v.R.x) * dxn;
      row_ay_[ri] = std::abs(t * v.R.y) * dxn;
      row_dtdy_[ri] = t * v.cphi * row_inv_dz_[ri];
      row_bx_[ri] = t * v.sphi * v.F.x;
      row_by_[ri] = t * v.sphi * v.F.y;
    }
    const PlaneRows plane_rows{row_ax_.data(), row_ay_.data(), row_dtdy_.data(), row_bx_.data(),
                               row_by_.data()};
    for (std::size_t ci = 0; ci < xs.size(); ++ci) {
      SideInfo* memos = memos_.data() + column_start_[ci];
      for (int k = column_start_[ci]; k < column_start_[ci + 1]; ++k) {
        memos_[static_cast<std::size_t>(k)].ready = false;
      }
      light_columns_.clear();
      tex_columns_.clear();
      float* out = sub_.data() + ci * nrows;
      SampleRay s;
      s.r = column_rays_[ci];
      // Walk first, then shade each run of rays that hit one face (or the floor, or the
      // ceiling) in one go.
      walk(ci, s);
      for (std::size_t ri = 0; ri < nrows;) {
        const int key = run_keys_[ri];
        const std::size_t end = run_end(run_keys_.data(), ri, nrows, simd_);
        const Best b = hit_of(ci, ri);
        const SampleRay& row = row_rays_[ri];
        s.fwd = row.fwd;
        s.dz = row.dz;
        s.inv_dz = row.inv_dz;
        if (b.kind == HitKind::kSide) {  // then its crossing is >= 0: only prisms have sides
          SideInfo& memo = memos[key_crossing(key)];
          if (!memo.ready) {
            memo = side_info(w, v, s, b, dxn, dyn);
            if (simd_) {  // the light map's column at this u, for the vectorised runs
              const LightMap& lm = memo.surface->light;
              memo.light_column = light_columns_.size();
              for (int iy = 0; iy < lm.nv; ++iy) light_columns_.push_back(lm.u_half(memo.light, iy));
            }
          }
          shade_side_run(w, v, row_rays_.data(), row_dz_.data(), b, memo,
                         light_columns_.data() + memo.light_column, tex_columns_, weight, ri, end,
                         out, simd_);
          ri = end;
          continue;
        }
        if (b.kind == HitKind::kFloor || b.kind == HitKind::kCeiling) {
          shade_plane_run(w, v, s, row_rays_.data(), row_t_.data(), plane_rows, b.kind, weight,
                          dxn, dyn, ri, end, out, simd_);
          ri = end;
          continue;
        }
        for (; ri < end; ++ri) {  // box tops and undersides: t changes down the run
          const SampleRay& rr = row_rays_[ri];
          s.fwd = rr.fwd;
          s.dz = rr.dz;
          s.inv_dz = rr.inv_dz;
          out[ri] = weight * shade(w, v, s, hit_of(ci, ri), dxn, dyn);
        }
      }
    }
    // Each pixel's sum in row-walk order: its rays row by row, each row left to right.
    const auto nn = static_cast<std::size_t>(n);
    int done_x = 0, done_y = 0;  // the vectorised part: pixels [0, done_x) × [0, done_y)
#ifdef STEREOMAP_SIM_AVX2
    if (simd_ && n == 2) {
      add_2x2_rays_avx2(sub_.data(), nrows, width, camera_.height, *radiance);
      done_x = width & ~3;
      done_y = camera_.height & ~3;
    }
#endif
    for (int x = 0; x < width; ++x) {
      const float* cols = sub_.data() + static_cast<std::size_t>(x) * nn * nrows;
      for (int y = x < done_x ? done_y : 0; y < camera_.height; ++y) {
        float sum = radiance->row(y)[x];
        const std::size_t r = static_cast<std::size_t>(y) * nn;
        for (std::size_t k = 0; k < nn; ++k) {
          for (std::size_t j = 0; j < nn; ++j) sum += cols[j * nrows + r + k];
        }
        radiance->row(y)[x] = sum;
      }
    }
    return;
  }

  const bool brute = path_ == RenderPath::kBruteForce;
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

void Renderer::apply_sensor(const Image<float>& radiance, double exposure_ms, double gain,
                            std::uint64_t seed, RngStream stream, std::int64_t frame,
                            Image<std::uint8_t>& out) const {
  const Sensor& sn = camera_.sensor;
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
    int x = 0;
#ifdef STEREOMAP_SIM_AVX2
    if (simd_) {
      x = sensor_row_avx2(L, o, w, row_base, k, full, read, dn_per_e, black, noisy,
                          normal_.knots());
    }
#endif
    for (; x < w; ++x) {
      float e = L[x] * k;  // mean photo-electrons
      if (noisy) {
        const std::uint64_t bits = mix64(row_base + static_cast<std::uint64_t>(x) * 0x9e3779b97f4a7c15ULL);
        // Shot noise: Poisson, here Gaussian with variance equal to the mean (the mean is tens
        // of electrons at least wherever it matters); then the well clips; then read noise.
        e += std::sqrt(e) * normal_(static_cast<std::uint32_t>(bits));
        e = std::clamp(e, 0.0f, full);
        e += read * normal_(static_cast<std::uint32_t>(bits >> 32));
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
  left_.F = right_.F = F;
  left_.R = right_.R = R;
  const Point2 lo{cam.x_mm, cam.y_mm};
  const Point2 ro = lo + camera_.baseline_mm * R;
  setup_view(left_, lo);
  setup_view(right_, ro);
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
  trace(left_, sub_x_, sub_y_, TraceMode::kShade, &out.left_radiance,
        nullptr, nullptr, nullptr);
  trace(right_, sub_x_, sub_y_, TraceMode::kShade, &out.right_radiance,
        nullptr, nullptr, nullptr);
  trace(left_, centre_x_, centre_y_, TraceMode::kTruth, nullptr,
        &out.disparity, &out.depth_mm, &out.left_hits);
  if (options_.right_truth == RightTruth::kOn) {
    if (out.right_disparity.width() != W || out.right_disparity.height() != H) {
      out.right_disparity.resize(W, H);
    }
    trace(right_, centre_x_, centre_y_, TraceMode::kTruth, nullptr,
          &out.right_disparity, nullptr, nullptr);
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
  apply_sensor(out.left_radiance, t_ms, gain, seed, RngStream::kLeftNoise, frame, out.left);
  apply_sensor(out.right_radiance, t_ms, gain, seed, RngStream::kRightNoise, frame, out.right);
}

}  // namespace stereomap::sim
