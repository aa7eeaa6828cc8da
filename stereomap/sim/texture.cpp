#include "stereomap/sim/texture.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "stereomap/sim/rng.h"

namespace stereomap::sim {

namespace {

constexpr double kTwoPi = 6.283185307179586;

std::uint64_t material_seed(const Material& m) {
  if (m.seed != 0) return m.seed;
  // FNV-1a of the name: stable across runs and platforms, unlike std::hash.
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : m.name) h = (h ^ ch) * 1099511628211ULL;
  return h;
}

// Uniform in [-1, 1] at lattice point (i, j) of octave `octave`.
double lattice(std::uint64_t seed, int octave, std::int64_t i, std::int64_t j) {
  const std::uint64_t h =
      counter_hash(seed, static_cast<std::uint64_t>(RngStream::kTexture) + 16u * static_cast<unsigned>(octave),
                   static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j));
  return 2.0 * to_unit(h) - 1.0;
}

// Value noise over the tile with `cu`×`cv` lattice cells, so it wraps seamlessly; (x, y) in
// tile units [0, 1). Smooth (C1) interpolation between lattice values in [-1, 1].
double periodic_noise(double x, double y, int cu, int cv, std::uint64_t seed, int octave) {
  cu = std::max(cu, 1);
  cv = std::max(cv, 1);
  const double X = x * cu, Y = y * cv;
  const double fx = std::floor(X), fy = std::floor(Y);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const double tx = X - fx, ty = Y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  auto at = [&](std::int64_t a, std::int64_t b) {
    return lattice(seed, octave, ((a % cu) + cu) % cu, ((b % cv) + cv) % cv);
  };
  const double v00 = at(i, j), v10 = at(i + 1, j), v01 = at(i, j + 1), v11 = at(i + 1, j + 1);
  const double a = v00 + sx * (v10 - v00), b = v01 + sx * (v11 - v01);
  return a + sy * (b - a);
}

int cells(double tile_mm, double feature_mm) {
  return std::max(1, static_cast<int>(std::lround(tile_mm / std::max(feature_mm, 1e-3))));
}

// A tile length close to `target_mm` holding a whole number of `period_mm` (>= 1).
double fit_tile(double period_mm, double target_mm) {
  return period_mm * std::max(1.0, std::round(target_mm / period_mm));
}

double frac(double x) { return x - std::floor(x); }

struct Pattern {
  double tile_u = 1024, tile_v = 1024;
  // Relative albedo deviation at (u, v) mm within the tile; the caller scales by albedo.
  std::function<double(double u, double v)> value;
};

// Each kind's feature scale (mm) and contrast, for a material that gives none (0).
struct KindDefaults {
  double scale_mm;
  double contrast;
};

KindDefaults defaults_of(MaterialKind kind) {
  switch (kind) {
    case MaterialKind::kPaint: return {40.0, 0.03};
    case MaterialKind::kBaseboard: return {20.0, 0.04};
    case MaterialKind::kCarpet: return {152.0, 0.35};
    case MaterialKind::kWood: return {90.0, 0.25};  // plank width (along v)
    case MaterialKind::kPoster: return {60.0, 0.9};
    case MaterialKind::kBrick: return {215.0, 0.3};  // brick + joint along u
    case MaterialKind::kTile: return {305.0, 0.2};
    case MaterialKind::kFabric: return {3.0, 0.12};  // thread pitch
    case MaterialKind::kCeilingTile: return {610.0, 0.15};
  }
  return {40.0, 0.03};
}

// Makes the pattern's tile T × T mm; returns T.
double square_tile(Pattern& p, double T) {
  p.tile_u = p.tile_v = T;
  return T;
}

