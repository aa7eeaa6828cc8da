#include "stereomap/stereo/semi_global.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <barrier>
#include <condition_variable>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <utility>

#include "stereomap/core/cv_interop.h"
#include "stereomap/stereo/birchfield_tomasi.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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

// 0, 1, …, 31 as 16-bit lanes, and the same reversed.
alignas(64) constexpr std::uint16_t kLanes32[32] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10,
                                                    11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
                                                    22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
alignas(64) constexpr std::uint16_t kReversed32[32] = {31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21,
                                                       20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10,
                                                       9,  8,  7,  6,  5,  4,  3,  2,  1,  0};

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(STEREOMAP_NO_TARGET_CLONES)
#define STEREOMAP_SGM_X86 1
#define STEREOMAP_SGM_CLONES __attribute__((target_clones("avx2", "default")))
#define STEREOMAP_SGM_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#define STEREOMAP_SGM_AVX2 __attribute__((target("avx2")))
#define STEREOMAP_SGM_AVX512VL __attribute__((target("avx2,avx512f,avx512vl,avx512bw")))
#define STEREOMAP_SGM_AVX512 \
  __attribute__((target("avx2,avx512f,avx512bw,avx512vl,avx512vpopcntdq")))
#else
#define STEREOMAP_SGM_X86 0
#define STEREOMAP_SGM_CLONES
#define STEREOMAP_SGM_POPCNT_CLONES
#endif

// What a pixel's path step does with the sum of its paths: nothing (a row outside the band),
// store it (the pass that reaches the row first; kStream with non-temporal stores, for a pass
// whose sums another thread completes: `sum` then on a 32-byte boundary), or store it added to
// the sum that the other pass left there (`base`: the pass that completes the row).
enum class SumMode { kNone, kStore, kStream, kAddFrom };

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
  int dir;                          // the horizontal path's direction: +1 rightwards, −1 leftwards
  std::uint16_t* horizontal[2];     // its two vectors of `stride` entries, pads set
};

// One path of a pixel's step: the predecessor's vector (level 0; entries −1 and n are kPad) and
// minimum, the jump penalty, and where the pixel's vector goes.
struct PathInput {
  const std::uint16_t* prev;
  std::uint16_t prev_min;
  std::uint16_t p2;
  std::uint16_t* cur;
};

// The row loops (semi_global_paths.inc) are compiled twice, once per path step: the portable
// loop, and under a target pragma (GCC's, or clang's attribute pragma) the AVX2 one. Each
// namespace defines path_step and includes the loops, so that there is one copy of them and
// everything inlines within a target.
namespace portable {

// One step of K paths (eq. 13 above) for all n levels of a pixel: writes each path's vector,
// its minimum to mins[k], and stores or adds the paths' sum to `sum` (see SumMode). The sums are
// modulo 2^16 like the paths (they never wrap: see kPad), so the order of adding is free: here
// path by path, one plain loop over d each, which compilers vectorise (the AVX2 version below
// steps all paths in one loop instead).
template <SumMode kSum, int K>
[[gnu::always_inline]] inline void path_steps(const std::uint8_t* c, const PathInput* in,
                                              std::uint16_t p1, std::uint16_t* sum,
                                              const std::uint16_t* base, int n,
                                              std::uint16_t* mins) {
  for (int k = 0; k < K; ++k) {
    const std::uint16_t* prev = in[k].prev;
    std::uint16_t* cur = in[k].cur;
    const std::uint16_t prev_min = in[k].prev_min;
    const auto jump = static_cast<std::uint16_t>(prev_min + in[k].p2);
    std::uint16_t lowest = kPad;
    for (int d = 0; d < n; ++d) {
      const auto slope = static_cast<std::uint16_t>(std::min(prev[d - 1], prev[d + 1]) + p1);
      const std::uint16_t best = std::min(std::min(prev[d], jump), slope);
      const auto v = static_cast<std::uint16_t>(c[d] + best - prev_min);
      cur[d] = v;
      lowest = std::min(lowest, v);
      if constexpr (kSum == SumMode::kStore || kSum == SumMode::kStream) {
        sum[d] = k == 0 ? v : static_cast<std::uint16_t>(sum[d] + v);
      }
      if constexpr (kSum == SumMode::kAddFrom) {
        sum[d] = static_cast<std::uint16_t>((k == 0 ? base[d] : sum[d]) + v);
      }
    }
    mins[k] = lowest;
  }
}

#include "stereomap/stereo/semi_global_paths.inc"

}  // namespace portable

#if STEREOMAP_SGM_X86
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2")
#endif
namespace avx2 {

#include "stereomap/stereo/semi_global_steps.inc"
#include "stereomap/stereo/semi_global_paths.inc"

}  // namespace avx2
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif

#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,avx512f,avx512vl,avx512bw"))), \
                             apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,avx512f,avx512vl,avx512bw")
#endif
namespace avx512 {

#define STEREOMAP_SGM_STEPS_512 1
#include "stereomap/stereo/semi_global_steps.inc"
#undef STEREOMAP_SGM_STEPS_512
#include "stereomap/stereo/semi_global_paths.inc"

}  // namespace avx512
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif

// The row functions, each instantiation once: portable (cloned for AVX2 so that the compiler
// vectorises it there too) and with the AVX2 steps. Rows outside the band step their vertical
// and diagonal paths only; band rows add the horizontal path and store or complete the sum.
#define STEREOMAP_SGM_ROWS(attr, ns, suffix)                                                     \
  attr void rows_none1##suffix(const PathRow& r) { ns::path_row<SumMode::kNone, 1, false>(r); }  \
  attr void rows_store1##suffix(const PathRow& r) { ns::path_row<SumMode::kStore, 1, true>(r); } \
  attr void rows_stream1##suffix(const PathRow& r) { ns::path_row<SumMode::kStream, 1, true>(r); } \
  attr void rows_from1##suffix(const PathRow& r) { ns::path_row<SumMode::kAddFrom, 1, true>(r); } \
  attr void rows_none3##suffix(const PathRow& r) { ns::path_row<SumMode::kNone, 3, false>(r); }  \
  attr void rows_store3##suffix(const PathRow& r) { ns::path_row<SumMode::kStore, 3, true>(r); } \
  attr void rows_stream3##suffix(const PathRow& r) { ns::path_row<SumMode::kStream, 3, true>(r); } \
  attr void rows_from3##suffix(const PathRow& r) { ns::path_row<SumMode::kAddFrom, 3, true>(r); }
STEREOMAP_SGM_ROWS(STEREOMAP_SGM_CLONES, portable, )
#if STEREOMAP_SGM_X86
STEREOMAP_SGM_ROWS(STEREOMAP_SGM_AVX2, avx2, _avx2)
STEREOMAP_SGM_ROWS(STEREOMAP_SGM_AVX512VL, avx512, _avx512)
#endif
#undef STEREOMAP_SGM_ROWS

