#include "stereomap/stereo/semi_global.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <utility>

#include "stereomap/core/cv_interop.h"
#include "stereomap/stereo/birchfield_tomasi.h"

namespace stereomap::stereo {
namespace {

// Path costs are 16-bit without saturation; the bounds that make that safe:
//   L_r(p, d) = C(p, d) + min(L_r(p−r, d), L_r(p−r, d±1) + P1, min_k L_r(p−r, k) + P2)
//               − min_k L_r(p−r, k)                                   (Hirschmüller 2008, eq. 13)
// is at most C + P2 ≤ 255 + 2000, and the sum over at most 8 paths at most 18 040 < 65 535. The
// pads around each path vector (d = −1 and d = Dp) hold kPad, far above any path cost, so the
// ±1 neighbours of the end levels never win; kPad + P1 ≤ 32 767 + 255 still fits.
constexpr std::uint16_t kPad = 0x7fff;

// Levels per path vector: D + 1 rounded up to 16 (a whole number of AVX2 vectors of 16-bit
// costs, so that the vector loops have no scalar tail); levels above D carry kSgmInvalidCost.
int padded_levels(int max_disparity) { return (max_disparity + 1 + 15) / 16 * 16; }

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(STEREOMAP_NO_TARGET_CLONES)
#define STEREOMAP_SGM_CLONES __attribute__((target_clones("avx2", "default")))
#define STEREOMAP_SGM_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define STEREOMAP_SGM_CLONES
#define STEREOMAP_SGM_POPCNT_CLONES
#endif

// What a path step does with its vector besides keeping it for the next step: nothing (a row
// outside the band), store it as a pixel's first path, add it to the pixel's sum, or store it
// added to a sum that the other pass left (`base`) as the first path of a row that this pass
// completes.
enum class SumMode { kNone, kStore, kAdd, kAddFrom };

// One step of one path (eq. 13 above) for all n levels of a pixel; `prev` points at level 0 of
// the predecessor's vector, whose entries −1 and n are kPad. Writes the pixel's vector to `cur`,
// stores or adds it to `sum` (see SumMode) and returns its minimum.
template <SumMode kSum>
[[gnu::always_inline]] inline std::uint16_t path_step(const std::uint8_t* c,
                                                      const std::uint16_t* prev,
                                                      std::uint16_t prev_min, std::uint16_t p1,
                                                      std::uint16_t p2, std::uint16_t* cur,
                                                      std::uint16_t* sum, const std::uint16_t* base,
                                                      int n) {
  const auto jump = static_cast<std::uint16_t>(prev_min + p2);
  std::uint16_t lowest = kPad;
  for (int d = 0; d < n; ++d) {
    const auto step =
        static_cast<std::uint16_t>(std::min(prev[d - 1], prev[d + 1]) + p1);
    const std::uint16_t best = std::min(std::min(prev[d], jump), step);
    const auto v = static_cast<std::uint16_t>(c[d] + best - prev_min);
    cur[d] = v;
    if constexpr (kSum == SumMode::kStore) sum[d] = v;
    if constexpr (kSum == SumMode::kAdd) sum[d] = static_cast<std::uint16_t>(sum[d] + v);
    if constexpr (kSum == SumMode::kAddFrom) sum[d] = static_cast<std::uint16_t>(base[d] + v);
    lowest = std::min(lowest, v);
  }
  return lowest;
}

// What a row of the vertical and diagonal paths needs: the row's costs, for each path the
// predecessor row's vectors (each of `stride` = n + 2 entries, level 0 at offset 1) and minima,
// and the images for the penalties.
struct PathRow {
  const std::uint8_t* cost;          // W × n
  const std::uint16_t* prev[3];      // W × stride each: the previous row's vectors
  const std::uint16_t* prev_min[3];  // W each
  std::uint16_t* cur[3];             // W × stride each
  std::uint16_t* cur_min[3];         // W each
  int dx[3];                         // the predecessor's column offset (−1, 0, 1)
  std::uint16_t* sum;                // W × n, or null outside the band
  const std::uint16_t* base;         // W × n: the other pass's sum, for SumMode::kAddFrom
  const std::uint16_t* zero;         // a start vector (zeros, pads around)
  const std::uint8_t* img;           // the row of the left image
  const std::uint8_t* img_prev;      // the predecessor row (null: every path starts here)
  int width, n, stride;
  int p1;
  const std::uint16_t* p2_of_step;  // sgm_jump_penalty for each intensity step 0..255
};

// One row of kPaths vertical or diagonal paths: every pixel's predecessor is in the previous row,
// so the pixels of the row are independent; a pixel whose predecessor is outside starts the
// path. The paths of one pixel are done together, so that its sum vector is written once and
// stays in the first-level cache in between.
template <SumMode kSum, int kPaths>
[[gnu::always_inline]] inline void path_row(const PathRow& r) {
  const auto p1 = static_cast<std::uint16_t>(r.p1);
  for (int x = 0; x < r.width; ++x) {
    const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(x) * r.n;
    const std::uint8_t* c = r.cost + at;
    std::uint16_t* s = kSum == SumMode::kNone ? nullptr : r.sum + at;
    const std::uint16_t* b = kSum == SumMode::kAddFrom ? r.base + at : nullptr;
    for (int k = 0; k < kPaths; ++k) {
      const int xp = x + r.dx[k];
      const bool fresh = r.img_prev == nullptr || xp < 0 || xp >= r.width;
      const std::uint16_t* pv =
          fresh ? r.zero : r.prev[k] + static_cast<std::ptrdiff_t>(xp) * r.stride + 1;
      const std::uint16_t pmin = fresh ? std::uint16_t{0} : r.prev_min[k][xp];
      const int step = fresh ? 0 : std::abs(static_cast<int>(r.img[x]) - r.img_prev[xp]);
      const std::uint16_t p2 = r.p2_of_step[step];
      std::uint16_t* out = r.cur[k] + static_cast<std::ptrdiff_t>(x) * r.stride + 1;
      std::uint16_t& m = r.cur_min[k][x];
      if constexpr (kSum == SumMode::kNone) {
        m = path_step<SumMode::kNone>(c, pv, pmin, p1, p2, out, s, b, r.n);
      } else if (k == 0) {
        m = path_step<kSum>(c, pv, pmin, p1, p2, out, s, b, r.n);
      } else {
        m = path_step<SumMode::kAdd>(c, pv, pmin, p1, p2, out, s, b, r.n);
      }
    }
  }
}

// One row's horizontal path, left to right (dir = +1) or right to left (−1), added to the sum;
// `a` and `b` are two vectors of `stride` entries with their pads set.
[[gnu::always_inline]] inline void horizontal_row(const PathRow& r, int dir, std::uint16_t* a,
                                                  std::uint16_t* b) {
  const auto p1 = static_cast<std::uint16_t>(r.p1);
  const int xs = dir > 0 ? 0 : r.width - 1;
  const int xe = dir > 0 ? r.width : -1;
  const std::uint16_t* pv = r.zero;
  std::uint16_t pmin = 0;
  std::uint16_t* cur = a + 1;
  std::uint16_t* other = b + 1;
  for (int x = xs; x != xe; x += dir) {
    const int step = x == xs ? 0 : std::abs(static_cast<int>(r.img[x]) - r.img[x - dir]);
    const std::uint16_t p2 = r.p2_of_step[step];
    pmin = path_step<SumMode::kAdd>(r.cost + static_cast<std::ptrdiff_t>(x) * r.n, pv, pmin, p1,
                                    p2, cur, r.sum + static_cast<std::ptrdiff_t>(x) * r.n,
                                    nullptr, r.n);
    pv = cur;
    std::swap(cur, other);
  }
}

STEREOMAP_SGM_CLONES void path_row_none1(const PathRow& r) { path_row<SumMode::kNone, 1>(r); }
STEREOMAP_SGM_CLONES void path_row_store1(const PathRow& r) { path_row<SumMode::kStore, 1>(r); }
STEREOMAP_SGM_CLONES void path_row_from1(const PathRow& r) { path_row<SumMode::kAddFrom, 1>(r); }
STEREOMAP_SGM_CLONES void path_row_none3(const PathRow& r) { path_row<SumMode::kNone, 3>(r); }
STEREOMAP_SGM_CLONES void path_row_store3(const PathRow& r) { path_row<SumMode::kStore, 3>(r); }
STEREOMAP_SGM_CLONES void path_row_from3(const PathRow& r) { path_row<SumMode::kAddFrom, 3>(r); }
STEREOMAP_SGM_CLONES void horizontal_row_add(const PathRow& r, int dir, std::uint16_t* a,
                                             std::uint16_t* b) {
  horizontal_row(r, dir, a, b);
}

void path_row_any(SumMode mode, int paths, const PathRow& r) {
  assert(mode != SumMode::kAdd);
  switch (mode) {
    case SumMode::kNone:
      return paths == 3 ? path_row_none3(r) : path_row_none1(r);
    case SumMode::kStore:
      return paths == 3 ? path_row_store3(r) : path_row_store1(r);
    case SumMode::kAdd:
    case SumMode::kAddFrom:
      break;
  }
  return paths == 3 ? path_row_from3(r) : path_row_from1(r);
}

// The intensities of one row pair with Birchfield and Tomasi's interpolated ranges, for the
// intensity term of the cost; the right row's three arrays are stored reversed
// (right_rev[W − 1 − k] = right[k]) so that the search over d reads them forwards.
struct IntensityRows {
  const std::uint8_t* left;
  const std::uint8_t* left_lo;
  const std::uint8_t* left_hi;
  const std::uint8_t* right_rev;
  const std::uint8_t* right_lo_rev;
  const std::uint8_t* right_hi_rev;
  int weight;  // cost per intensity level; 0: census only
  int cap;     // largest intensity term
};

// The matching cost of one row (AD-census, Mei et al. 2011, with integer weights):
//   C(x, d) = popcount(census_L(x) ^ census_R(x − d)) + min(weight · BT(x, x − d), cap)
// for d ≤ min(D, x) — near the left edge only the disparities that fit are searched — and
// kSgmInvalidCost for the others up to the padded level count n. BT is Birchfield and Tomasi's
// symmetric sampling-insensitive dissimilarity: on a smooth intensity ramp (a lit white wall,
// where census sees only noise) it is not fooled by the half-pixel offsets of whole disparities.
// validate() keeps census + cap ≤ 254. The census part here (scalar popcount), the intensity
// part in add_intensity_row (vectorised over d).
STEREOMAP_SGM_POPCNT_CLONES void census_cost_row(const std::uint64_t* cl, const std::uint64_t* cr,
                                                 int width, int max_disparity, int n,
                                                 std::uint8_t* out) {
  for (int x = 0; x < width; ++x) {
    std::uint8_t* c = out + static_cast<std::ptrdiff_t>(x) * n;
    const int top = std::min(max_disparity, x);
    const std::uint64_t l = cl[x];
    for (int d = 0; d <= top; ++d) {
      c[d] = static_cast<std::uint8_t>(__builtin_popcountll(l ^ cr[x - d]));
    }
    for (int d = top + 1; d < n; ++d) c[d] = kSgmInvalidCost;
  }
}

STEREOMAP_SGM_CLONES void add_intensity_row(const IntensityRows& in, int width, int max_disparity,
                                            int n, std::uint8_t* out) {
  const int weight = in.weight;
  const int cap = in.cap;
  for (int x = 0; x < width; ++x) {
    std::uint8_t* c = out + static_cast<std::ptrdiff_t>(x) * n;
    const int top = std::min(max_disparity, x);
    const int lv = in.left[x];
    const int llo = in.left_lo[x];
    const int lhi = in.left_hi[x];
    // Right pixel x − d sits at W − 1 − x + d of the reversed rows.
    const std::ptrdiff_t base = width - 1 - x;
    const std::uint8_t* rv = in.right_rev + base;
    const std::uint8_t* rlo = in.right_lo_rev + base;
    const std::uint8_t* rhi = in.right_hi_rev + base;
    for (int d = 0; d <= top; ++d) {
      const int r = rv[d];
      const int a = std::max(std::max(0, lv - rhi[d]), rlo[d] - lv);
      const int b = std::max(std::max(0, r - lhi), llo - r);
      c[d] = static_cast<std::uint8_t>(c[d] + std::min(weight * std::min(a, b), cap));
    }
  }
}

// The right image's winners from the left image's aggregated costs of one row: right pixel xr
// sees left pixel xr + d at level d, so its cost for d is s[(xr + d)·n + d]. Walking left pixels
// x and their levels d in increasing order and keeping only strictly smaller costs gives the
// lowest level of a tie, as the left winner does; each x touches right pixels x − top..x.
STEREOMAP_SGM_CLONES void right_winners(const std::uint16_t* s, int width, int n, int max_disparity,
                                        std::uint16_t* cost, std::uint16_t* level) {
  for (int x = 0; x < width; ++x) {
    cost[x] = 0xffff;
    level[x] = 0;
  }
  for (int x = 0; x < width; ++x) {
    const std::uint16_t* sx = s + static_cast<std::ptrdiff_t>(x) * n;
    std::uint16_t* rc = cost + x;
    std::uint16_t* rl = level + x;
    const int top = std::min(max_disparity, x);
    for (int d = 0; d <= top; ++d) {
      const std::uint16_t v = sx[d];
      const bool better = v < rc[-d];
      rc[-d] = better ? v : rc[-d];
      rl[-d] = better ? static_cast<std::uint16_t>(d) : rl[-d];
    }
  }
}

STEREOMAP_SGM_CLONES std::uint16_t min_of(const std::uint16_t* s, int begin, int end) {
  std::uint16_t m = 0xffff;
  for (int d = begin; d < end; ++d) m = std::min(m, s[d]);
  return m;
}

// The smallest of s[0..n) and its lowest level in one pass: the minimum of cost · 256 + level
// (costs are below 2^15, levels below 256, so the key fits 32 bits and orders by cost first).
STEREOMAP_SGM_CLONES std::uint32_t min_key(const std::uint16_t* s, int n) {
  std::uint32_t m = 0xffffffffu;
  for (int d = 0; d < n; ++d) {
    m = std::min(m, (static_cast<std::uint32_t>(s[d]) << 8) | static_cast<std::uint32_t>(d));
  }
  return m;
}

// The winner of one pixel's aggregated costs s[0..top]: the smallest cost (the lowest level of
// a tie) unless it is at the search's end, its second best away from it (|Δd| > 1) for the
// uniqueness test, and the parabola's vertex for sub-pixel refinement. Returns disparity × 16, or 0 for no estimate.
std::uint16_t select_disparity(const std::uint16_t* s, int top, const SemiGlobalOptions& o,
                               int* level) {
  const std::uint32_t key = min_key(s, top + 1);
  const auto best = static_cast<std::uint16_t>(key >> 8);
  const int d = static_cast<int>(key & 0xff);
  *level = d;
  // A winner at the end of the search (D, or x near the left edge where the search is cut
  // short) may be a minimum that lies beyond it: no estimate, rather than a wrong one.
  if (d == top) return 0;
  if (o.uniqueness_ratio > 0) {
    const std::uint16_t second =
        std::min(min_of(s, 0, std::max(0, d - 1)), min_of(s, std::min(top + 1, d + 2), top + 1));
    if (second != 0xffff &&
        static_cast<long>(second) * (100 - o.uniqueness_ratio) < static_cast<long>(best) * 100) {
      return 0;
    }
  }
  int value = d * 16;
  if (o.subpixel == SubpixelMode::kParabola && d > 0 && d < top) {
    // Vertex of the parabola through (d−1, s−), (d, s0), (d+1, s+): d + (s− − s+) / (2(s− + s+ −
    // 2 s0)), the curvature floored at 1 so a flat triple stays at d; rounded to 1/16.
    const int minus = s[d - 1];
    const int plus = s[d + 1];
    const int curvature = std::max(minus + plus - 2 * static_cast<int>(best), 1);
    const int num = (minus - plus) * 16;
    const int den = 2 * curvature;
    const int offset = num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
    value += std::clamp(offset, -8, 8);
  }
  return static_cast<std::uint16_t>(std::max(value, 0));
}

int resolve_threads(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

// Runs fn(0..count−1), each on its own thread (the first on the caller's).
void run_parallel(int count, const std::function<void(int)>& fn) {
  if (count <= 1) {
    if (count == 1) fn(0);
    return;
  }
  std::vector<std::jthread> others;
  others.reserve(static_cast<std::size_t>(count - 1));
  for (int i = 1; i < count; ++i) others.emplace_back([&fn, i] { fn(i); });
  fn(0);
}

}  // namespace

CensusShape census_shape(CensusWindow window) {
  switch (window) {
    case CensusWindow::k5x5:
      return {5, 5};
    case CensusWindow::k7x7:
      return {7, 7};
    case CensusWindow::k9x7:
      break;
  }
  return {9, 7};
}

void census_transform(GrayView image, CensusWindow window, ImageView<std::uint64_t> out) {
  assert(out.width() == image.width() && out.height() == image.height());
  const CensusShape shape = census_shape(window);
  const int rx = shape.width / 2;
  const int ry = shape.height / 2;
  const int w = image.width();
  const int h = image.height();
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(w + 2 * rx));
  for (int y = 0; y < h; ++y) {
    std::uint64_t* o = out.row(y);
    std::fill(o, o + w, 0);
    const std::uint8_t* centre = image.row(y);
    int bit = 0;
    for (int dy = -ry; dy <= ry; ++dy) {
      // The window's row, extended by its border pixels so that the inner loop has no branch.
      const std::uint8_t* src = image.row(std::clamp(y + dy, 0, h - 1));
      std::fill(padded.begin(), padded.begin() + rx, src[0]);
      std::copy(src, src + w, padded.begin() + rx);
      std::fill(padded.begin() + rx + w, padded.end(), src[w - 1]);
      for (int dx = -rx; dx <= rx; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const std::uint8_t* p = padded.data() + rx + dx;
        for (int x = 0; x < w; ++x) {
          o[x] |= static_cast<std::uint64_t>(p[x] < centre[x]) << bit;
        }
        ++bit;
      }
    }
  }
}

template <typename T>
long fill_missing_background(ImageView<T> disparity, int max_width,
                             ImageView<std::uint8_t> filled) {
  long count = 0;
  for (int y = 0; y < disparity.height(); ++y) {
    T* row = disparity.row(y);
    std::uint8_t* mark = filled.empty() ? nullptr : filled.row(y);
    if (mark) std::fill(mark, mark + disparity.width(), std::uint8_t{0});
    const int w = disparity.width();
    int x = 0;
    while (x < w) {
      if (row[x] != 0) {
        ++x;
        continue;
      }
      const int begin = x;
      while (x < w && row[x] == 0) ++x;
      const T left = begin > 0 ? row[begin - 1] : T{0};
      const T right = x < w ? row[x] : T{0};
      T value = left == 0 ? right : (right == 0 ? left : std::min(left, right));
      if (value == 0 || (max_width > 0 && x - begin > max_width)) continue;
      std::fill(row + begin, row + x, value);
      if (mark) std::fill(mark + begin, mark + x, std::uint8_t{1});
      count += x - begin;
    }
  }
  return count;
}

template long fill_missing_background<std::uint8_t>(ImageView<std::uint8_t>, int,
                                                    ImageView<std::uint8_t>);
template long fill_missing_background<std::uint16_t>(ImageView<std::uint16_t>, int,
                                                     ImageView<std::uint8_t>);

// The buffers of one band: its cost rows (with the overlap rows above and below), the sums that
// the pass that reaches a row first leaves there for the other, and per pass its path vectors,
// the row it completes and the winners' scratch.
struct SemiGlobal::Worker {
  struct Pass {
    // Path vectors of the previous and the current row, W × (n + 2) with the pads, for the
    // vertical path and the two diagonals; one vector each for the row's horizontal path.
    std::vector<std::uint16_t> prev[3], cur[3];
    std::vector<std::uint16_t> prev_min[3], cur_min[3];
    std::vector<std::uint16_t> row_prev, row_cur;
    std::vector<std::uint16_t> zero;  // a start vector: zeros with pads
    // The row being completed: the other pass's sum plus this pass's paths, W × n.
    std::vector<std::uint16_t> row_sum;
    std::vector<int> level;
    std::vector<std::uint16_t> right_level;
    std::vector<std::uint16_t> right_cost;
    // How far this pass has stored its sums: the downward pass, one past the last row stored
    // (counting up from the band's top); the upward pass, the last row stored (counting down
    // from the band's end).
    std::atomic<int> stored{0};
  };
  std::vector<std::uint8_t> cost;
  std::vector<std::uint16_t> sum;
  Pass pass[2];
};

SemiGlobal::SemiGlobal(int max_disparity, const SemiGlobalOptions& options)
    : max_disparity_(max_disparity), options_(options), threads_(resolve_threads(options.threads)) {}

SemiGlobal::~SemiGlobal() = default;

namespace {
// Sizes that decide the bands; shared by band_rows, working_bytes and compute.
struct Layout {
  int n = 0;             // padded levels
  int concurrent = 1;    // bands in flight at once
  int per_band = 1;      // threads per band: 2 when its two passes run side by side
  std::size_t unit = 0;  // entries per image row: W × n
  std::size_t fixed_per_worker = 0;
  std::size_t fixed_shared = 0;
};

Layout make_layout(int width, int height, int max_disparity, int threads) {
  Layout l;
  l.n = padded_levels(max_disparity);
  l.per_band = threads >= 2 ? 2 : 1;
  l.concurrent = std::max(1, threads / 2);
  l.unit = static_cast<std::size_t>(width) * static_cast<std::size_t>(l.n);
  const auto w = static_cast<std::size_t>(width);
  const std::size_t vec = w * static_cast<std::size_t>(l.n + 2);
  // Per pass: 3 paths × (prev + cur) vectors and minima, the completed row's sum, the winners.
  l.fixed_per_worker = 2 * (6 * vec * 2 + 6 * w * 2 + l.unit * 2 + w * 8);
  // Census of both images, the fill mark and the output's scratch.
  l.fixed_shared = w * static_cast<std::size_t>(height) * (16 + 1 + 4);
  return l;
}
}  // namespace

int SemiGlobal::band_rows(int width, int height) const {
  const Layout l = make_layout(width, height, max_disparity_, threads_);
  const std::size_t budget = static_cast<std::size_t>(options_.memory_mib) << 20;
  const std::size_t per_worker =
      budget > l.fixed_shared ? (budget - l.fixed_shared) / static_cast<std::size_t>(l.concurrent)
                              : 0;
  // A band of h rows: cost for h (+ overlap) rows, one byte an entry; one sum, two bytes.
  const std::size_t per_row = l.unit * 3;
  const std::size_t whole = static_cast<std::size_t>(height) * per_row + l.fixed_per_worker;
  if (whole <= per_worker) return height;
  const std::size_t overlap =
      2 * static_cast<std::size_t>(options_.band_overlap_rows) * l.unit + l.fixed_per_worker;
  const std::size_t rows = per_worker > overlap ? (per_worker - overlap) / per_row : 0;
  return static_cast<int>(std::clamp<std::size_t>(rows, 8, static_cast<std::size_t>(height)));
}

std::size_t SemiGlobal::working_bytes(int width, int height) const {
  const Layout l = make_layout(width, height, max_disparity_, threads_);
  const int rows = band_rows(width, height);
  const int overlap = rows >= height ? 0 : 2 * options_.band_overlap_rows;
  const std::size_t per_worker = static_cast<std::size_t>(rows + overlap) * l.unit +
                                 static_cast<std::size_t>(rows) * l.unit * 2 + l.fixed_per_worker;
  const int bands = (height + rows - 1) / rows;
  return l.fixed_shared + per_worker * static_cast<std::size_t>(std::min(l.concurrent, bands));
}

void SemiGlobal::prepare(int width, int height) {
  if (width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  census_left_.resize(width, height);
  census_right_.resize(width, height);
  filled_.resize(width, height);
  filled_.fill(0);
  workers_.clear();
}

void SemiGlobal::compute(GrayView left, GrayView right, ImageView<std::uint16_t> out) {
  const int w = left.width();
  const int h = left.height();
  prepare(w, h);
  const SemiGlobalOptions& o = options_;
  const Layout lay = make_layout(w, h, max_disparity_, threads_);
  const int n = lay.n;
  const std::size_t unit = lay.unit;
  const std::size_t vec_len = static_cast<std::size_t>(n + 2);
  std::array<std::uint16_t, 256> p2_of_step{};
  for (int step = 0; step < 256; ++step) {
    p2_of_step[static_cast<std::size_t>(step)] =
        static_cast<std::uint16_t>(sgm_jump_penalty(o.p1, o.p2, o.p2_adaptation, step));
  }

  // Census of both images, split over two threads when there are; of the images smoothed
  // first when asked (texture near the Nyquist frequency aliases census at whole disparities).
  run_parallel(std::min(threads_, 2), [&](int i) {
    auto one = [&](GrayView image, cv::Mat& smoothed, Image<std::uint64_t>& census) {
      if (o.prefilter_sigma_px > 0) {
        cv::GaussianBlur(as_mat(image), smoothed, cv::Size(0, 0), o.prefilter_sigma_px);
        census_transform(as_view<std::uint8_t>(std::as_const(smoothed)), o.census, census.view());
      } else {
        census_transform(image, o.census, census.view());
      }
    };
    if (i == 0) one(left, smoothed_left_, census_left_);
    if (i == 1 || threads_ < 2) one(right, smoothed_right_, census_right_);
  });

  const int rows = band_rows(w, h);
  const int band_count = (h + rows - 1) / rows;
  const int band_height = (h + band_count - 1) / band_count;
  const int overlap = band_count > 1 ? o.band_overlap_rows : 0;
  const int concurrent = std::min(lay.concurrent, band_count);
  const int per_band = lay.per_band;
  while (static_cast<int>(workers_.size()) < concurrent) {
    workers_.push_back(std::make_unique<Worker>());
  }
  const int path_count = o.paths == 8 ? 3 : 1;  // per pass, besides the horizontal one

  auto ensure = [](auto& v, std::size_t size) {
    if (v.size() < size) v.resize(size);
  };
  struct Band {
    int y0, y1;  // the band's own rows
    int ys, ye;  // with the overlap rows where its vertical paths start
    int mid;     // the downward pass completes rows [mid, y1), the upward one [y0, mid)
  };

  // Winner takes all over one row's aggregated costs `s`, with the uniqueness, sub-pixel and
  // left–right steps.
  auto select_row = [&](Worker::Pass& ps, int y, const std::uint16_t* s) {
    std::uint16_t* o_row = out.row(y);
    for (int x = 0; x < w; ++x) {
      o_row[x] = select_disparity(s + static_cast<std::size_t>(x) * n,
                                  std::min(max_disparity_, x), o, &ps.level[x]);
    }
    if (o.lr_max_diff < 0) return;
    right_winners(s, w, n, max_disparity_, ps.right_cost.data(), ps.right_level.data());
    for (int x = 0; x < w; ++x) {
      if (o_row[x] == 0) continue;
      const int d = ps.level[x];
      if (std::abs(ps.right_level[x - d] - d) > o.lr_max_diff) o_row[x] = 0;
    }
  };

  // One pass over a band's rows: downward (dir = +1: paths from above and from the left) or
  // upward (dir = −1: paths from below and from the right). Vertical and diagonal paths start
  // `overlap` rows outside the band, so that they arrive with some history; only the band's own
  // rows are summed. Of each band row, the pass that reaches it first stores its four paths'
  // sum; the other adds its own four to that sum in a row buffer and picks the row's winners
  // while the row is still in the cache, so the whole sum is written once and read once. The
  // downward pass stores rows [y0, mid) and completes [mid, y1), the upward pass the other way
  // round; a pass waits before a row it completes until the other has stored it. On two threads
  // the passes run side by side (mid halfway: each stores while the other reaches the rows it
  // completes), on one the downward pass runs first with mid = y1.
  auto run_pass = [&](Worker& wk, int dir, const Band& band) {
    Worker::Pass& ps = wk.pass[dir > 0 ? 0 : 1];
    const Worker::Pass& other = wk.pass[dir > 0 ? 1 : 0];
    const std::size_t vsize = static_cast<std::size_t>(w) * vec_len;
    for (int k = 0; k < path_count; ++k) {
      ensure(ps.prev[k], vsize);
      ensure(ps.cur[k], vsize);
      ensure(ps.prev_min[k], static_cast<std::size_t>(w));
      ensure(ps.cur_min[k], static_cast<std::size_t>(w));
    }
    ensure(ps.row_prev, vec_len);
    ensure(ps.row_cur, vec_len);
    ensure(ps.row_sum, unit);
    ensure(ps.level, static_cast<std::size_t>(w));
    ensure(ps.right_level, static_cast<std::size_t>(w));
    ensure(ps.right_cost, static_cast<std::size_t>(w));
    if (ps.zero.size() != vec_len) {
      ps.zero.assign(vec_len, 0);
      ps.zero.front() = kPad;
      ps.zero.back() = kPad;
    }
    // Pads of every path vector; the values in between are written before they are read.
    for (int k = 0; k < path_count; ++k) {
      for (auto* buf : {&ps.prev[k], &ps.cur[k]}) {
        for (int x = 0; x < w; ++x) {
          (*buf)[static_cast<std::size_t>(x) * vec_len] = kPad;
          (*buf)[static_cast<std::size_t>(x) * vec_len + vec_len - 1] = kPad;
        }
      }
    }
    ps.row_prev.front() = ps.row_prev.back() = kPad;
    ps.row_cur.front() = ps.row_cur.back() = kPad;
    const std::uint16_t* zero = ps.zero.data() + 1;
    // Predecessor column offsets of the vertical path and the two diagonals.
    const int dx_of[3] = {0, -1, 1};
    const int start = dir > 0 ? band.ys : band.ye - 1;
    const int stop = dir > 0 ? band.y1 : band.y0 - 1;
    for (int y = start; y != stop; y += dir) {
      const bool in_band = y >= band.y0 && y < band.y1;
      const bool completes = in_band && (dir > 0 ? y >= band.mid : y < band.mid);
      const bool path_start = y == start;
      std::uint16_t* stored =
          in_band ? wk.sum.data() + static_cast<std::size_t>(y - band.y0) * unit : nullptr;
      if (completes) {
        // Until the other pass has stored row y.
        int seen = other.stored.load(std::memory_order_acquire);
        while (dir > 0 ? seen > y : seen <= y) {
          other.stored.wait(seen, std::memory_order_acquire);
          seen = other.stored.load(std::memory_order_acquire);
        }
      }
      PathRow pr{};
      pr.cost = wk.cost.data() + static_cast<std::size_t>(y - band.ys) * unit;
      for (int k = 0; k < path_count; ++k) {
        pr.dx[k] = dir > 0 ? dx_of[k] : -dx_of[k];
        pr.prev[k] = ps.prev[k].data();
        pr.prev_min[k] = ps.prev_min[k].data();
        pr.cur[k] = ps.cur[k].data();
        pr.cur_min[k] = ps.cur_min[k].data();
      }
      pr.sum = completes ? ps.row_sum.data() : stored;
      pr.base = stored;
      pr.zero = zero;
      pr.img = left.row(y);
      pr.img_prev = path_start ? nullptr : left.row(y - dir);
      pr.width = w;
      pr.n = n;
      pr.stride = static_cast<int>(vec_len);
      pr.p1 = o.p1;
      pr.p2_of_step = p2_of_step.data();
      path_row_any(!in_band ? SumMode::kNone : (completes ? SumMode::kAddFrom : SumMode::kStore),
                   path_count, pr);
      for (int k = 0; k < path_count; ++k) {
        std::swap(ps.prev[k], ps.cur[k]);
        std::swap(ps.prev_min[k], ps.cur_min[k]);
      }
      if (!in_band) continue;
      horizontal_row_add(pr, dir, ps.row_prev.data(), ps.row_cur.data());
      if (completes) {
        select_row(ps, y, ps.row_sum.data());
      } else {
        ps.stored.store(dir > 0 ? y + 1 : y, std::memory_order_release);
        ps.stored.notify_all();
      }
    }
  };

  auto run_band_group = [&](int first_band) {
    const int group = std::min(concurrent, band_count - first_band);
    std::vector<Band> bands;
    for (int b = 0; b < group; ++b) {
      Band band{};
      band.y0 = (first_band + b) * band_height;
      band.y1 = std::min(h, band.y0 + band_height);
      band.ys = std::max(0, band.y0 - overlap);
      band.ye = std::min(h, band.y1 + overlap);
      band.mid = per_band == 2 ? (band.y0 + band.y1) / 2 : band.y1;
      bands.push_back(band);
      Worker& wk = *workers_[static_cast<std::size_t>(b)];
      ensure(wk.cost, static_cast<std::size_t>(band.ye - band.ys) * unit);
      ensure(wk.sum, static_cast<std::size_t>(band.y1 - band.y0) * unit);
      wk.pass[0].stored.store(band.y0);
      wk.pass[1].stored.store(band.y1);
    }
    // Tasks: per band, its `per_band` threads.
    const int tasks = group * per_band;
    run_parallel(tasks, [&](int t) {
      const Band& band = bands[static_cast<std::size_t>(t / per_band)];
      const int part = t % per_band;
      const int span = band.ye - band.ys;
      const int r0 = band.ys + span * part / per_band;
      const int r1 = band.ys + span * (part + 1) / per_band;
      Worker& wk = *workers_[static_cast<std::size_t>(t / per_band)];
      // Left lo, hi; right lo, hi; the right row and its lo, hi reversed.
      std::vector<std::uint8_t> scratch(static_cast<std::size_t>(7 * w));
      std::uint8_t* left_lo = scratch.data();
      std::uint8_t* left_hi = left_lo + w;
      std::uint8_t* right_lo = left_hi + w;
      std::uint8_t* right_hi = right_lo + w;
      std::uint8_t* right_rev = right_hi + w;
      std::uint8_t* right_lo_rev = right_rev + w;
      std::uint8_t* right_hi_rev = right_lo_rev + w;
      const IntensityRows in{nullptr,      left_lo,      left_hi,           right_rev,
                             right_lo_rev, right_hi_rev, o.intensity_weight, o.intensity_cap};
      for (int y = r0; y < r1; ++y) {
        std::uint8_t* c = wk.cost.data() + static_cast<std::size_t>(y - band.ys) * unit;
        census_cost_row(census_left_.row(y), census_right_.row(y), w, max_disparity_, n, c);
        if (in.weight == 0) continue;
        const std::uint8_t* r = right.row(y);
        bt_interpolated_range(left.row(y), w, left_lo, left_hi);
        bt_interpolated_range(r, w, right_lo, right_hi);
        for (int k = 0; k < w; ++k) {
          right_rev[w - 1 - k] = r[k];
          right_lo_rev[w - 1 - k] = right_lo[k];
          right_hi_rev[w - 1 - k] = right_hi[k];
        }
        IntensityRows row = in;
        row.left = left.row(y);
        add_intensity_row(row, w, max_disparity_, n, c);
      }
    });
    run_parallel(tasks, [&](int t) {
      const Band& band = bands[static_cast<std::size_t>(t / per_band)];
      Worker& wk = *workers_[static_cast<std::size_t>(t / per_band)];
      if (per_band == 1) {
        run_pass(wk, +1, band);
        run_pass(wk, -1, band);
      } else {
        run_pass(wk, t % 2 == 0 ? +1 : -1, band);
      }
    });
  };
  for (int b = 0; b < band_count; b += concurrent) run_band_group(b);

  // Post-processing on the whole image, with OpenCV's filters (a 3×3 median works on 16-bit).
  // The Mats are members so that their memory is reused from frame to frame.
  cv::Mat disp = as_mat(out);
  if (o.median == MedianMode::k3x3) {
    cv::medianBlur(disp, median_, 3);
    median_.copyTo(disp);
  }
  if (o.speckle_window_size > 0) {
    // filterSpeckles works on signed 16-bit; our values are at most 255 × 16 and fit.
    disp.convertTo(signed16_, CV_16S);
    cv::filterSpeckles(signed16_, 0, o.speckle_window_size, o.speckle_range_px * 16,
                       speckle_buffer_);
    signed16_.convertTo(disp, CV_16U);
  }
  if (o.fill == FillMode::kBackground) {
    fill_missing_background(out, o.fill_max_width_px, filled_.view());
  } else {
    filled_.fill(0);
  }
}

}  // namespace stereomap::stereo