Pattern make_pattern(const Material& m) {
  const std::uint64_t seed = material_seed(m);
  const double A = m.albedo;
  const KindDefaults defaults = defaults_of(m.kind);
  const double s = m.scale_mm > 0 ? m.scale_mm : defaults.scale_mm;
  const double c = m.contrast > 0 ? m.contrast : defaults.contrast;
  Pattern p;
  auto N = [seed](double u, double v, double tu, double tv, double feature, int octave) {
    return periodic_noise(u / tu, v / tv, cells(tu, feature), cells(tv, feature), seed, octave);
  };
  switch (m.kind) {
    case MaterialKind::kPaint: {
      const double T = square_tile(p, std::max(1024.0, 8 * s));
      p.value = [=](double u, double v) {
        const double n = 0.5 * N(u, v, T, T, s / 4, 0) + 0.3 * N(u, v, T, T, s, 1) +
                         0.2 * N(u, v, T, T, 4 * s, 2);
        return A * (1 + c * n);
      };
      break;
    }
    case MaterialKind::kBaseboard: {
      const double T = square_tile(p, std::max(1024.0, 8 * s));
      p.value = [=](double u, double v) {
        return A * (1 + c * (0.6 * N(u, v, T, T, s, 0) + 0.4 * N(u, v, T, T, 4 * s, 1)));
      };
      break;
    }
    case MaterialKind::kCarpet: {
      const double T = square_tile(p, fit_tile(s, 1024));
      p.value = [=](double u, double v) {
        // A diamond motif with a dot at its centre, over fibre-scale and blotch noise.
        const double fx = frac(u / s) - 0.5, fy = frac(v / s) - 0.5;
        const double d = std::abs(fx) + std::abs(fy);
        const double motif = std::tanh(3.0 * std::cos(kTwoPi * 2.0 * d)) +
                             (fx * fx + fy * fy < 0.004 ? 1.5 : 0.0);
        const double fibre = N(u, v, T, T, 3.0, 0);
        const double blotch = N(u, v, T, T, 40.0, 1);
        return A * (1 + c * (0.55 * motif + 0.3 * fibre + 0.15 * blotch));
      };
      break;
    }
    case MaterialKind::kWood: {
      p.tile_u = 1024;
      p.tile_v = fit_tile(s, 1024);
      const double Tu = p.tile_u, Tv = p.tile_v;
      const auto planks = static_cast<std::int64_t>(std::lround(Tv / s));
      p.value = [=](double u, double v) {
        const auto row = static_cast<std::int64_t>(std::floor(v / s)) % planks;
        const double tone = 2.0 * to_unit(counter_hash(seed, 99, static_cast<std::uint64_t>(row), 0)) - 1.0;
        const double within = v - std::floor(v / s) * s;
        if (within < 1.5) return A * 0.55;  // the seam between planks
        const double warp = N(u, v, Tu, Tv, 120.0, 0);
        const double grain = std::sin(kTwoPi * (within / 3.5 + 2.0 * warp));
        return A * (1 + c * (0.35 * tone + 0.45 * grain + 0.2 * N(u, v, Tu, Tv, 8.0, 1)));
      };
      break;
    }
    case MaterialKind::kPoster: {
      const double T = square_tile(p, fit_tile(s, 1024));
      const auto n = static_cast<std::uint64_t>(std::lround(T / s));
      p.value = [=](double u, double v) {
        const auto i = static_cast<std::uint64_t>(std::floor(u / s)) % n;
        const auto j = static_cast<std::uint64_t>(std::floor(v / s)) % n;
        const std::uint64_t h = counter_hash(seed, 77, i, j);
        double r = 2.0 * to_unit(h) - 1.0;
        // Some blocks carry "text": dark strokes 4 mm thick every 10 mm.
        if ((h & 3u) == 0u) {
          const double w = v - std::floor(v / 10.0) * 10.0;
          r = w < 4.0 ? -1.0 : 0.8;
        }
        return A * (1 + c * r);
      };
      break;
    }
    case MaterialKind::kBrick: {
      const double h = s * 65.0 / 215.0, joint = s * 10.0 / 215.0;
      p.tile_u = fit_tile(s, 1024);
      p.tile_v = h * 2.0 * std::max(1.0, std::round(1024 / (2 * h)));
      const double Tu = p.tile_u, Tv = p.tile_v;
      const auto nb = static_cast<std::int64_t>(std::lround(Tu / s));
      p.value = [=](double u, double v) {
        const double row_f = std::floor(v / h);
        const double uu = u + (static_cast<std::int64_t>(row_f) % 2 != 0 ? s / 2 : 0.0);
        const double col_f = std::floor(uu / s);
        if (v - row_f * h < joint || uu - col_f * s < joint) {
          return std::min(0.9, A * 1.8) * (1 + 0.05 * N(u, v, Tu, Tv, 4.0, 2));
        }
        const auto col = ((static_cast<std::int64_t>(col_f) % nb) + nb) % nb;
        const double tone = 2.0 * to_unit(counter_hash(seed, 55, static_cast<std::uint64_t>(col),
                                                       static_cast<std::uint64_t>(row_f))) - 1.0;
        return A * (1 + c * (0.6 * tone + 0.4 * N(u, v, Tu, Tv, 8.0, 0)));
      };
      break;
    }
    case MaterialKind::kTile: {
      const double T = square_tile(p, fit_tile(s, 915));
      const auto n = static_cast<std::uint64_t>(std::lround(T / s));
      p.value = [=](double u, double v) {
        const double fu = u - std::floor(u / s) * s, fv = v - std::floor(v / s) * s;
        if (fu < 4.0 || fv < 4.0) return A * 0.6;  // grout
        const auto i = static_cast<std::uint64_t>(std::floor(u / s)) % n;
        const auto j = static_cast<std::uint64_t>(std::floor(v / s)) % n;
        const double tone = 2.0 * to_unit(counter_hash(seed, 66, i, j)) - 1.0;
        return A * (1 + c * (0.3 * tone + 0.7 * N(u, v, T, T, 6.0, 0)));
      };
      break;
    }
    case MaterialKind::kFabric: {
      const double T = square_tile(p, fit_tile(2 * s, 512));
      p.value = [=](double u, double v) {
        const double weave = std::cos(kTwoPi * u / (2 * s)) * std::cos(kTwoPi * v / (2 * s));
        return A * (1 + c * (0.6 * weave + 0.4 * N(u, v, T, T, 25.0, 0)));
      };
      break;
    }
    case MaterialKind::kCeilingTile: {
      const double T = square_tile(p, fit_tile(s, 1220));
      p.value = [=](double u, double v) {
        const double fu = u - std::floor(u / s) * s, fv = v - std::floor(v / s) * s;
        const double bar = s * 24.0 / 610.0;
        if (fu < bar || fv < bar) return std::min(0.95, A * 1.05);  // the T-bar grid
        if (fu < bar + 3 || fv < bar + 3) return A * 0.7;            // shadow line at its edge
        const double fissure = std::max(0.0, N(u, v, T, T, 5.0, 0) - 0.3);
        return A * (1 - c * (2.0 * fissure + 0.3 * (0.5 + 0.5 * N(u, v, T, T, 40.0, 1))));
      };
      break;
    }
  }
  return p;
}

}  // namespace