// One row of a pass: `mode` kNone outside the band (vertical and diagonal paths only), else
// with the horizontal path too.
void path_row_any(SumMode mode, int paths, const PathRow& r, SgmKernels kernels) {
  const bool three = paths == 3;
#if STEREOMAP_SGM_X86
  if (kernels >= SgmKernels::kAvx512) {
    if (mode == SumMode::kNone) return three ? rows_none3_avx512(r) : rows_none1_avx512(r);
    if (mode == SumMode::kStore) return three ? rows_store3_avx512(r) : rows_store1_avx512(r);
    if (mode == SumMode::kStream) return three ? rows_stream3_avx512(r) : rows_stream1_avx512(r);
    return three ? rows_from3_avx512(r) : rows_from1_avx512(r);
  }
  if (kernels >= SgmKernels::kAvx2) {
    if (mode == SumMode::kNone) return three ? rows_none3_avx2(r) : rows_none1_avx2(r);
    if (mode == SumMode::kStore) return three ? rows_store3_avx2(r) : rows_store1_avx2(r);
    if (mode == SumMode::kStream) return three ? rows_stream3_avx2(r) : rows_stream1_avx2(r);
    return three ? rows_from3_avx2(r) : rows_from1_avx2(r);
  }
#else
  (void)kernels;
#endif
  if (mode == SumMode::kNone) return three ? rows_none3(r) : rows_none1(r);
  if (mode == SumMode::kStore) return three ? rows_store3(r) : rows_store1(r);
  if (mode == SumMode::kStream) return three ? rows_stream3(r) : rows_stream1(r);
  return three ? rows_from3(r) : rows_from1(r);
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

#if STEREOMAP_SGM_X86
// census_cost_row with AVX-512 VPOPCNTDQ, 16 levels a step, from the right row's census stored
// reversed and padded (right_rev[W − 1 − k] = census_R(k), n entries more after it), so that the
// search over d reads forwards: right pixel x − d sits at W − 1 − x + d.
STEREOMAP_SGM_AVX512 void census_cost_row_avx512(const std::uint64_t* cl,
                                                  const std::uint64_t* right_rev, int width,
                                                  int max_disparity, int n, std::uint8_t* out) {
  const __m128i invalid = _mm_set1_epi8(static_cast<char>(kSgmInvalidCost));
  const __m128i lanes = _mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int x = 0; x < width; ++x) {
    std::uint8_t* c = out + static_cast<std::ptrdiff_t>(x) * n;
    const std::uint64_t* r = right_rev + (width - 1 - x);
    const __m512i l = _mm512_set1_epi64(static_cast<long long>(cl[x]));
    const __m128i top = _mm_set1_epi8(static_cast<char>(std::min(max_disparity, x)));
    for (int d = 0; d < n; d += 16) {
      const __m512i a = _mm512_popcnt_epi64(_mm512_xor_si512(l, _mm512_loadu_si512(r + d)));
      const __m512i b = _mm512_popcnt_epi64(_mm512_xor_si512(l, _mm512_loadu_si512(r + d + 8)));
      // (The zero-masked form: GCC 12's plain _mm512_cvtepi64_epi8 trips -Wmaybe-uninitialized.)
      const __m128i v = _mm_unpacklo_epi64(_mm512_maskz_cvtepi64_epi8(0xff, a),
                                           _mm512_maskz_cvtepi64_epi8(0xff, b));
      // Levels above min(D, x) (unsigned bytes: n ≤ 256).
      const __m128i level = _mm_add_epi8(lanes, _mm_set1_epi8(static_cast<char>(d)));
      const __mmask16 beyond = _mm_cmpgt_epu8_mask(level, top);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(c + d), _mm_mask_mov_epi8(v, beyond, invalid));
    }
  }
}
#endif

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

#if STEREOMAP_SGM_X86
// add_intensity_row with AVX2, 32 levels a step, on unsigned bytes: saturating differences give
// the max(0, ·) of the Birchfield–Tomasi ranges, and min(weight · m, cap) = min(weight ·
// min(m, q), cap) with q = ⌈cap / weight⌉, where weight · q < cap + weight ≤ 254 fits a byte
// (validate() bounds both). Levels above top get nothing added. A step may run up to 31 bytes
// past the pixel's n levels (into the next pixel's, adding 0 there): the cost row and the
// reversed right rows are padded by 32 bytes.
STEREOMAP_SGM_AVX2 void add_intensity_row_avx2(const IntensityRows& in, int width,
                                               int max_disparity, int n, std::uint8_t* out) {
  const __m256i lanes = _mm256_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16,
                                         17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30,
                                         31);
  using avx2::bytes;
  const __m256i q = bytes((in.cap + in.weight - 1) / in.weight);
  const __m256i cap = bytes(in.cap);
  const __m256i weight = _mm256_set1_epi16(static_cast<short>(in.weight));
  const __m256i zero = _mm256_setzero_si256();
  for (int x = 0; x < width; ++x) {
    std::uint8_t* c = out + static_cast<std::ptrdiff_t>(x) * n;
    const int top = std::min(max_disparity, x);
    const __m256i lv = bytes(in.left[x]);
    const __m256i llo = bytes(in.left_lo[x]);
    const __m256i lhi = bytes(in.left_hi[x]);
    const std::ptrdiff_t base = width - 1 - x;
    for (int d = 0; d <= top; d += 32) {
      const std::ptrdiff_t k = base + d;
      const __m256i r = avx2::load(in.right_rev + k);
      const __m256i a = _mm256_max_epu8(_mm256_subs_epu8(lv, avx2::load(in.right_hi_rev + k)),
                                        _mm256_subs_epu8(avx2::load(in.right_lo_rev + k), lv));
      const __m256i b = _mm256_max_epu8(_mm256_subs_epu8(r, lhi), _mm256_subs_epu8(llo, r));
      const __m256i m = _mm256_min_epu8(_mm256_min_epu8(a, b), q);
      // weight · m in 16-bit halves (lane-wise unpack and pack keep the order).
      const __m256i lo = _mm256_mullo_epi16(_mm256_unpacklo_epi8(m, zero), weight);
      const __m256i hi = _mm256_mullo_epi16(_mm256_unpackhi_epi8(m, zero), weight);
      __m256i term = _mm256_min_epu8(_mm256_packus_epi16(lo, hi), cap);
      if (d + 31 > top) {
        // Only levels d ≤ top (unsigned: max(level, top) == top).
        const __m256i level = _mm256_add_epi8(lanes, bytes(d));
        const __m256i top_v = bytes(top);
        term = _mm256_and_si256(term, _mm256_cmpeq_epi8(_mm256_max_epu8(level, top_v), top_v));
      }
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(c + d),
                          _mm256_adds_epu8(avx2::load(c + d), term));
    }
  }
}
#endif

#if STEREOMAP_SGM_X86
// add_intensity_row_avx2 with 64 levels a 512-bit step, the same byte arithmetic; levels above
// top masked. A step may run up to 63 bytes past the pixel's n levels (adding 0 there): the cost
// row and the reversed right rows are padded by 64 bytes.
STEREOMAP_SGM_AVX512 void add_intensity_row_avx512(const IntensityRows& in, int width,
                                                   int max_disparity, int n, std::uint8_t* out) {
  const __m512i q = _mm512_set1_epi8(static_cast<char>((in.cap + in.weight - 1) / in.weight));
  const __m512i cap = _mm512_set1_epi8(static_cast<char>(in.cap));
  const __m512i weight = _mm512_set1_epi16(static_cast<short>(in.weight));
  const __m512i zero = _mm512_setzero_si512();
  for (int x = 0; x < width; ++x) {
    std::uint8_t* c = out + static_cast<std::ptrdiff_t>(x) * n;
    const int top = std::min(max_disparity, x);
    const __m512i lv = _mm512_set1_epi8(static_cast<char>(in.left[x]));
    const __m512i llo = _mm512_set1_epi8(static_cast<char>(in.left_lo[x]));
    const __m512i lhi = _mm512_set1_epi8(static_cast<char>(in.left_hi[x]));
    const std::ptrdiff_t base = width - 1 - x;
    for (int d = 0; d <= top; d += 64) {
      const std::ptrdiff_t k = base + d;
      const __m512i r = _mm512_loadu_si512(in.right_rev + k);
      const __m512i a =
          _mm512_max_epu8(_mm512_subs_epu8(lv, _mm512_loadu_si512(in.right_hi_rev + k)),
                          _mm512_subs_epu8(_mm512_loadu_si512(in.right_lo_rev + k), lv));
      const __m512i b = _mm512_max_epu8(_mm512_subs_epu8(r, lhi), _mm512_subs_epu8(llo, r));
      const __m512i m = _mm512_min_epu8(_mm512_min_epu8(a, b), q);
      const __m512i lo = _mm512_mullo_epi16(_mm512_unpacklo_epi8(m, zero), weight);
      const __m512i hi = _mm512_mullo_epi16(_mm512_unpackhi_epi8(m, zero), weight);
      // Levels d + j ≤ top only (at most 63 + 191 < 256: unsigned bytes).
      const __mmask64 keep = top - d >= 63 ? ~__mmask64{0} : (__mmask64{2} << (top - d)) - 1;
      const __m512i term = _mm512_maskz_min_epu8(keep, _mm512_packus_epi16(lo, hi), cap);
      _mm512_storeu_si512(c + d, _mm512_adds_epu8(_mm512_loadu_si512(c + d), term));
    }
  }
}
#endif

// No right winner yet: cost 0xffff, level 0, for `count` entries.
void reset_right_winners(std::uint16_t* cost, std::uint16_t* level, int count) {
  std::fill(cost, cost + count, std::uint16_t{0xffff});
  std::fill(level, level + count, std::uint16_t{0});
}

