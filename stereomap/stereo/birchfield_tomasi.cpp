#include "stereomap/stereo/birchfield_tomasi.h"

#include <algorithm>
#include <cassert>
#include <cstring>

namespace stereomap::stereo {
namespace {

// Rows matched together, one per 32-bit lane: two AVX2 or four SSE2 / NEON registers per value.
// The lane loops below are written so that the compiler vectorises them. Measured (docs/
// performance.md): 16 lanes beat 8 by 25-40 %; 32 gained 6-17 % with AVX2 but lost 5-12 % with
// SSE2 (register spills) and pads more rows, so 16 it is.
constexpr int kLanes = 16;

// The key of a cell that no path reaches. Real path costs stay within ±65535·(255 + 1000)
// < 2^27 (width ≤ 65535, occlusion_penalty ≤ 1000, match_reward ≤ 255), so real keys (4·cost
// + move) stay below 2^29: this never wins a comparison against a reachable cell, and adding
// the moves of a whole row to it cannot overflow.
constexpr std::int32_t kUnreachable = 1 << 30;

// How a cell was reached (stored per cell for the backtrack and for the occlusion gates).
constexpr std::uint8_t kMatch = 0;  // (x-1, d)   -> (x, d)
constexpr std::uint8_t kUp = 1;     // (x, d+1)   -> (x, d)  right pixel x-d-1 left unmatched
constexpr std::uint8_t kDiag = 2;   // (x-1, d-1) -> (x, d)  left pixel shares a right pixel

inline int range3(int a, int b, int c) { return std::max({a, b, c}) - std::min({a, b, c}); }

// One-sided dissimilarity of intensity `v` against a neighbourhood range [lo, hi].
inline int outside(int v, int lo, int hi) { return std::max({0, v - hi, lo - v}); }

}  // namespace

void bt_interpolated_range(const std::uint8_t* row, int width, std::uint8_t* lo, std::uint8_t* hi) {
  auto one = [&](int k) {
    const int v = row[k];
    const int before = k > 0 ? (row[k - 1] + v) >> 1 : v;
    const int after = k + 1 < width ? (v + row[k + 1]) >> 1 : v;
    lo[k] = static_cast<std::uint8_t>(std::min({v, before, after}));
    hi[k] = static_cast<std::uint8_t>(std::max({v, before, after}));
  };
  if (width < 3) {
    for (int k = 0; k < width; ++k) one(k);
    return;
  }
  one(0);
  // Interior without the border tests, so that it vectorises.
  for (int k = 1; k + 1 < width; ++k) {
    const int v = row[k];
    const int before = (row[k - 1] + v) >> 1;
    const int after = (v + row[k + 1]) >> 1;
    lo[k] = static_cast<std::uint8_t>(std::min(std::min(v, before), after));
    hi[k] = static_cast<std::uint8_t>(std::max(std::max(v, before), after));
  }
  one(width - 1);
}

int bt_dissimilarity(const std::uint8_t* left_row, const std::uint8_t* right_row, int width, int x,
                     int d, DissimilarityMode mode) {
  assert(d >= 0 && d <= x && x < width);
  auto range_at = [width](const std::uint8_t* row, int k, int& lo, int& hi) {
    const int v = row[k];
    const int before = k > 0 ? (row[k - 1] + v) >> 1 : v;
    const int after = k + 1 < width ? (v + row[k + 1]) >> 1 : v;
    lo = std::min({v, before, after});
    hi = std::max({v, before, after});
  };
  const int k = x - d;
  int lo = 0;
  int hi = 0;
  range_at(right_row, k, lo, hi);
  const int left_against_right = outside(left_row[x], lo, hi);
  if (mode == DissimilarityMode::kOneSided) return left_against_right;
  range_at(left_row, x, lo, hi);
  return std::min(left_against_right, outside(right_row[k], lo, hi));
}

void bt_variation_flags(const std::uint8_t* left_row, const std::uint8_t* right_row, int width,
                        std::uint8_t* left_varies, std::uint8_t* right_varies) {
  auto one = [&](int x) {
    bool left_open = false;
    if (x >= width - 3) {
      left_open = true;
    } else if (x >= 3) {
      left_open =
          range3(left_row[x - 3], left_row[x - 2], left_row[x - 1]) >= kBtVariationThreshold;
    }
    bool right_open = false;
    if (x <= 2) {
      right_open = true;
    } else if (x + 3 < width) {
      right_open =
          range3(right_row[x + 1], right_row[x + 2], right_row[x + 3]) >= kBtVariationThreshold;
    }
    left_varies[x] = left_open ? 1 : 0;
    right_varies[x] = right_open ? 1 : 0;
  };
  // Border pixels by the rules above; the interior [3, width - 4] without tests, vectorised.
  const int interior_end = width - 3;
  for (int x = 0; x < std::min(3, width); ++x) one(x);
  for (int x = 3; x < interior_end; ++x) {
    const std::uint8_t* l = left_row + x - 3;
    const std::uint8_t* r = right_row + x + 1;
    const std::uint8_t lmax = std::max(std::max(l[0], l[1]), l[2]);
    const std::uint8_t lmin = std::min(std::min(l[0], l[1]), l[2]);
    const std::uint8_t rmax = std::max(std::max(r[0], r[1]), r[2]);
    const std::uint8_t rmin = std::min(std::min(r[0], r[1]), r[2]);
    left_varies[x] = static_cast<std::uint8_t>(lmax - lmin) >= kBtVariationThreshold ? 1 : 0;
    right_varies[x] = static_cast<std::uint8_t>(rmax - rmin) >= kBtVariationThreshold ? 1 : 0;
  }
  for (int x = std::max(3, interior_end); x < width; ++x) one(x);
}

BirchfieldTomasi::BirchfieldTomasi(int max_disparity, const BirchfieldTomasiOptions& options)
    : max_disparity_(max_disparity), options_(options) {
  assert(max_disparity >= 1 && max_disparity <= 255);
}

void BirchfieldTomasi::compute(GrayView left, GrayView right, DisparityView out) {
  match_rows(left, right, out);
  if (options_.post_processing == BtPostProcessing::kPropagate) refine(left, out);
}

void BirchfieldTomasi::prepare(int width, int height) {
  if (width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  const auto w = static_cast<std::size_t>(width);
  const std::size_t lanes = w * kLanes;
  const bool symmetric = options_.dissimilarity == DissimilarityMode::kSymmetric;
  left_.assign(lanes, 0);
  right_lo_.assign(lanes, 0);
  right_hi_.assign(lanes, 0);
  left_gate_.assign(lanes, 0);
  right_gate_.assign(lanes, 0);
  right_.assign(symmetric ? lanes : 0, 0);
  left_lo_.assign(symmetric ? lanes : 0, 0);
  left_hi_.assign(symmetric ? lanes : 0, 0);
  const auto slots = static_cast<std::size_t>(max_disparity_ + 3);
  column_a_.assign(slots * kLanes, kUnreachable);
  column_b_.assign(slots * kLanes, kUnreachable);
  // Zeroed once: the d = -1 and d = D + 1 slots are never written and must read as kMatch.
  steps_.assign(w * slots * kLanes, kMatch);
  row_a_.assign(w, 0);
  row_b_.assign(w, 0);
  row_c_.assign(w, 0);
  row_d_.assign(w, 0);
  vertical_edge_.resize(width, height);
  horizontal_barrier_.resize(width, height);
  run_.resize(width, height);
  run_before_.resize(width, height);
  fired_.assign(w, 0);
}

void BirchfieldTomasi::load_group(GrayView left, GrayView right, int y0) {
  const int width = width_;
  const bool symmetric = options_.dissimilarity == DissimilarityMode::kSymmetric;
  for (int lane = 0; lane < kLanes; ++lane) {
    // Lanes past the last row repeat it; their results are discarded.
    const int y = std::min(y0 + lane, height_ - 1);
    const std::uint8_t* l = left.row(y);
    const std::uint8_t* r = right.row(y);
    bt_interpolated_range(r, width, row_a_.data(), row_b_.data());
    bt_variation_flags(l, r, width, row_c_.data(), row_d_.data());
    for (int x = 0; x < width; ++x) {
      const std::size_t i = static_cast<std::size_t>(x) * kLanes + lane;
      left_[i] = l[x];
      right_lo_[i] = row_a_[x];
      right_hi_[i] = row_b_[x];
      left_gate_[i] = -static_cast<std::int32_t>(row_c_[x]);
      right_gate_[i] = -static_cast<std::int32_t>(row_d_[x]);
    }
    if (symmetric) {
      bt_interpolated_range(l, width, row_a_.data(), row_b_.data());
      for (int x = 0; x < width; ++x) {
        const std::size_t i = static_cast<std::size_t>(x) * kLanes + lane;
        right_[i] = r[x];
        left_lo_[i] = row_a_[x];
        left_hi_[i] = row_b_[x];
      }
    }
  }
}

// The dynamic programme of Birchfield & Tomasi (1998, §3) in the form OpenCV 1.x used: over
// cells (x, d), 0 ≤ d ≤ min(x, D), the cost of the best path from (0, 0) is
//   C(x, d) = dis(x, d) + min{ C(x-1, d) - reward,                      match
//                              C(x, d+1) + penalty   if left_varies(x),   up
//                              C(x-1, d-1) + penalty if right_varies(x-d) diag }
// where an up move may not follow a diag move nor a diag move an up move (the gates keep the
// search at O(W·D) per row), and ties keep the earlier candidate in the order listed.
//
// Index tricks: a cell is stored as the key 4·C + move, so the move's code (match 0 < up 1 <
// diag 2) breaks ties inside a plain min, adding 4·dis keeps the move bits, and the gates read
// the source's move from the same word. Up moves read C(x, d+1) of the same column, so d runs
// downwards. The lanes (kLanes rows) are independent: the lane loop is a branch-free SIMD body.
namespace {

// Everything one group's programme reads and writes (interleaved arrays, see the header).
struct DpGroup {
  int width;
  int max_d;
  std::int32_t penalty4;  // 4·occlusion_penalty
  std::int32_t reward4;   // 4·match_reward
  const std::int32_t* left;
  const std::int32_t* left_lo;  // symmetric mode only
  const std::int32_t* left_hi;
  const std::int32_t* right;  // symmetric mode only
  const std::int32_t* right_lo;
  const std::int32_t* right_hi;
  const std::int32_t* left_gate;
  const std::int32_t* right_gate;
  std::int32_t* column_a;  // (D + 3)·kLanes each
  std::int32_t* column_b;
  std::uint8_t* steps;  // width·(D + 3)·kLanes
};

template <DissimilarityMode kMode>
[[gnu::always_inline]] inline std::int32_t dissimilarity(
    const std::int32_t* __restrict left, const std::int32_t* __restrict left_lo,
    const std::int32_t* __restrict left_hi, const std::int32_t* __restrict right,
    const std::int32_t* __restrict right_lo, const std::int32_t* __restrict right_hi, int lane) {
  const std::int32_t lv = left[lane];
  std::int32_t c = std::max(std::max(lv - right_hi[lane], right_lo[lane] - lv), 0);
  if constexpr (kMode == DissimilarityMode::kSymmetric) {
    const std::int32_t rv = right[lane];
    c = std::min(c, std::max(std::max(rv - left_hi[lane], left_lo[lane] - rv), 0));
  }
  return c;
}

// One cell (x, d) for all lanes.
template <DissimilarityMode kMode>
[[gnu::always_inline]] inline void dp_cell(
    const std::int32_t* __restrict left, const std::int32_t* __restrict left_lo,
    const std::int32_t* __restrict left_hi, const std::int32_t* __restrict left_gate,
    const std::int32_t* __restrict from_match, const std::int32_t* __restrict from_diag,
    const std::int32_t* __restrict from_up, const std::int32_t* __restrict right,
    const std::int32_t* __restrict right_lo, const std::int32_t* __restrict right_hi,
    const std::int32_t* __restrict right_gate, std::int32_t reward4, std::int32_t penalty4,
    std::int32_t* __restrict out) {
  for (int lane = 0; lane < kLanes; ++lane) {
    const std::int32_t m = (from_match[lane] & ~3) - reward4;
    const std::int32_t us = from_up[lane];
    const std::int32_t up_open = left_gate[lane] & -static_cast<std::int32_t>((us & 3) != kDiag);
    const std::int32_t u = up_open != 0 ? (us & ~3) + penalty4 + kUp : kUnreachable;
    const std::int32_t gs = from_diag[lane];
    const std::int32_t diag_open = right_gate[lane] & -static_cast<std::int32_t>((gs & 3) != kUp);
    const std::int32_t g = diag_open != 0 ? (gs & ~3) + penalty4 + kDiag : kUnreachable;
    const std::int32_t best = std::min(std::min(m, u), g);
    out[lane] =
        best + 4 * dissimilarity<kMode>(left, left_lo, left_hi, right, right_lo, right_hi, lane);
  }
}

// Runs the programme over one group; returns the last column (keys at x = width - 1).
template <DissimilarityMode kMode>
[[gnu::always_inline]] inline const std::int32_t* dp_group(const DpGroup& g) {
  constexpr std::size_t K = kLanes;
  const std::size_t slots = static_cast<std::size_t>(g.max_d) + 3;
  // Column buffers hold d = -1 .. D + 1; index 0 of `prev`/`cur` is d = 0. The d = -1 slot
  // stays unreachable for good.
  std::int32_t* prev = g.column_a + K;
  std::int32_t* cur = g.column_b + K;
  std::fill(g.column_a, g.column_a + slots * K, kUnreachable);
  std::fill(g.column_b, g.column_b + slots * K, kUnreachable);
  const bool symmetric = kMode == DissimilarityMode::kSymmetric;
  const std::int32_t* right = symmetric ? g.right : g.right_lo;  // unused when one-sided

  // x = 0: only (0, 0) exists, reached by no move (kMatch); its step slot is already kMatch.
  for (std::size_t lane = 0; lane < K; ++lane) {
    prev[lane] = 4 * dissimilarity<kMode>(g.left, g.left_lo, g.left_hi, right, g.right_lo,
                                          g.right_hi, static_cast<int>(lane)) +
                 kMatch;
  }
  for (int x = 1; x < g.width; ++x) {
    const int top = std::min(x, g.max_d);
    const std::size_t xo = static_cast<std::size_t>(x) * K;
    const std::int32_t* left = g.left + xo;
    const std::int32_t* left_lo = symmetric ? g.left_lo + xo : nullptr;
    const std::int32_t* left_hi = symmetric ? g.left_hi + xo : nullptr;
    const std::int32_t* left_gate = g.left_gate + xo;
    std::uint8_t* steps_here = g.steps + static_cast<std::size_t>(x) * slots * K + K;
    for (std::size_t lane = 0; lane < K; ++lane) cur[(top + 1) * K + lane] = kUnreachable;
    for (int d = top; d >= 0; --d) {
      const std::size_t ko = static_cast<std::size_t>(x - d) * K;
      const std::size_t dd = static_cast<std::size_t>(d) * K;
      dp_cell<kMode>(left, left_lo, left_hi, left_gate, prev + dd, prev + dd - K, cur + dd + K,
                     symmetric ? right + ko : nullptr, g.right_lo + ko, g.right_hi + ko,
                     g.right_gate + ko, g.reward4, g.penalty4, cur + dd);
    }
    // The moves of the column, kept for the backtrack (a separate pass: the narrowing to bytes
    // vectorises over the whole column but not inside the lane body).
    const std::size_t n = static_cast<std::size_t>(top + 1) * K;
    for (std::size_t i = 0; i < n; ++i) steps_here[i] = static_cast<std::uint8_t>(cur[i] & 3);
    std::swap(prev, cur);
  }
  return prev;
}

// The same plain loops compiled twice on x86-64 GCC/Clang: for the baseline (SSE2) and for
// AVX2, picked at load time by the CPU (ifunc). Elsewhere (e.g. NEON) the baseline only.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(STEREOMAP_NO_TARGET_CLONES)
#define STEREOMAP_TARGET_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define STEREOMAP_TARGET_CLONES
#endif

STEREOMAP_TARGET_CLONES const std::int32_t* dp_group_one_sided(const DpGroup& g) {
  return dp_group<DissimilarityMode::kOneSided>(g);
}

STEREOMAP_TARGET_CLONES const std::int32_t* dp_group_symmetric(const DpGroup& g) {
  return dp_group<DissimilarityMode::kSymmetric>(g);
}

}  // namespace

void BirchfieldTomasi::run_group(int width) {
  const DpGroup g{width,
                  max_disparity_,
                  4 * options_.occlusion_penalty,
                  4 * options_.match_reward,
                  left_.data(),
                  left_lo_.data(),
                  left_hi_.data(),
                  right_.data(),
                  right_lo_.data(),
                  right_hi_.data(),
                  left_gate_.data(),
                  right_gate_.data(),
                  column_a_.data(),
                  column_b_.data(),
                  steps_.data()};
  last_column_ = options_.dissimilarity == DissimilarityMode::kSymmetric ? dp_group_symmetric(g)
                                                                         : dp_group_one_sided(g);
}

// Walks the stored moves back from the cheapest end cell (ties: the smaller d). Each pixel gets
// the disparity at which the path reaches it from the right; after an up run that is the
// smallest of the run, and the pixels of a diag run (left pixels sharing one right pixel) all
// get the disparity at the run's left end: occluded pixels take the farther surface.
void BirchfieldTomasi::backtrack_group(int y0, DisparityView out) {
  const int width = width_;
  const int max_d = max_disparity_;
  const std::size_t slots = static_cast<std::size_t>(max_d) + 3;
  const int top = std::min(width - 1, max_d);
  for (int lane = 0; lane < kLanes && y0 + lane < height_; ++lane) {
    std::uint8_t* row = out.row(y0 + lane);
    int d = 0;
    // Keys are 4·C + move: compare the costs only.
    std::int32_t best = last_column_[lane] >> 2;
    for (int dd = 1; dd <= top; ++dd) {
      const std::int32_t c = last_column_[dd * kLanes + lane] >> 2;
      if (c < best) {
        best = c;
        d = dd;
      }
    }
    auto step_at = [&](int x, int dd) {
      return steps_[(static_cast<std::size_t>(x) * slots + static_cast<std::size_t>(dd + 1)) *
                        kLanes +
                    lane];
    };
    int x = width - 1;
    row[x] = static_cast<std::uint8_t>(d);
    while (x > 0) {
      const std::uint8_t step = step_at(x, d);
      if (step == kUp) {
        ++d;  // same pixel; it keeps the smaller disparity already written
      } else if (step == kMatch) {
        --x;
        row[x] = static_cast<std::uint8_t>(d);
      } else {
        const int run_end = x;
        while (step_at(x, d) == kDiag) {
          --x;
          --d;
        }
        for (int i = x; i < run_end; ++i) row[i] = static_cast<std::uint8_t>(d);
      }
    }
  }
}

void BirchfieldTomasi::match_rows(GrayView left, GrayView right, DisparityView out) {
  assert(left.width() == right.width() && left.height() == right.height());
  assert(out.width() == left.width() && out.height() == left.height());
  assert(left.width() > max_disparity_);
  prepare(left.width(), left.height());
  for (int y0 = 0; y0 < height_; y0 += kLanes) {
    load_group(left, right, y0);
    run_group(width_);
    backtrack_group(y0, out);
  }
}

namespace {

struct PropagationRule {
  int propagate_min_run;
  int resist_min_run;
  int overrun_step_min_run;
};

// Propagation of reliable runs along one line (a column or a row), in place and in scan order,
// as OpenCV 1.x did it (Birchfield & Tomasi 1998, §5): a source pixel (run ≥ propagate_min_run,
// no barrier, d > 0) overwrites its neighbours both ways until a barrier, a smaller disparity
// with run ≥ resist_min_run, or, for a source whose run is shorter than overrun_step_min_run,
// a disparity of exactly d + 1. The scan resumes where the forward sweep stopped. `run` holds
// the run lengths from before this line's propagation.
void propagate_line(std::uint8_t* disp, std::ptrdiff_t disp_step, const std::uint16_t* run,
                    std::ptrdiff_t run_step, const std::uint8_t* barrier,
                    std::ptrdiff_t barrier_step, int n, const PropagationRule& rule) {
  auto D = [&](int i) -> std::uint8_t& { return disp[i * disp_step]; };
  auto R = [&](int i) -> int { return run[i * run_step]; };
  auto B = [&](int i) -> bool { return barrier[i * barrier_step] != 0; };
  int p = 0;
  while (p < n) {
    const int d = D(p);
    if (d == 0 || R(p) < rule.propagate_min_run || B(p)) {
      ++p;
      continue;
    }
    const bool may_overrun_step = R(p) >= rule.overrun_step_min_run;
    auto stops = [&](int i) {
      const int di = D(i);
      return B(i) || (di < d && R(i) >= rule.resist_min_run) || (!may_overrun_step && di == d + 1);
    };
    const auto value = static_cast<std::uint8_t>(d);
    for (int i = p - 1; i >= 0 && !stops(i); --i) D(i) = value;
    int i = p + 1;
    for (; i < n && !stops(i); ++i) D(i) = value;
    p = i;
  }
}

// Lengths of the runs of equal disparity along columns (vertical) into `run`, saturated at
// 65535 (thresholds are at most 65535, so the comparisons do not change).
void vertical_runs(ConstDisparityView disp, ImageView<std::uint16_t> before,
                   ImageView<std::uint16_t> run) {
  const int w = disp.width();
  const int h = disp.height();
  std::uint16_t* b0 = before.row(0);
  for (int x = 0; x < w; ++x) b0[x] = 1;
  for (int y = 1; y < h; ++y) {
    const std::uint8_t* d = disp.row(y);
    const std::uint8_t* du = disp.row(y - 1);
    const std::uint16_t* bu = before.row(y - 1);
    std::uint16_t* b = before.row(y);
    for (int x = 0; x < w; ++x) {
      const int grown = std::min(bu[x] + 1, 65535);
      b[x] = d[x] == du[x] ? static_cast<std::uint16_t>(grown) : std::uint16_t{1};
    }
  }
  std::memcpy(run.row(h - 1), before.row(h - 1), sizeof(std::uint16_t) * w);
  for (int y = h - 2; y >= 0; --y) {
    const std::uint8_t* d = disp.row(y);
    const std::uint8_t* dd = disp.row(y + 1);
    const std::uint16_t* rd = run.row(y + 1);
    const std::uint16_t* b = before.row(y);
    std::uint16_t* r = run.row(y);
    for (int x = 0; x < w; ++x) r[x] = d[x] == dd[x] ? rd[x] : b[x];
  }
}

// The same along rows.
void horizontal_runs(ConstDisparityView disp, ImageView<std::uint16_t> run) {
  const int w = disp.width();
  for (int y = 0; y < disp.height(); ++y) {
    const std::uint8_t* d = disp.row(y);
    std::uint16_t* r = run.row(y);
    int start = 0;
    for (int x = 1; x <= w; ++x) {
      if (x == w || d[x] != d[x - 1]) {
        const auto len = static_cast<std::uint16_t>(std::min(x - start, 65535));
        for (int i = start; i < x; ++i) r[i] = len;
        start = x;
      }
    }
  }
}

// Row kernels of the post-processing. The rows they touch are distinct, which __restrict
// tells the compiler so that each loop vectorises.
void fill_outliers_row(const std::uint8_t* __restrict up, const std::uint8_t* __restrict down,
                       std::uint8_t* __restrict d, int w) {
  for (int x = 0; x < w; ++x) d[x] = up[x] == down[x] ? up[x] : d[x];
}

void vertical_edge_row(const std::uint8_t* __restrict lu, const std::uint8_t* __restrict l,
                       const std::uint8_t* __restrict ld, std::uint8_t* __restrict eu,
                       std::uint8_t* __restrict e, std::uint8_t* __restrict ed,
                       std::uint8_t* __restrict fired, int w) {
  for (int x = 0; x < w; ++x) {
    const std::uint8_t hi = std::max(std::max(lu[x], l[x]), ld[x]);
    const std::uint8_t lo = std::min(std::min(lu[x], l[x]), ld[x]);
    const std::uint8_t test = static_cast<std::uint8_t>(hi - lo) >= kBtVariationThreshold ? 1 : 0;
    const auto f = static_cast<std::uint8_t>(test & (fired[x] ^ 1));
    fired[x] = f;
    eu[x] |= f;
    e[x] |= f;
    ed[x] = f;  // row y + 1 is first written by the test at y
  }
}

void keep_horizontal_edges_row(const std::uint8_t* __restrict marks, std::uint8_t* __restrict e,
                               int w) {
  for (int x = 1; x + 1 < w; ++x) {
    e[x] = static_cast<std::uint8_t>(marks[x - 1] & marks[x] & marks[x + 1]);
  }
}

}  // namespace

void BirchfieldTomasi::refine(GrayView left, DisparityView disparity) {
  const int w = disparity.width();
  const int h = disparity.height();
  prepare(w, h);

  // 1. One-pixel vertical outliers: a pixel whose upper and lower neighbours agree takes their
  //    value, top to bottom (so a filled pixel counts as the upper neighbour of the next).
  for (int y = 1; y + 1 < h; ++y) {
    fill_outliers_row(disparity.row(y - 1), disparity.row(y + 1), disparity.row(y), w);
  }

  // 2. Vertical intensity edges of the left image: where three pixels of a column span
  //    kBtVariationThreshold, all three are marked and the scan skips the next pixel; then a
  //    mark survives only if both horizontal neighbours were marked too (border columns keep
  //    theirs), which keeps edges that run across the image. Row by row, a column's test at y
  //    fires when the range test passes and the test at y - 1 did not fire.
  vertical_edge_.fill(0);
  std::fill(fired_.begin(), fired_.end(), 0);
  for (int y = 1; y + 1 < h; ++y) {
    vertical_edge_row(left.row(y - 1), left.row(y), left.row(y + 1), vertical_edge_.row(y - 1),
                      vertical_edge_.row(y), vertical_edge_.row(y + 1), fired_.data(), w);
  }
  for (int y = 0; y < h; ++y) {
    std::memcpy(row_a_.data(), vertical_edge_.row(y), static_cast<std::size_t>(w));
    keep_horizontal_edges_row(row_a_.data(), vertical_edge_.row(y), w);
  }

  const PropagationRule rule{options_.propagate_min_run, options_.resist_min_run,
                             options_.overrun_step_min_run};

  // 3. Along columns, with the vertical edges as barriers.
  vertical_runs(disparity, run_before_.view(), run_.view());
  for (int x = 0; x < w; ++x) {
    propagate_line(disparity.row(0) + x, disparity.stride(), run_.row(0) + x, w,
                   vertical_edge_.row(0) + x, w, h, rule);
  }

  // 4. Along rows, with the horizontal variation of the left image as barriers.
  horizontal_runs(disparity, run_.view());
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* l = left.row(y);
    bt_variation_flags(l, l, w, horizontal_barrier_.row(y), row_d_.data());
    propagate_line(disparity.row(y), 1, run_.row(y), 1, horizontal_barrier_.row(y), 1, w, rule);
  }
}

}  // namespace stereomap::stereo