Texture Texture::bake(const Material& m) {
  const Pattern p = make_pattern(m);
  Texture t;
  t.texel_u_mm_ = p.tile_u / kSize;
  t.texel_v_mm_ = p.tile_v / kSize;
  t.inv_u_ = 1.0 / t.texel_u_mm_;
  t.inv_v_ = 1.0 / t.texel_v_mm_;
  // Layout: level (lu, lv) is (kSize >> lu) wide and (kSize >> lv) tall.
  constexpr int L = kLog2Size + 1;
  std::size_t total = 0;
  t.levels_.resize(static_cast<std::size_t>(L * L));
  for (int lu = 0; lu < L; ++lu) {
    for (int lv = 0; lv < L; ++lv) {
      Level& lev = t.levels_[static_cast<std::size_t>(lu * L + lv)];
      lev.offset = total;
      lev.width = kSize >> lu;
      lev.mask_u = (kSize >> lu) - 1;
      lev.mask_v = (kSize >> lv) - 1;
      lev.scale_u = std::ldexp(1.0, -lu);
      lev.scale_v = std::ldexp(1.0, -lv);
      total += static_cast<std::size_t>((kSize >> lu) * (kSize >> lv));
    }
  }
  t.storage_.assign(total, 0.0f);
  // Level 0: the pattern at texel centres, clamped to physical reflectances.
  double sum = 0;
  for (int j = 0; j < kSize; ++j) {
    for (int i = 0; i < kSize; ++i) {
      const double v = std::clamp(p.value((i + 0.5) * t.texel_u_mm_, (j + 0.5) * t.texel_v_mm_),
                                  0.005, 0.98);
      t.storage_[static_cast<std::size_t>(j * kSize + i)] = static_cast<float>(v);
      sum += v;
    }
  }
  t.mean_ = sum / (kSize * kSize);
  // Each coarser level is the mean of pairs of its parent's texels along one axis: an exact
  // area average, so a footprint spanning many texels sees their mean reflectance.
  for (int lu = 0; lu < L; ++lu) {
    for (int lv = 0; lv < L; ++lv) {
      if (lu == 0 && lv == 0) continue;
      const Level& dst = t.levels_[static_cast<std::size_t>(lu * L + lv)];
      const bool along_u = lu > 0;
      const Level& src =
          t.levels_[static_cast<std::size_t>(along_u ? (lu - 1) * L + lv : lu * L + lv - 1)];
      const std::int64_t w = kSize >> lu, h = kSize >> lv;
      float* d = t.storage_.data() + dst.offset;
      const float* s = t.storage_.data() + src.offset;
      for (std::int64_t y = 0; y < h; ++y) {
        for (std::int64_t x = 0; x < w; ++x) {
          d[y * w + x] = along_u ? 0.5f * (s[y * src.width + 2 * x] + s[y * src.width + 2 * x + 1])
                                 : 0.5f * (s[2 * y * src.width + x] + s[(2 * y + 1) * src.width + x]);
        }
      }
    }
  }
  // Walls are sampled down image columns, that is along v at a fixed u: a column-major copy
  // keeps those reads in consecutive memory (row-major, each would touch a new cache line).
  t.columns_.resize(total);
  for (const Level& lev : t.levels_) {
    const std::int64_t w = lev.width, h = lev.mask_v + 1;
    const float* s = t.storage_.data() + lev.offset;
    float* d = t.columns_.data() + lev.offset;
    for (std::int64_t y = 0; y < h; ++y) {
      for (std::int64_t x = 0; x < w; ++x) d[x * h + y] = s[y * w + x];
    }
  }
  return t;
}

}  // namespace stereomap::sim