// The right image's winners from the left image's aggregated costs of one row: right pixel xr
// sees left pixel xr + d at level d, so its cost for d is s[(xr + d)·n + d]. Walking left pixels
// x and their levels d in increasing order and keeping only strictly smaller costs gives the
// lowest level of a tie, as the left winner does; each x touches right pixels x − top..x.
STEREOMAP_SGM_CLONES void right_winners(const std::uint16_t* s, int width, int n, int max_disparity,
                                        std::uint16_t* cost, std::uint16_t* level) {
  reset_right_winners(cost, level, width);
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

#if STEREOMAP_SGM_X86
// right_winners with AVX2, 16 levels of a left pixel a step: levels d..d + 15 of left pixel x
// are right pixels x − d − 15..x − d, so the costs are reversed to ascending right pixels and
// compared with those pixels' best so far (strictly smaller wins, as in the plain loop). Levels
// above top count as 0xffff and never win. `cost` and `level` have 16 entries of padding before
// index 0 (the lanes that fall there are beyond top).
STEREOMAP_SGM_AVX2 void right_winners_avx2(const std::uint16_t* s, int width, int n,
                                           int max_disparity, std::uint16_t* cost,
                                           std::uint16_t* level) {
  reset_right_winners(cost - 16, level - 16, width + 16);
  const __m256i lanes = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  // Reverses the 16 lanes: the 128-bit halves swapped, then the words within each half.
  const __m256i reverse_words = _mm256_setr_epi8(14, 15, 12, 13, 10, 11, 8, 9, 6, 7, 4, 5, 2, 3,
                                                 0, 1, 14, 15, 12, 13, 10, 11, 8, 9, 6, 7, 4, 5,
                                                 2, 3, 0, 1);
  for (int x = 0; x < width; ++x) {
    const std::uint16_t* sx = s + static_cast<std::ptrdiff_t>(x) * n;
    const int top = std::min(max_disparity, x);
    const __m256i top_v = _mm256_set1_epi16(static_cast<short>(top));
    for (int d = 0; d <= top; d += 16) {
      // Lane j: level d + 15 − j, right pixel x − d − 15 + j.
      const __m256i levels = _mm256_sub_epi16(_mm256_set1_epi16(static_cast<short>(d + 15)), lanes);
      const __m256i ahead = avx2::load(sx + d);
      __m256i v = _mm256_shuffle_epi8(_mm256_permute4x64_epi64(ahead, 0x4e), reverse_words);
      v = _mm256_or_si256(v, _mm256_cmpgt_epi16(levels, top_v));
      auto* rc = reinterpret_cast<__m256i*>(cost + (x - d - 15));
      auto* rl = reinterpret_cast<__m256i*>(level + (x - d - 15));
      const __m256i old = _mm256_loadu_si256(rc);
      const __m256i lower = _mm256_min_epu16(old, v);
      const __m256i kept = _mm256_cmpeq_epi16(lower, old);
      _mm256_storeu_si256(rc, lower);
      _mm256_storeu_si256(rl, _mm256_blendv_epi8(levels, _mm256_loadu_si256(rl), kept));
    }
  }
}
#endif

#if STEREOMAP_SGM_X86
// right_winners_avx2 with 32 levels a 512-bit vector (reversed with one VPERMW); `cost` and
// `level` have 32 entries of padding before index 0, and s 32 entries after its row.
STEREOMAP_SGM_AVX512 void right_winners_avx512(const std::uint16_t* s, int width, int n,
                                               int max_disparity, std::uint16_t* cost,
                                               std::uint16_t* level) {
  reset_right_winners(cost - 32, level - 32, width + 32);
  const __m512i lanes = _mm512_load_si512(kLanes32);
  const __m512i reverse = _mm512_load_si512(kReversed32);
  const __m512i ones = _mm512_set1_epi16(-1);
  for (int x = 0; x < width; ++x) {
    const std::uint16_t* sx = s + static_cast<std::ptrdiff_t>(x) * n;
    const int top = std::min(max_disparity, x);
    const __m512i top_v = _mm512_set1_epi16(static_cast<short>(top));
    for (int d = 0; d <= top; d += 32) {
      // Lane j: level d + 31 − j, right pixel x − d − 31 + j.
      const __m512i levels = _mm512_sub_epi16(_mm512_set1_epi16(static_cast<short>(d + 31)), lanes);
      __m512i v = _mm512_permutexvar_epi16(reverse, _mm512_loadu_si512(sx + d));
      v = _mm512_mask_mov_epi16(v, _mm512_cmpgt_epi16_mask(levels, top_v), ones);
      std::uint16_t* rc = cost + (x - d - 31);
      std::uint16_t* rl = level + (x - d - 31);
      const __m512i old = _mm512_loadu_si512(rc);
      const __m512i lower = _mm512_min_epu16(old, v);
      _mm512_storeu_si512(rc, lower);
      _mm512_mask_storeu_epi16(rl, _mm512_cmpneq_epu16_mask(lower, old), levels);
    }
  }
}
#endif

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

// The smallest cost of s[0..top] with its lowest level, and, when asked, the second best away
// from it (|Δd| > 1; 0xffff when there is none) for the uniqueness test.
struct Winner {
  std::uint16_t best;
  int level;
  std::uint16_t second;
};
using FindWinner = Winner (*)(const std::uint16_t* s, int top, bool second);

Winner find_winner(const std::uint16_t* s, int top, bool second) {
  const std::uint32_t key = min_key(s, top + 1);
  Winner w{static_cast<std::uint16_t>(key >> 8), static_cast<int>(key & 0xff), 0xffff};
  if (second) {
    const int d = w.level;
    w.second =
        std::min(min_of(s, 0, std::max(0, d - 1)), min_of(s, std::min(top + 1, d + 2), top + 1));
  }
  return w;
}

#if STEREOMAP_SGM_X86
// find_winner with AVX2 in one pass over 16 levels a vector, without branches. Lane k holds
// levels k, k + 16, …; per lane it keeps the smallest cost, its first level and the smallest
// cost of the lane's other levels. The winner is the smallest cost's lowest level; levels d ± 1
// lie in other lanes than d, so the second best is, over the lanes, the lane's second where the
// lane's own winner is d − 1, d or d + 1, and its smallest elsewhere. Levels above top count as
// 0xffff (no real sum is that large). s has a whole number of vectors past top.
[[gnu::always_inline]] STEREOMAP_SGM_AVX2 inline Winner find_winner_avx2(const std::uint16_t* s, int top, bool second) {
  const __m256i lanes = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m256i top_v = _mm256_set1_epi16(static_cast<short>(top));
  const __m256i sixteen = _mm256_set1_epi16(16);
  const int vectors = (top + 16) / 16;
  __m256i min1 = _mm256_set1_epi16(-1);
  __m256i min2 = min1;
  __m256i first = _mm256_setzero_si256();
  __m256i level = lanes;
  for (int i = 0; i < vectors; ++i) {
    const __m256i v =
        _mm256_or_si256(avx2::load(s + 16 * i), _mm256_cmpgt_epi16(level, top_v));
    const __m256i lower = _mm256_min_epu16(min1, v);
    min2 = _mm256_min_epu16(min2, _mm256_max_epu16(min1, v));
    // Where the minimum stayed, its level stays (the first of a tie is kept).
    first = _mm256_blendv_epi8(level, first, _mm256_cmpeq_epi16(lower, min1));
    min1 = lower;
    level = _mm256_add_epi16(level, sixteen);
  }
  using avx2::smallest;
  const std::uint16_t best = smallest(min1);
  // The lowest level among the lanes that hold the smallest cost.
  const __m256i holds = _mm256_cmpeq_epi16(min1, _mm256_set1_epi16(static_cast<short>(best)));
  const int d = smallest(_mm256_or_si256(first, _mm256_xor_si256(holds, _mm256_set1_epi16(-1))));
  Winner w{best, d, 0xffff};
  if (!second) return w;
  const __m256i near = _mm256_or_si256(
      _mm256_or_si256(_mm256_cmpeq_epi16(first, _mm256_set1_epi16(static_cast<short>(d - 1))),
                      _mm256_cmpeq_epi16(first, _mm256_set1_epi16(static_cast<short>(d)))),
      _mm256_cmpeq_epi16(first, _mm256_set1_epi16(static_cast<short>(d + 1))));
  w.second = smallest(_mm256_blendv_epi8(min1, min2, near));
  return w;
}
#endif

#if STEREOMAP_SGM_X86
// The smallest of 32 unsigned 16-bit lanes (zero-masked extracts: GCC 12's plain ones trip
// -Wmaybe-uninitialized).
STEREOMAP_SGM_AVX512 inline std::uint16_t smallest32(__m512i x) {
  return avx512::smallest(_mm256_min_epu16(_mm512_maskz_extracti64x4_epi64(0xff, x, 0),
                                           _mm512_maskz_extracti64x4_epi64(0xff, x, 1)));
}

// find_winner_avx2 with 32 levels a 512-bit vector: lane k holds levels k, k + 32, …; the same
// per-lane bests, first levels and seconds, so the same winner and second best. Reads whole
// vectors past top (the row being completed is padded by 32 entries).
[[gnu::always_inline]] STEREOMAP_SGM_AVX512 inline Winner find_winner_avx512(const std::uint16_t* s, int top, bool second) {
  const __m512i top_v = _mm512_set1_epi16(static_cast<short>(top));
  const __m512i step = _mm512_set1_epi16(32);
  const __m512i ones = _mm512_set1_epi16(-1);
  const int vectors = (top + 32) / 32;
  __m512i min1 = ones;
  __m512i min2 = ones;
  __m512i first = _mm512_setzero_si512();
  __m512i level = _mm512_load_si512(kLanes32);
  for (int i = 0; i < vectors; ++i) {
    const __m512i v = _mm512_mask_mov_epi16(_mm512_loadu_si512(s + 32 * i),
                                            _mm512_cmpgt_epu16_mask(level, top_v), ones);
    const __m512i lower = _mm512_min_epu16(min1, v);
    min2 = _mm512_min_epu16(min2, _mm512_max_epu16(min1, v));
    first = _mm512_mask_mov_epi16(level, _mm512_cmpeq_epu16_mask(lower, min1), first);
    min1 = lower;
    level = _mm512_add_epi16(level, step);
  }
  const std::uint16_t best = smallest32(min1);
  const __mmask32 holds = _mm512_cmpeq_epu16_mask(min1, _mm512_set1_epi16(static_cast<short>(best)));
  const int d = smallest32(_mm512_mask_mov_epi16(ones, holds, first));
  Winner w{best, d, 0xffff};
  if (!second) return w;
  const __mmask32 near =
      _mm512_cmpeq_epu16_mask(first, _mm512_set1_epi16(static_cast<short>(d - 1))) |
      _mm512_cmpeq_epu16_mask(first, _mm512_set1_epi16(static_cast<short>(d))) |
      _mm512_cmpeq_epu16_mask(first, _mm512_set1_epi16(static_cast<short>(d + 1)));
  w.second = smallest32(_mm512_mask_mov_epi16(min1, near, min2));
  return w;
}
#endif

// The winner of one pixel's aggregated costs s[0..top]: the smallest cost (the lowest level of
// a tie) unless it is at the search's end, its second best away from it (|Δd| > 1) for the
// uniqueness test, and the parabola's vertex for sub-pixel refinement. Returns disparity × 16,
// or 0 for no estimate.
[[gnu::always_inline]] inline std::uint16_t select_disparity(const std::uint16_t* s, int top,
                                                             const SemiGlobalOptions& o,
                                                             FindWinner find, int* level) {
  const Winner w = find(s, top, o.uniqueness_ratio > 0);
  const std::uint16_t best = w.best;
  const int d = w.level;
  *level = d;
  // A winner at the end of the search (D, or x near the left edge where the search is cut
  // short) may be a minimum that lies beyond it: no estimate, rather than a wrong one.
  if (d == top) return 0;
  if (o.uniqueness_ratio > 0) {
    const std::uint16_t second = w.second;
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

// The winners of one row of aggregated costs `s` (W × n) into `out`, their levels into `level`:
// written once, compiled per kernel level below so that the winner search inlines into the
// loop over the row's pixels (no call per pixel).
template <FindWinner kFind>
[[gnu::always_inline]] inline void left_winners_row(const std::uint16_t* s, int width, int n,
                                                    int max_disparity, const SemiGlobalOptions& o,
                                                    std::uint16_t* out, int* level) {
  for (int x = 0; x < width; ++x) {
    out[x] = select_disparity(s + static_cast<std::ptrdiff_t>(x) * n, std::min(max_disparity, x),
                              o, kFind, &level[x]);
  }
}
using LeftWinners = void (*)(const std::uint16_t*, int, int, int, const SemiGlobalOptions&,
                             std::uint16_t*, int*);
#define STEREOMAP_SGM_WINNERS(attr, find, name)                                                 \
  attr void name(const std::uint16_t* s, int width, int n, int max_disparity,                 \
                 const SemiGlobalOptions& o, std::uint16_t* out, int* level) {                 \
    left_winners_row<find>(s, width, n, max_disparity, o, out, level);                         \
  }
STEREOMAP_SGM_WINNERS(, find_winner, left_winners)
#if STEREOMAP_SGM_X86
STEREOMAP_SGM_WINNERS(STEREOMAP_SGM_AVX2, find_winner_avx2, left_winners_avx2)
STEREOMAP_SGM_WINNERS(STEREOMAP_SGM_AVX512, find_winner_avx512, left_winners_avx512)
#endif
#undef STEREOMAP_SGM_WINNERS

int resolve_threads(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace

// Threads kept from frame to frame. run(count, fn) calls fn(0) on the caller's thread and
// fn(1) … fn(count − 1) on the team's, all at once (a band's two passes wait for each other, so
// they must run side by side), and returns when every call has returned. Starting a thread costs
// about 70 µs here, several times a frame; and OpenCV keeps thread-local data for every thread
// that calls it, which threads made anew each frame leaked (the 10^5-frame soak,
// docs/reliability.md).
class SemiGlobal::Team {
 public:
  Team() = default;
  Team(const Team&) = delete;
  Team& operator=(const Team&) = delete;
  ~Team() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
    // threads_ joins them on destruction.
  }

  void run(int count, const std::function<void(int)>& fn) {
    if (count <= 1) {
      if (count == 1) fn(0);
      return;
    }
    while (static_cast<int>(threads_.size()) < count - 1) {
      const int index = static_cast<int>(threads_.size()) + 1;
      threads_.emplace_back([this, index, seen = generation_] { serve(index, seen); });
    }
    {
      const std::lock_guard lock(mutex_);
      task_ = &fn;
      count_ = count;
      pending_ = count - 1;
      ++generation_;
    }
    start_.notify_all();
    // An exception out of fn(0) would leave the team's threads running fn on a frame that is
    // gone: stop instead, as an exception on one of the team's threads does.
    [&fn]() noexcept { fn(0); }();
    std::unique_lock lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    task_ = nullptr;
  }

 private:
  // Thread `index`: each new generation, fn(index) if the task has that many calls.
  void serve(int index, std::uint64_t seen) {
    std::unique_lock lock(mutex_);
    for (;;) {
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (index >= count_) continue;
      const std::function<void(int)>* fn = task_;
      lock.unlock();
      (*fn)(index);
      lock.lock();
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(int)>* task_ = nullptr;
  int count_ = 0;
  int pending_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::vector<std::jthread> threads_;  // last: joined before the rest is destroyed
};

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

#if STEREOMAP_SGM_X86
namespace {
// census_transform with AVX2, 32 pixels a step. Each comparison gives a byte mask for 32 pixels
// at once (unsigned p < centre as signed compares of the values with the top bit flipped); its
// bit is ORed into one of 8 byte planes (bits 8j..8j+7 in plane j), and the planes are then
// transposed into the pixels' 64-bit words. Rows repeat their border pixels as in the plain
// version; the padded rows are 32 bytes longer for the last step's loads.
STEREOMAP_SGM_AVX2 void census_transform_avx2(GrayView image, CensusShape shape,
                                              ImageView<std::uint64_t> out) {
  const int rx = shape.width / 2;
  const int ry = shape.height / 2;
  const int w = image.width();
  const int h = image.height();
  const int pitch = w + 2 * rx + 32;
  // Every image row, padded with its border pixels and with the top bit flipped.
  std::vector<std::uint8_t> rows(static_cast<std::size_t>(pitch) * h);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = image.row(y);
    std::uint8_t* dst = rows.data() + static_cast<std::size_t>(y) * pitch;
    std::fill(dst, dst + rx, static_cast<std::uint8_t>(src[0] ^ 0x80));
    for (int k = 0; k < w; ++k) dst[rx + k] = static_cast<std::uint8_t>(src[k] ^ 0x80);
    std::fill(dst + rx + w, dst + pitch, static_cast<std::uint8_t>(src[w - 1] ^ 0x80));
  }
  const auto padded = [&](int y) {
    return rows.data() + static_cast<std::size_t>(std::clamp(y, 0, h - 1)) * pitch;
  };
  alignas(32) std::uint64_t tail[32];
  for (int y = 0; y < h; ++y) {
    std::uint64_t* o = out.row(y);
    for (int x = 0; x < w; x += 32) {
      const __m256i centre =
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(padded(y) + rx + x));
      __m256i plane[8];
      for (auto& p : plane) p = _mm256_setzero_si256();
      int bit = 0;
      for (int dy = 0; dy < shape.height; ++dy) {
        const std::uint8_t* row = padded(y + dy - ry) + x;
        for (int dx = 0; dx < shape.width; ++dx) {
          if (dx == rx && dy == ry) continue;
          const __m256i p = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row + dx));
          const __m256i darker = _mm256_cmpgt_epi8(centre, p);
          const __m256i mask = _mm256_set1_epi8(static_cast<char>(1 << (bit % 8)));
          plane[bit / 8] = _mm256_or_si256(plane[bit / 8], _mm256_and_si256(darker, mask));
          ++bit;
        }
      }
      // Transpose: bytes (P0..P7)[p] → the 64-bit word of pixel p.
      __m256i a[4][2], e[8], g[8];
      for (int k = 0; k < 4; ++k) {
        a[k][0] = _mm256_unpacklo_epi8(plane[2 * k], plane[2 * k + 1]);
        a[k][1] = _mm256_unpackhi_epi8(plane[2 * k], plane[2 * k + 1]);
      }
      for (int half = 0; half < 2; ++half) {
        // e: dwords of planes 0–3 (e[0..3]) and 4–7 (e[4..7]).
        for (int q = 0; q < 2; ++q) {
          e[4 * q + 2 * half] = _mm256_unpacklo_epi16(a[2 * q][half], a[2 * q + 1][half]);
          e[4 * q + 2 * half + 1] = _mm256_unpackhi_epi16(a[2 * q][half], a[2 * q + 1][half]);
        }
      }
      for (int k = 0; k < 4; ++k) {
        g[2 * k] = _mm256_unpacklo_epi32(e[k], e[4 + k]);
        g[2 * k + 1] = _mm256_unpackhi_epi32(e[k], e[4 + k]);
      }
      std::uint64_t* dst = x + 32 <= w ? o + x : tail;
      for (int k = 0; k < 4; ++k) {
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + 4 * k),
                            _mm256_permute2x128_si256(g[2 * k], g[2 * k + 1], 0x20));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + 16 + 4 * k),
                            _mm256_permute2x128_si256(g[2 * k], g[2 * k + 1], 0x31));
      }
      if (dst == tail) std::copy(tail, tail + (w - x), o + x);
    }
  }
}
}  // namespace
#endif

void census_transform(GrayView image, CensusWindow window, ImageView<std::uint64_t> out,
                      SgmKernels kernels) {
  assert(out.width() == image.width() && out.height() == image.height());
#if STEREOMAP_SGM_X86
  if (std::min(kernels, sgm_supported_kernels()) >= SgmKernels::kAvx2) {
    return census_transform_avx2(image, census_shape(window), out);
  }
#else
  (void)kernels;
#endif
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

namespace {

// The root of label a, halving the path on the way.
std::int32_t speckle_root(std::vector<std::int32_t>& parent, std::int32_t a) {
  while (parent[static_cast<std::size_t>(a)] != a) {
    const std::int32_t up = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
    parent[static_cast<std::size_t>(a)] = up;
    a = up;
  }
  return a;
}

// Joins the regions of labels a and b: the smaller root stays the root, so that parent[l] ≤ l.
std::int32_t speckle_join(std::vector<std::int32_t>& parent, std::int32_t a, std::int32_t b) {
  const std::int32_t ra = speckle_root(parent, a);
  const std::int32_t rb = speckle_root(parent, b);
  const std::int32_t low = std::min(ra, rb);
  parent[static_cast<std::size_t>(std::max(ra, rb))] = low;
  return low;
}

// Pass 1 of remove_speckles over rows [y0, y1) as an image of their own: a provisional label per
// estimate, from its left or upper neighbour where they join; where both join with different
// labels the two regions are one. `parent` and `size` start with label 0, no estimate.
void label_speckle_rows(ImageView<std::uint16_t> disparity, int y0, int y1, int max_diff,
                        std::int32_t* labels, std::vector<std::int32_t>& parent,
                        std::vector<std::int32_t>& size) {
  const int w = disparity.width();
  parent.assign(1, 0);
  size.assign(1, 0);
  for (int y = y0; y < y1; ++y) {
    const std::uint16_t* row = disparity.row(y);
    const std::uint16_t* up = y > y0 ? disparity.row(y - 1) : nullptr;
    std::int32_t* lab = labels + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    const std::int32_t* lab_up = lab - w;
    // The pixels of the current run of one label, counted here and added to its size when the
    // label changes (not an increment in memory per pixel, a chain through the store).
    std::int32_t run_label = 0;
    std::int32_t run = 0;
    int left = 0;               // the left neighbour's value, 0 at the row's start
    std::int32_t left_label = 0;
    for (int x = 0; x < w; ++x) {
      const int v = row[x];
      std::int32_t l = 0;
      if (v != 0) {
        if (left != 0 && std::abs(v - left) <= max_diff) l = left_label;
        if (up != nullptr && up[x] != 0 && std::abs(v - up[x]) <= max_diff) {
          const std::int32_t u = lab_up[x];
          if (l == 0) {
            l = u;
          } else if (u != l) {
            l = speckle_join(parent, l, u);
          }
        }
        if (l == 0) {
          l = static_cast<std::int32_t>(parent.size());
          parent.push_back(l);
          size.push_back(0);
        }
        if (l != run_label) {
          size[static_cast<std::size_t>(run_label)] += run;
          run_label = l;
          run = 0;
        }
        ++run;
      }
      lab[x] = l;
      left = v;
      left_label = l;
    }
    size[static_cast<std::size_t>(run_label)] += run;
  }
}

// Pass 2 over rows [y0, y1): clears each pixel whose label goes (goes[label] is 1; the lower
// half's `goes` starts at its labels' offset).
long clear_speckle_rows(ImageView<std::uint16_t> disparity, int y0, int y1,
                        const std::int32_t* labels, const std::int32_t* goes) {
  const int w = disparity.width();
  long cleared = 0;
  for (int y = y0; y < y1; ++y) {
    std::uint16_t* row = disparity.row(y);
    const std::int32_t* lab = labels + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x) {
      const std::int32_t g = goes[lab[x]];
      row[x] = g != 0 ? std::uint16_t{0} : row[x];
      cleared += g;
    }
  }
  return cleared;
}

}  // namespace

long remove_speckles(ImageView<std::uint16_t> disparity, int max_size, int max_diff,
                     SpeckleScratch& scratch, const RunBoth& both) {
  const int w = disparity.width();
  const int h = disparity.height();
  const int seam = h / 2;  // the lower half's first row
  const int from[3] = {0, seam, h};
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  scratch.labels.resize(pixels);
  std::int32_t* labels = scratch.labels.data();
  // At most a region per pixel: reserved once, so that the scratch memory has a bound (16 bytes
  // a pixel with the labels) and no half grows its arrays while the other runs.
  const std::size_t lower = static_cast<std::size_t>(w) * static_cast<std::size_t>(h - seam) + 1;
  for (auto* v : {&scratch.parent[0], &scratch.size[0]}) v->reserve(pixels + 2);
  for (auto* v : {&scratch.parent[1], &scratch.size[1]}) v->reserve(lower);
  const auto run = [&](const std::function<void(int)>& fn) {
    if (both) return both(fn);
    fn(0);
    fn(1);
  };
  run([&](int half) {
    label_speckle_rows(disparity, from[half], from[half + 1], max_diff, labels,
                       scratch.parent[half], scratch.size[half]);
  });
  // The lower half's labels after the upper's (its label l is offset + l; its label 0, no
  // estimate, becomes a region of none that never goes), then its regions joined to the upper's
  // where they touch across the seam.
  std::vector<std::int32_t>& parent = scratch.parent[0];
  std::vector<std::int32_t>& size = scratch.size[0];
  const auto offset = static_cast<std::int32_t>(parent.size());
  for (const std::int32_t p : scratch.parent[1]) parent.push_back(p + offset);
  size.insert(size.end(), scratch.size[1].begin(), scratch.size[1].end());
  if (seam > 0 && seam < h) {
    const std::uint16_t* up = disparity.row(seam - 1);
    const std::uint16_t* row = disparity.row(seam);
    const std::int32_t* lab_up = labels + static_cast<std::size_t>(seam - 1) * w;
    const std::int32_t* lab = labels + static_cast<std::size_t>(seam) * w;
    for (int x = 0; x < w; ++x) {
      if (row[x] != 0 && up[x] != 0 && std::abs(row[x] - up[x]) <= max_diff) {
        speckle_join(parent, lab_up[x], lab[x] + offset);
      }
    }
  }
  // Each label's root (its parent is smaller, so already resolved) and the sizes summed into
  // the roots; then, from the last label down so that a root is read before it is rewritten,
  // each label says whether its region goes (1) or stays (0).
  const std::size_t count = parent.size();
  for (std::size_t l = 1; l < count; ++l) {
    const auto r = parent[static_cast<std::size_t>(parent[l])];
    parent[l] = r;
    if (r != static_cast<std::int32_t>(l)) size[static_cast<std::size_t>(r)] += size[l];
  }
  for (std::size_t l = count; l-- > 1;) {
    size[l] = size[static_cast<std::size_t>(parent[l])] <= max_size ? 1 : 0;
  }
  size[0] = 0;  // no estimate: nothing to clear
  size[static_cast<std::size_t>(offset)] = 0;
  long cleared[2] = {0, 0};
  run([&](int half) {
    cleared[half] = clear_speckle_rows(disparity, from[half], from[half + 1], labels,
                                       size.data() + (half == 0 ? 0 : offset));
  });
  return cleared[0] + cleared[1];
}

// The buffers of one band: the sums that the pass that reaches a row first leaves there for the
// other, and per pass its path vectors, the current row's costs (each pass computes them for the
// rows it steps: cheaper than keeping a W × H × n cost volume in memory), the row it completes
// and the winners' scratch.
struct SemiGlobal::Worker {
  struct Pass {
    // Path vectors of the previous and the current row, W × (n + 2) with the pads, for the
    // vertical path and the two diagonals; one vector each for the row's horizontal path.
    std::vector<std::uint16_t> prev[3], cur[3];
    std::vector<std::uint16_t> prev_min[3], cur_min[3];
    std::vector<std::uint16_t> row_prev, row_cur;
    std::vector<std::uint16_t> zero;  // a start vector: zeros with pads
    // The row's matching costs, W × n, and their scratch (see cost_row in compute).
    std::vector<std::uint8_t> cost;
    std::vector<std::uint8_t> scratch;
    std::vector<std::uint64_t> census_rev;
    // The row being completed: the other pass's sum plus this pass's paths, W × n.
    std::vector<std::uint16_t> row_sum;
    std::vector<int> level;
    std::vector<std::uint16_t> right_level;
    std::vector<std::uint16_t> right_cost;
    // How far this pass has stored its sums: the downward pass, one past the last row stored
    // (counting up from the band's top); the upward pass, the last row stored (counting down
    // from the band's end).
    std::atomic<int> stored{0};
    // How many of the rows it leaves to the other pass (Band::hand_down, hand_up) it has
    // completed.
    std::atomic<int> handed{0};
  };
  std::vector<std::uint16_t> sum;
  // Both images' census of the rows [census_y0, census_y0 + height) that the band's passes step
  // (and a few beyond, for the window; those are not read).
  Image<std::uint64_t> census_left, census_right;
  int census_y0 = 0;
  Pass pass[2];
};

SgmKernels sgm_supported_kernels() {
#if STEREOMAP_SGM_X86
  static const SgmKernels best = [] {
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx2")) {
      return SgmKernels::kPortable;
    }
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512vpopcntdq")) {
      return SgmKernels::kAvx512;
    }
    return SgmKernels::kAvx2;
  }();
  return best;
#else
  return SgmKernels::kPortable;
#endif
}

std::string_view to_string(SgmKernels kernels) {
  switch (kernels) {
    case SgmKernels::kPortable:
      return "portable";
    case SgmKernels::kAvx2:
      return "avx2";
    case SgmKernels::kAvx512:
      break;
  }
  return "avx512";
}

SemiGlobal::SemiGlobal(int max_disparity, const SemiGlobalOptions& options)
    : max_disparity_(max_disparity),
      options_(options),
      threads_(resolve_threads(options.threads)),
      kernels_(sgm_supported_kernels()),
      team_(std::make_unique<Team>()) {}

void SemiGlobal::use_kernels(SgmKernels kernels) {
  kernels_ = std::min(kernels, sgm_supported_kernels());
}

SemiGlobal::~SemiGlobal() = default;

namespace {
// Sizes that decide the bands; shared by band_rows, working_bytes and compute.
struct Layout {
  int n = 0;             // padded levels
  int concurrent = 1;    // bands in flight at once
  int per_band = 1;      // threads per band: 2 when its two passes run side by side
  std::size_t unit = 0;  // entries per image row: W × n
  std::size_t per_row = 0;  // bytes per band row: its sums and both images' census
  int edge_rows = 0;        // census rows a band needs beyond its own: its overlap and window
  std::size_t census_row = 0;  // bytes of both images' census of one row
  std::size_t fixed_per_worker = 0;
  std::size_t fixed_shared = 0;
};

Layout make_layout(int width, int height, int max_disparity, int threads,
                   const SemiGlobalOptions& o) {
  Layout l;
  l.n = padded_levels(max_disparity);
  l.per_band = threads >= 2 ? 2 : 1;
  l.concurrent = std::max(1, threads / 2);
  l.unit = static_cast<std::size_t>(width) * static_cast<std::size_t>(l.n);
  const auto w = static_cast<std::size_t>(width);
  const std::size_t vec = w * static_cast<std::size_t>(l.n + 2);
  // Per pass (the buffers of Worker::Pass, as compute sizes them): 3 paths × (prev + cur)
  // vectors and minima; the horizontal path's two vectors and the start vector; the completed
  // row's sum and the row's costs, each padded; the costs' scratch and the reversed census row;
  // the winners' levels and the right image's winners. Per worker: the sums' pad and alignment.
  const std::size_t levels = static_cast<std::size_t>(l.n);
  const std::size_t per_pass = 6 * vec * 2 + 6 * w * 2 + 3 * (levels + 2) * 2 +
                               (l.unit + 32) * 2 + (l.unit + 64) + 7 * (w + 64) +
                               8 * (w + levels) + 4 * w + 2 * (w + 32) * 2;
  l.fixed_per_worker = 2 * per_pass + 64 * 2;
  // Each band holds the census of both images (8 bytes a pixel each) for the rows its passes
  // step, and the rows its window reaches beyond them.
  l.census_row = w * 16;
  l.per_row = l.unit * 2 + l.census_row;
  l.edge_rows = 2 * o.band_overlap_rows + 2 * (census_shape(o.census).height / 2);
  // Per pixel of the image: the fill mark (1 byte), the smoothed images (2), the median's output
  // (2) and the speckle removal's labels and regions (at most 16).
  // (The median's two rows more: its halves' windows, written apart; the speckle removal's six
  // entries more, its labels 0 and the seam's.)
  l.fixed_shared = w * static_cast<std::size_t>(height) * (1 + 2 + 2 + 16) + 2 * w * 2 + 6 * 4;
  return l;
}
}  // namespace

int SemiGlobal::band_rows(int width, int height) const {
  const Layout l = make_layout(width, height, max_disparity_, threads_, options_);
  const std::size_t budget = static_cast<std::size_t>(options_.memory_mib) << 20;
  const std::size_t per_worker =
      budget > l.fixed_shared ? (budget - l.fixed_shared) / static_cast<std::size_t>(l.concurrent)
                              : 0;
  // The whole image in one band: its sums and census, no overlap.
  const std::size_t whole = static_cast<std::size_t>(height) * l.per_row + l.fixed_per_worker;
  if (whole <= per_worker) return height;
  // A band of r rows: r rows of sums and r + edge_rows of census.
  const std::size_t fixed =
      l.fixed_per_worker + static_cast<std::size_t>(l.edge_rows) * l.census_row;
  const std::size_t rows = per_worker > fixed ? (per_worker - fixed) / l.per_row : 0;
  return static_cast<int>(std::clamp<std::size_t>(rows, 8, static_cast<std::size_t>(height)));
}

std::size_t SemiGlobal::working_bytes(int width, int height) const {
  const Layout l = make_layout(width, height, max_disparity_, threads_, options_);
  const int rows = band_rows(width, height);
  const int census_rows = rows == height ? height : std::min(height, rows + l.edge_rows);
  const std::size_t per_worker = static_cast<std::size_t>(rows) * l.unit * 2 +
                                 static_cast<std::size_t>(census_rows) * l.census_row +
                                 l.fixed_per_worker;
  const int bands = (height + rows - 1) / rows;
  return l.fixed_shared + per_worker * static_cast<std::size_t>(std::min(l.concurrent, bands));
}

std::size_t SemiGlobal::held_bytes() const {
  const auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  const auto mat = [](const cv::Mat& m) { return m.total() * m.elemSize(); };
  std::size_t total = filled_.capacity_bytes() + mat(smoothed_left_) + mat(smoothed_right_) +
                      mat(median_) + bytes(speckles_.labels);
  for (int half = 0; half < 2; ++half) {
    total += bytes(speckles_.parent[half]) + bytes(speckles_.size[half]);
  }
  for (const auto& wk : workers_) {
    total += bytes(wk->sum) + wk->census_left.capacity_bytes() + wk->census_right.capacity_bytes();
    for (const Worker::Pass& ps : wk->pass) {
      for (int k = 0; k < 3; ++k) {
        total += bytes(ps.prev[k]) + bytes(ps.cur[k]) + bytes(ps.prev_min[k]) + bytes(ps.cur_min[k]);
      }
      total += bytes(ps.row_prev) + bytes(ps.row_cur) + bytes(ps.zero) + bytes(ps.cost) +
               bytes(ps.scratch) + bytes(ps.census_rev) + bytes(ps.row_sum) + bytes(ps.level) +
               bytes(ps.right_level) + bytes(ps.right_cost);
    }
  }
  return total;
}

void SemiGlobal::prepare(int width, int height) {
  if (width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  filled_.resize(width, height);
  filled_.fill(0);
  workers_.clear();
}

void SemiGlobal::compute(GrayView left, GrayView right, ImageView<std::uint16_t> out) {
  const int w = left.width();
  const int h = left.height();
  prepare(w, h);
  const SemiGlobalOptions& o = options_;
  const Layout lay = make_layout(w, h, max_disparity_, threads_, options_);
  const int n = lay.n;
  const std::size_t unit = lay.unit;
  const std::size_t vec_len = static_cast<std::size_t>(n + 2);
  std::array<std::uint16_t, 256> p2_of_step{};
  for (int step = 0; step < 256; ++step) {
    p2_of_step[static_cast<std::size_t>(step)] =
        static_cast<std::uint16_t>(sgm_jump_penalty(o.p1, o.p2, o.p2_adaptation, step));
  }

  // The images smoothed first when asked (texture near the Nyquist frequency aliases census at
  // whole disparities), one on each of two threads when there are (the team's threads stay, so
  // OpenCV's thread-local data is made once).
  GrayView left_in = left, right_in = right;
  if (o.prefilter_sigma_px > 0) {
    team_->run(std::min(threads_, 2), [&](int i) {
      if (i == 0) {
        cv::GaussianBlur(as_mat(left), smoothed_left_, cv::Size(0, 0), o.prefilter_sigma_px);
      }
      if (i == 1 || threads_ < 2) {
        cv::GaussianBlur(as_mat(right), smoothed_right_, cv::Size(0, 0), o.prefilter_sigma_px);
      }
    });
    left_in = as_view<std::uint8_t>(std::as_const(smoothed_left_));
    right_in = as_view<std::uint8_t>(std::as_const(smoothed_right_));
  }
  const int census_ry = census_shape(o.census).height / 2;

  const int rows = band_rows(w, h);
  const int band_count = (h + rows - 1) / rows;
  const int band_height = (h + band_count - 1) / band_count;
  const int overlap = band_count > 1 ? o.band_overlap_rows : 0;
  const int concurrent = std::min(lay.concurrent, band_count);
  const int per_band = lay.per_band;
  [[maybe_unused]] const bool use_avx2 = kernels_ >= SgmKernels::kAvx2;
  [[maybe_unused]] const bool avx512_kernels = kernels_ >= SgmKernels::kAvx512;
#if STEREOMAP_SGM_X86
  const LeftWinners winners_of_row = avx512_kernels ? left_winners_avx512
                                     : use_avx2     ? left_winners_avx2
                                                    : left_winners;
#else
  const LeftWinners winners_of_row = left_winners;
#endif

  while (static_cast<int>(workers_.size()) < concurrent) {
    workers_.push_back(std::make_unique<Worker>());
  }
  const int path_count = o.paths == 8 ? 3 : 1;  // per pass, besides the horizontal one

  // (Exactly `size` when it grows: a vector's resize may take up to twice what it needs.)
  auto ensure = [](auto& v, std::size_t size) {
    if (v.size() < size) {
      v.reserve(size);
      v.resize(size);
    }
  };
  struct Band {
    int y0, y1;  // the band's own rows
    int ys, ye;  // with the overlap rows where its vertical paths start
    int mid;     // the downward pass completes rows [mid, y1), the upward one [y0, mid)
    // On two threads, where one pass has more overlap rows to step than the other: how many of
    // the rows it completes first (the upward pass: mid − 1 down to mid − hand_down; the
    // downward: mid up to mid + hand_up − 1) it leaves to the other pass to pick the winners of.
    int hand_down = 0, hand_up = 0;
  };

  // Winner takes all over one row's aggregated costs `s`, with the uniqueness, sub-pixel and
  // left–right steps.
  auto select_row = [&](Worker::Pass& ps, int y, const std::uint16_t* s) {
    std::uint16_t* o_row = out.row(y);
    winners_of_row(s, w, n, max_disparity_, o, o_row, ps.level.data());
    if (o.lr_max_diff < 0) return;
    // (32 entries of padding in front, for the vector versions.)
    std::uint16_t* right_cost = ps.right_cost.data() + 32;
    std::uint16_t* right_level = ps.right_level.data() + 32;
#if STEREOMAP_SGM_X86
    if (avx512_kernels) {
      right_winners_avx512(s, w, n, max_disparity_, right_cost, right_level);
    } else if (use_avx2) {
      right_winners_avx2(s, w, n, max_disparity_, right_cost, right_level);
    } else {
      right_winners(s, w, n, max_disparity_, right_cost, right_level);
    }
#else
    right_winners(s, w, n, max_disparity_, right_cost, right_level);
#endif
    for (int x = 0; x < w; ++x) {
      if (o_row[x] == 0) continue;
      const int d = ps.level[x];
      if (std::abs(right_level[x - d] - d) > o.lr_max_diff) o_row[x] = 0;
    }
  };

  // The matching costs of image row y into `c` (W × n): census, then the intensity term.
  auto cost_row = [&](Worker& wk, Worker::Pass& ps, int y, std::uint8_t* c) {
    const std::uint64_t* census_l = wk.census_left.row(y - wk.census_y0);
    const std::uint64_t* census_r = wk.census_right.row(y - wk.census_y0);
    // Left lo, hi; right lo, hi; the right row and its lo, hi reversed; each padded by 64 bytes
    // for the vector loads. The right census row reversed, padded by n entries.
    const int pitch = w + 64;
    ensure(ps.scratch, static_cast<std::size_t>(7 * pitch));
    std::uint8_t* left_lo = ps.scratch.data();
    std::uint8_t* left_hi = left_lo + pitch;
    std::uint8_t* right_lo = left_hi + pitch;
    std::uint8_t* right_hi = right_lo + pitch;
    std::uint8_t* right_rev = right_hi + pitch;
    std::uint8_t* right_lo_rev = right_rev + pitch;
    std::uint8_t* right_hi_rev = right_lo_rev + pitch;
#if STEREOMAP_SGM_X86
    if (avx512_kernels) {
      ensure(ps.census_rev, static_cast<std::size_t>(w + n));
      for (int k = 0; k < w; ++k) ps.census_rev[static_cast<std::size_t>(w - 1 - k)] = census_r[k];
      census_cost_row_avx512(census_l, ps.census_rev.data(), w, max_disparity_, n, c);
    } else {
      census_cost_row(census_l, census_r, w, max_disparity_, n, c);
    }
#else
    census_cost_row(census_l, census_r, w, max_disparity_, n, c);
#endif
    if (o.intensity_weight == 0) return;
    const std::uint8_t* r = right.row(y);
    bt_interpolated_range(left.row(y), w, left_lo, left_hi);
    bt_interpolated_range(r, w, right_lo, right_hi);
    for (int k = 0; k < w; ++k) {
      right_rev[w - 1 - k] = r[k];
      right_lo_rev[w - 1 - k] = right_lo[k];
      right_hi_rev[w - 1 - k] = right_hi[k];
    }
    const IntensityRows row{left.row(y),  left_lo,      left_hi,           right_rev,
                            right_lo_rev, right_hi_rev, o.intensity_weight, o.intensity_cap};
#if STEREOMAP_SGM_X86
    if (avx512_kernels) return add_intensity_row_avx512(row, w, max_disparity_, n, c);
    if (use_avx2) return add_intensity_row_avx2(row, w, max_disparity_, n, c);
#endif
    add_intensity_row(row, w, max_disparity_, n, c);
  };

  // Row `row` of a band's stored sums (from a 64-byte boundary, for the streaming stores).
  auto sum_row = [&](Worker& wk, int row) {
    auto at = reinterpret_cast<std::uintptr_t>(wk.sum.data());
    at = (at + 63) & ~std::uintptr_t{63};
    return reinterpret_cast<std::uint16_t*>(at) + static_cast<std::size_t>(row) * unit;
  };
  // With the two passes of a band on two threads, the sums one stores are read by the other,
  // on another core, many rows later: written with ordinary stores they wait, modified, in the
  // storing core's cache, and every line the completing pass reads is fetched from there.
  // Streaming (non-temporal) stores send them to memory at once, and the other core reads them
  // from there, as one thread reads its own. (On one thread they are slower: there the
  // completing pass finds the last rows stored still in its cache.)
  const bool stream = per_band == 2 && kernels_ >= SgmKernels::kAvx2;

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
    ensure(ps.row_sum, unit + 32);  // (padded for find_winner_avx512)
    ensure(ps.cost, unit + 64);     // (padded for add_intensity_row_avx512)
    ensure(ps.level, static_cast<std::size_t>(w));
    ensure(ps.right_level, static_cast<std::size_t>(w + 32));
    ensure(ps.right_cost, static_cast<std::size_t>(w + 32));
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
    // The rows this pass completes but leaves to the other to pick the winners of: [hand_from,
    // hand_to); and how many the other leaves to this one.
    const int hand_from = dir > 0 ? band.mid : band.mid - band.hand_down;
    const int hand_to = dir > 0 ? band.mid + band.hand_up : band.mid;
    const int handed_in = dir > 0 ? band.hand_down : band.hand_up;
    for (int y = start; y != stop; y += dir) {
      const bool in_band = y >= band.y0 && y < band.y1;
      const bool completes = in_band && (dir > 0 ? y >= band.mid : y < band.mid);
      const bool hands = completes && y >= hand_from && y < hand_to;
      const bool path_start = y == start;
      std::uint16_t* stored = in_band ? sum_row(wk, y - band.y0) : nullptr;
      assert((reinterpret_cast<std::uintptr_t>(stored) & 31) == 0);
      if (completes) {
        // Until the other pass has stored row y.
        int seen = other.stored.load(std::memory_order_acquire);
        while (dir > 0 ? seen > y : seen <= y) {
          other.stored.wait(seen, std::memory_order_acquire);
          seen = other.stored.load(std::memory_order_acquire);
        }
      }
      cost_row(wk, ps, y, ps.cost.data());
      PathRow pr{};
      pr.cost = ps.cost.data();
      for (int k = 0; k < path_count; ++k) {
        pr.dx[k] = dir > 0 ? dx_of[k] : -dx_of[k];
        pr.prev[k] = ps.prev[k].data();
        pr.prev_min[k] = ps.prev_min[k].data();
        pr.cur[k] = ps.cur[k].data();
        pr.cur_min[k] = ps.cur_min[k].data();
      }
      // (A row left to the other pass is completed in place: the whole sum where the other
      // pass's half was.)
      pr.sum = completes && !hands ? ps.row_sum.data() : stored;
      pr.base = stored;
      pr.zero = zero;
      pr.img = left.row(y);
      pr.img_prev = path_start ? nullptr : left.row(y - dir);
      pr.width = w;
      pr.n = n;
      pr.stride = static_cast<int>(vec_len);
      pr.p1 = o.p1;
      pr.p2_of_step = p2_of_step.data();
      pr.dir = dir;
      pr.horizontal[0] = ps.row_prev.data();
      pr.horizontal[1] = ps.row_cur.data();
      path_row_any(!in_band    ? SumMode::kNone
                   : completes ? SumMode::kAddFrom
                   : stream    ? SumMode::kStream
                               : SumMode::kStore,
                   path_count, pr, kernels_);
      for (int k = 0; k < path_count; ++k) {
        std::swap(ps.prev[k], ps.cur[k]);
        std::swap(ps.prev_min[k], ps.cur_min[k]);
      }
      if (!in_band) continue;
      if (hands) {
        ps.handed.fetch_add(1, std::memory_order_release);
        ps.handed.notify_all();
      } else if (completes) {
        select_row(ps, y, ps.row_sum.data());
      } else {
#if STEREOMAP_SGM_X86
        if (stream) _mm_sfence();  // (streaming stores are not ordered by the release below)
#endif
        ps.stored.store(dir > 0 ? y + 1 : y, std::memory_order_release);
        ps.stored.notify_all();
      }
    }
    // The winners of the rows the other pass completed for this one, in the order it did.
    for (int i = 0; i < handed_in; ++i) {
      int seen = other.handed.load(std::memory_order_acquire);
      while (seen <= i) {
        other.handed.wait(seen, std::memory_order_acquire);
        seen = other.handed.load(std::memory_order_acquire);
      }
      const int y = dir > 0 ? band.mid - 1 - i : band.mid + i;
      select_row(ps, y, sum_row(wk, y - band.y0));
    }
  };

  // With its two passes side by side, a band whose passes have unequal overlap rows (the first
  // and the last band: the image's edge is where their vertical paths start) would keep one
  // thread waiting for the other. The pass with fewer overlap rows stores more rows (mid moves
  // by half the difference, in rows stored), so that neither waits for the other's stores; it
  // then completes fewer, and the other leaves it the winners of enough of its own to even
  // out. The weights are the parts of a row measured with perf (640×480, D = 128, AVX-512): an
  // overlap row costs 0.8 of a stored row, a completed row 3.4 times its winners. The split
  // changes which thread does what, not the result.
  auto balance_passes = [&](Band& band) {
    const int extra = (band.ye - band.y1) - (band.y0 - band.ys);  // the upward pass's surplus
    const int shift = static_cast<int>(std::lround(0.4 * extra));
    band.mid = std::clamp(band.mid + shift, band.y0, band.y1);
    const int hand = static_cast<int>(std::lround(3.4 * std::abs(shift)));
    if (shift > 0) band.hand_down = std::min(hand, band.mid - band.y0);
    if (shift < 0) band.hand_up = std::min(hand, band.y1 - band.mid);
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
      if (per_band == 2) balance_passes(band);
      bands.push_back(band);
      Worker& wk = *workers_[static_cast<std::size_t>(b)];
      // (32 entries more: find_winner_avx512 reads whole vectors past a row's last pixel; and
      // 32 for sum_row's alignment.)
      ensure(wk.sum, static_cast<std::size_t>(band.y1 - band.y0) * unit + 32 + 32);
      wk.census_y0 = std::max(0, band.ys - census_ry);
      wk.pass[0].stored.store(band.y0);
      wk.pass[1].stored.store(band.y1);
      wk.pass[0].handed.store(0);
      wk.pass[1].handed.store(0);
    }
    // Tasks: per band, its `per_band` threads. Each band's census first, of both images for the
    // rows its passes step and those its window reaches (one image each when the band has two
    // threads); then, once every band's census is there, the passes.
    const int tasks = group * per_band;
    std::barrier census_done(tasks);
    team_->run(tasks, [&](int t) {
      for (int image = 0; image < 2; ++image) {
        if (per_band == 2 && image != t % 2) continue;
        const Band& band = bands[static_cast<std::size_t>(t / per_band)];
        Worker& wk = *workers_[static_cast<std::size_t>(t / per_band)];
        const int y0 = wk.census_y0;
        const int y1 = std::min(h, band.ye + census_ry);
        const GrayView in = image == 0 ? left_in : right_in;
        Image<std::uint64_t>& census = image == 0 ? wk.census_left : wk.census_right;
        census.resize(w, y1 - y0);
        census_transform(GrayView(in.row(y0), w, y1 - y0, in.stride()), o.census, census.view(),
                         kernels_);
      }
      census_done.arrive_and_wait();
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

  // Post-processing: the 3×3 median (OpenCV's, which works on 16-bit), speckles and fill, each
  // on the upper and the lower half of the rows, on two threads when there are. The Mats are
  // members so that their memory is reused from frame to frame.
  const auto halves = [&](const std::function<void(int)>& fn) {
    if (threads_ < 2) {
      fn(0);
      fn(1);
    } else {
      team_->run(2, fn);
    }
  };
  const int seam = h / 2;
  const int from[3] = {0, seam, h};
  if (o.median == MedianMode::k3x3) {
    // Each half's rows with one more on each side for the window, into rows of median_ of its
    // own (the lower half's two rows further down), so that the halves write apart; then, once
    // both have read the image, back into it.
    cv::Mat disp = as_mat(out);
    median_.create(h + 2, w, CV_16U);
    halves([&](int half) {
      if (from[half] == from[half + 1]) return;
      const int s0 = std::max(0, from[half] - 1);
      const int s1 = std::min(h, from[half + 1] + 1);
      cv::Mat window = median_.rowRange(s0 + 2 * half, s1 + 2 * half);
      cv::medianBlur(disp.rowRange(s0, s1), window, 3);
    });
    halves([&](int half) {
      median_.rowRange(from[half] + 2 * half, from[half + 1] + 2 * half)
          .copyTo(disp.rowRange(from[half], from[half + 1]));
    });
  }
  if (o.speckle_window_size > 0) {
    remove_speckles(out, o.speckle_window_size, o.speckle_range_px * 16, speckles_, halves);
  }
  if (o.fill == FillMode::kBackground) {
    halves([&](int half) {
      const int count = from[half + 1] - from[half];
      if (count == 0) return;
      fill_missing_background(
          ImageView<std::uint16_t>(out.row(from[half]), w, count, out.stride()),
          o.fill_max_width_px, ImageView<std::uint8_t>(filled_.view().row(from[half]), w, count));
    });
  } else {
    filled_.fill(0);
  }
}

}  // namespace stereomap::stereo
