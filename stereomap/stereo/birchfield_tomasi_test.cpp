#include "stereomap/stereo/birchfield_tomasi.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "stereomap/core/cv_interop.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/stereo/metrics.h"

namespace stereomap::stereo {
namespace {

using Gray = Image<std::uint8_t>;

// ---------------------------------------------------------------------------------------------
// The plain reference: one row at a time, a full table of cells with explicit reachability,
// the path walked forwards, and the post-processing column by column exactly as the rules read.
// The optimised BirchfieldTomasi must give identical images.
// ---------------------------------------------------------------------------------------------

int range_of(int a, int b, int c) { return std::max({a, b, c}) - std::min({a, b, c}); }

bool ref_left_varies(const std::uint8_t* l, int w, int x) {
  if (x >= w - 3) return true;
  if (x < 3) return false;
  return range_of(l[x - 3], l[x - 2], l[x - 1]) >= 5;
}

bool ref_right_varies(const std::uint8_t* r, int w, int k) {
  if (k <= 2) return true;
  if (k + 3 > w - 1) return false;
  return range_of(r[k + 1], r[k + 2], r[k + 3]) >= 5;
}

enum RefMove { kRefMatch, kRefUp, kRefDiag };

struct RefCell {
  bool reachable = false;
  long cost = 0;
  RefMove move = kRefMatch;
};

void reference_row(const std::uint8_t* l, const std::uint8_t* r, int w, int max_d,
                   const BirchfieldTomasiOptions& o, std::uint8_t* out) {
  std::vector<std::vector<RefCell>> cell(w, std::vector<RefCell>(max_d + 1));
  auto valid = [&](int x, int d) { return x >= 0 && x < w && d >= 0 && d <= std::min(x, max_d); };
  cell[0][0] = {true, bt_dissimilarity(l, r, w, 0, 0, o.dissimilarity), kRefMatch};
  for (int x = 1; x < w; ++x) {
    for (int d = std::min(x, max_d); d >= 0; --d) {
      bool have = false;
      long best = 0;
      RefMove move = kRefMatch;
      auto offer = [&](long c, RefMove m) {
        if (!have || c < best) {
          have = true;
          best = c;
          move = m;
        }
      };
      if (valid(x - 1, d) && cell[x - 1][d].reachable) {
        offer(cell[x - 1][d].cost - o.match_reward, kRefMatch);
      }
      if (valid(x, d + 1) && cell[x][d + 1].reachable && ref_left_varies(l, w, x) &&
          cell[x][d + 1].move != kRefDiag) {
        offer(cell[x][d + 1].cost + o.occlusion_penalty, kRefUp);
      }
      if (valid(x - 1, d - 1) && cell[x - 1][d - 1].reachable && ref_right_varies(r, w, x - d) &&
          cell[x - 1][d - 1].move != kRefUp) {
        offer(cell[x - 1][d - 1].cost + o.occlusion_penalty, kRefDiag);
      }
      if (have) {
        cell[x][d] = {true, best + bt_dissimilarity(l, r, w, x, d, o.dissimilarity), move};
      }
    }
  }
  int end_d = -1;
  for (int d = 0; d <= std::min(w - 1, max_d); ++d) {
    if (cell[w - 1][d].reachable && (end_d < 0 || cell[w - 1][d].cost < cell[w - 1][end_d].cost)) {
      end_d = d;
    }
  }
  ASSERT_GE(end_d, 0);
  // The path, start to end.
  std::vector<std::pair<int, int>> path;
  for (int x = w - 1, d = end_d;;) {
    path.emplace_back(x, d);
    if (x == 0) break;
    switch (cell[x][d].move) {
      case kRefMatch:
        --x;
        break;
      case kRefUp:
        ++d;
        break;
      case kRefDiag:
        --x;
        --d;
        break;
    }
  }
  std::reverse(path.begin(), path.end());
  // Each pixel: the smallest disparity among its path cells...
  std::vector<int> disp(w, 1 << 20);
  for (auto [x, d] : path) disp[x] = std::min(disp[x], d);
  // ...except that a run of diag moves from (xa, da) to (xb, db) gives the skipped left pixels
  // xa .. xb-1 the disparity da of the run's left end (the farther surface).
  for (std::size_t i = 1; i < path.size();) {
    if (cell[path[i].first][path[i].second].move != kRefDiag) {
      ++i;
      continue;
    }
    const std::size_t start = i - 1;
    while (i < path.size() && cell[path[i].first][path[i].second].move == kRefDiag) ++i;
    for (int x = path[start].first; x < path[i - 1].first; ++x) disp[x] = path[start].second;
  }
  for (int x = 0; x < w; ++x) out[x] = static_cast<std::uint8_t>(disp[x]);
}

// Run lengths of equal values along a line given by an accessor.
template <typename Get>
std::vector<int> ref_runs(int n, Get get) {
  std::vector<int> run(n);
  for (int i = 0; i < n;) {
    int j = i;
    while (j < n && get(j) == get(i)) ++j;
    for (int k = i; k < j; ++k) run[k] = j - i;
    i = j;
  }
  return run;
}

template <typename GetD, typename SetD, typename Barrier>
void ref_propagate(int n, GetD get, SetD set, const std::vector<int>& run, Barrier barrier,
                   const BirchfieldTomasiOptions& o) {
  for (int p = 0; p < n;) {
    const int d = get(p);
    if (!(run[p] >= o.propagate_min_run && !barrier(p) && d > 0)) {
      ++p;
      continue;
    }
    auto stop = [&](int i) {
      return barrier(i) || (get(i) < d && run[i] >= o.resist_min_run) ||
             (run[p] < o.overrun_step_min_run && get(i) == d + 1);
    };
    for (int i = p - 1; i >= 0; --i) {
      if (stop(i)) break;
      set(i, d);
    }
    int i = p + 1;
    while (i < n && !stop(i)) {
      set(i, d);
      ++i;
    }
    p = i;
  }
}

void reference_refine(const Gray& left, Disparity& disp, const BirchfieldTomasiOptions& o) {
  const int w = disp.width();
  const int h = disp.height();
  for (int x = 0; x < w; ++x) {
    for (int y = 1; y < h - 1; ++y) {
      if (disp(x, y - 1) == disp(x, y + 1)) disp(x, y) = disp(x, y - 1);
    }
  }
  Gray marks(w, h, 0);
  for (int x = 0; x < w; ++x) {
    for (int y = 1; y < h - 1; ++y) {
      if (range_of(left(x, y - 1), left(x, y), left(x, y + 1)) >= 5) {
        marks(x, y - 1) = marks(x, y) = marks(x, y + 1) = 1;
        ++y;  // the next pixel is not examined
      }
    }
  }
  Gray edge = marks;
  for (int y = 0; y < h; ++y) {
    for (int x = 1; x < w - 1; ++x) {
      edge(x, y) = (marks(x - 1, y) && marks(x, y) && marks(x + 1, y)) ? 1 : 0;
    }
  }
  for (int x = 0; x < w; ++x) {
    auto run = ref_runs(h, [&](int y) { return disp(x, y); });
    ref_propagate(
        h, [&](int y) -> int { return disp(x, y); },
        [&](int y, int d) { disp(x, y) = static_cast<std::uint8_t>(d); }, run,
        [&](int y) { return edge(x, y) != 0; }, o);
  }
  for (int y = 0; y < h; ++y) {
    auto run = ref_runs(w, [&](int x) { return disp(x, y); });
    const std::uint8_t* l = left.row(y);
    ref_propagate(
        w, [&](int x) -> int { return disp(x, y); },
        [&](int x, int d) { disp(x, y) = static_cast<std::uint8_t>(d); }, run,
        [&](int x) { return ref_left_varies(l, w, x); }, o);
  }
}

Disparity reference_bt(const Gray& left, const Gray& right, int max_d,
                       const BirchfieldTomasiOptions& o) {
  Disparity out(left.width(), left.height(), 0);
  for (int y = 0; y < left.height(); ++y) {
    reference_row(left.row(y), right.row(y), left.width(), max_d, o, out.row(y));
  }
  if (o.post_processing == BtPostProcessing::kPropagate) reference_refine(left, out, o);
  return out;
}

Disparity run_bt(const Gray& left, const Gray& right, int max_d, const BirchfieldTomasiOptions& o) {
  BirchfieldTomasi bt(max_d, o);
  Disparity out(left.width(), left.height(), 0);
  bt.compute(left.view(), right.view(), out.view());
  return out;
}

// ---------------------------------------------------------------------------------------------
// Inputs
// ---------------------------------------------------------------------------------------------

Gray noise_image(int w, int h, std::mt19937& rng) {
  std::uniform_int_distribution<int> v(0, 255);
  Gray g(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) g(x, y) = static_cast<std::uint8_t>(v(rng));
  }
  return g;
}

// Flat patches with faint noise: gates mostly closed and long runs, so that the occlusion
// gating and the propagation rules are exercised, not just the dissimilarity.
Gray patch_image(int w, int h, std::mt19937& rng) {
  std::uniform_int_distribution<int> v(0, 255);
  std::uniform_int_distribution<int> faint(-2, 2);
  Gray g(w, h, static_cast<std::uint8_t>(v(rng)));
  for (int i = 0; i < 6; ++i) {
    const int x0 = std::uniform_int_distribution<int>(0, w - 1)(rng);
    const int y0 = std::uniform_int_distribution<int>(0, h - 1)(rng);
    const int x1 = std::uniform_int_distribution<int>(x0, w - 1)(rng);
    const int y1 = std::uniform_int_distribution<int>(y0, h - 1)(rng);
    const int value = v(rng);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) g(x, y) = static_cast<std::uint8_t>(value);
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      g(x, y) = static_cast<std::uint8_t>(std::clamp(g(x, y) + faint(rng), 0, 255));
  }
  return g;
}

// The right view of `left` shifted by `shift` pixels (R(k) = L(k + shift)), with noise, and
// fresh content where L has none.
Gray shifted_view(const Gray& left, int shift, int noise, std::mt19937& rng) {
  std::uniform_int_distribution<int> n(-noise, noise);
  std::uniform_int_distribution<int> v(0, 255);
  Gray r(left.width(), left.height());
  for (int y = 0; y < left.height(); ++y) {
    for (int k = 0; k < left.width(); ++k) {
      const int src = k + shift;
      const int base = src < left.width() ? left(src, y) : v(rng);
      r(k, y) = static_cast<std::uint8_t>(std::clamp(base + n(rng), 0, 255));
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Building blocks against hand-computed values
// ---------------------------------------------------------------------------------------------

TEST(BtDissimilarity, InterpolatedRangeIncludingBorders) {
  const std::uint8_t r[] = {12, 40, 20, 20, 100};
  std::uint8_t lo[5];
  std::uint8_t hi[5];
  bt_interpolated_range(r, 5, lo, hi);
  // k=0: {12, (no left neighbour: 12), (12+40)/2=26}; k=4: {100, (20+100)/2=60, 100}.
  const std::uint8_t want_lo[] = {12, 26, 20, 20, 60};
  const std::uint8_t want_hi[] = {26, 40, 30, 60, 100};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(lo[k], want_lo[k]) << "k=" << k;
    EXPECT_EQ(hi[k], want_hi[k]) << "k=" << k;
  }
  // Halves round down: (7 + 8) / 2 = 7.
  const std::uint8_t odd[] = {7, 8};
  bt_interpolated_range(odd, 2, lo, hi);
  EXPECT_EQ(lo[1], 7);
  EXPECT_EQ(hi[0], 7);
}

TEST(BtDissimilarity, OneSidedMatchesHandValues) {
  const std::uint8_t l[] = {10, 20, 30, 40, 50};
  const std::uint8_t r[] = {12, 40, 20, 20, 100};
  auto dis = [&](int x, int d) {
    return bt_dissimilarity(l, r, 5, x, d, DissimilarityMode::kOneSided);
  };
  EXPECT_EQ(dis(0, 0), 2);   // 10 below [12, 26]
  EXPECT_EQ(dis(1, 0), 6);   // 20 below [26, 40]
  EXPECT_EQ(dis(1, 1), 0);   // 20 inside [12, 26]
  EXPECT_EQ(dis(3, 3), 14);  // 40 above [12, 26]
  EXPECT_EQ(dis(3, 2), 0);   // 40 at the top of [26, 40]
  EXPECT_EQ(dis(4, 0), 10);  // right border: 50 below [60, 100]
  EXPECT_EQ(dis(4, 1), 0);   // 50 inside [20, 60]
}

TEST(BtDissimilarity, SymmetricTakesTheSmallerDirection) {
  const std::uint8_t l[] = {10, 20, 30, 40, 50};
  const std::uint8_t r[] = {12, 40, 20, 20, 100};
  auto dis = [&](int x, int d) {
    return bt_dissimilarity(l, r, 5, x, d, DissimilarityMode::kSymmetric);
  };
  // Left border: R(0)=12 lies inside L's range at 0, [10, 15], though 10 is outside [12, 26].
  EXPECT_EQ(dis(0, 0), 0);
  EXPECT_EQ(dis(2, 2), 4);   // min(30 - 26, 25 - 12)
  EXPECT_EQ(dis(4, 0), 10);  // min(60 - 50, 100 - 50)
  EXPECT_EQ(dis(3, 3), 14);  // min(40 - 26, 35 - 12)
}

TEST(BtVariation, GatesFollowTheThreePixelWindowsAndBorderRules) {
  const std::uint8_t l[] = {0, 0, 0, 9, 9, 9, 9, 9, 9, 9};
  const std::uint8_t r[] = {5, 5, 5, 5, 5, 5, 0, 5, 5, 5};
  std::uint8_t lv[10];
  std::uint8_t rv[10];
  bt_variation_flags(l, r, 10, lv, rv);
  // left_varies[x]: range of l[x-3..x-1] >= 5; closed for x < 3, open for x >= 7.
  const std::uint8_t want_l[] = {0, 0, 0, 0, 1, 1, 0, 1, 1, 1};
  // right_varies[k]: range of r[k+1..k+3] >= 5; open for k <= 2, closed for k >= 7.
  const std::uint8_t want_r[] = {1, 1, 1, 1, 1, 1, 0, 0, 0, 0};
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(lv[i], want_l[i]) << "x=" << i;
    EXPECT_EQ(rv[i], want_r[i]) << "k=" << i;
  }
  // A range of exactly 4 does not open a gate; 5 does.
  const std::uint8_t l4[] = {0, 4, 2, 0, 0, 0, 0, 0, 0, 0};
  const std::uint8_t l5[] = {0, 5, 2, 0, 0, 0, 0, 0, 0, 0};
  bt_variation_flags(l4, r, 10, lv, rv);
  EXPECT_EQ(lv[3], 0);
  bt_variation_flags(l5, r, 10, lv, rv);
  EXPECT_EQ(lv[3], 1);
}

// ---------------------------------------------------------------------------------------------
// The optimised kernel equals the reference
// ---------------------------------------------------------------------------------------------

struct EqualityCase {
  int width;
  int height;
  int max_d;
  int shift;
};

void expect_equal_to_reference(const Gray& left, const Gray& right, int max_d,
                               const BirchfieldTomasiOptions& o, const std::string& what) {
  const Disparity fast = run_bt(left, right, max_d, o);
  const Disparity ref = reference_bt(left, right, max_d, o);
  long differing = 0;
  for (int y = 0; y < ref.height(); ++y) {
    for (int x = 0; x < ref.width(); ++x) differing += fast(x, y) != ref(x, y) ? 1 : 0;
  }
  EXPECT_EQ(differing, 0) << what;
}

TEST(BtKernel, EqualsReferenceOnRandomOddSizes) {
  const EqualityCase cases[] = {{37, 13, 7, 3}, {101, 29, 20, 6}, {61, 9, 60, 0},
                                {23, 1, 5, 2},  {17, 17, 16, 4},  {9, 31, 2, 1}};
  const std::vector<BirchfieldTomasiOptions> settings = {
      {},  // defaults = the birchfield preset
      {.occlusion_penalty = 5,  // the thesis's
       .match_reward = 12,
       .resist_min_run = 15,
       .propagate_min_run = 25,
       .overrun_step_min_run = 15},
      {.occlusion_penalty = 0,  // zero costs and short runs: many ties, much propagation
       .match_reward = 0,
       .resist_min_run = 2,
       .propagate_min_run = 2,
       .overrun_step_min_run = 3},
  };
  std::mt19937 rng(20240611);
  int n = 0;
  for (const auto& c : cases) {
    for (const auto& base : settings) {
      for (auto mode : {DissimilarityMode::kOneSided, DissimilarityMode::kSymmetric}) {
        for (auto post : {BtPostProcessing::kNone, BtPostProcessing::kPropagate}) {
          BirchfieldTomasiOptions o = base;
          o.dissimilarity = mode;
          o.post_processing = post;
          const std::string what = std::to_string(c.width) + "x" + std::to_string(c.height) +
                                   " D=" + std::to_string(c.max_d) + " case " + std::to_string(n++);
          const Gray noise = noise_image(c.width, c.height, rng);
          expect_equal_to_reference(noise, shifted_view(noise, c.shift, 8, rng), c.max_d, o,
                                    what + " noise");
          const Gray patches = patch_image(c.width, c.height, rng);
          expect_equal_to_reference(patches, shifted_view(patches, c.shift, 1, rng), c.max_d, o,
                                    what + " patches");
        }
      }
    }
  }
}

TEST(BtKernel, ReusedBuffersGiveTheSameResultAcrossSizes) {
  std::mt19937 rng(7);
  BirchfieldTomasiOptions o;
  BirchfieldTomasi bt(10, o);
  const Gray a = noise_image(45, 19, rng);
  const Gray ar = shifted_view(a, 4, 5, rng);
  const Gray b = patch_image(33, 11, rng);
  const Gray br = shifted_view(b, 2, 1, rng);
  Disparity first(45, 19);
  bt.compute(a.view(), ar.view(), first.view());
  Disparity other(33, 11);
  bt.compute(b.view(), br.view(), other.view());
  Disparity again(45, 19);
  bt.compute(a.view(), ar.view(), again.view());
  EXPECT_EQ(first, again);
  EXPECT_EQ(other, reference_bt(b, br, 10, o));
}

// ---------------------------------------------------------------------------------------------
// Synthetic scenes with known disparity
// ---------------------------------------------------------------------------------------------

TEST(BtScenes, FrontoParallelPlaneIsRecoveredExactlyAwayFromBorders) {
  std::mt19937 rng(11);
  const int w = 121;
  const int h = 15;
  const int shift = 5;
  const Gray left = noise_image(w, h, rng);
  const Gray right = shifted_view(left, shift, 0, rng);
  for (auto post : {BtPostProcessing::kNone, BtPostProcessing::kPropagate}) {
    BirchfieldTomasiOptions o;
    o.post_processing = post;
    const Disparity d = run_bt(left, right, 12, o);
    for (int y = 0; y < h; ++y) {
      for (int x = 12; x < w - 2; ++x) {  // x >= D: the climb from d = 0 at the border is over
        ASSERT_EQ(d(x, y), shift) << "x=" << x << " y=" << y;
      }
    }
  }
}

// A foreground strip at disparity 8 over a background at 3. In the left image the background
// just left of the strip, x in [a-5, a), is hidden from the right camera (the occlusion band);
// just right of it, the right image shows background that the left one does not see, which
// leaves no band in the left image. The DP must put the band's pixels on the farther surface.
// Every visited cell pays its dissimilarity (OpenCV 1.x's cost), so the path may cut a corner
// by a few pixels at each edge: exactness is asserted 6 px away from the edges (the largest
// deviation measured here was 5 px), and the shares near the edges are the measured ones less
// a margin (measured without / with post-processing, of 200: band 188 / 188, background after
// the strip 183 / 196, first foreground pixels 161 / 176).
TEST(BtScenes, StepPutsTheOcclusionBandOnTheLeftOfTheForeground) {
  std::mt19937 rng(5);
  const int w = 160;
  const int h = 40;
  const int a = 60;
  const int b = 110;
  const int fg = 8;
  const int bg = 3;
  const int max_d = 12;
  const Gray back = noise_image(w + 16, h, rng);
  const Gray front = noise_image(w + 16, h, rng);
  Gray left(w, h);
  Gray right(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) left(x, y) = (x >= a && x < b) ? front(x, y) : back(x, y);
    for (int k = 0; k < w; ++k) {
      right(k, y) = (k >= a - fg && k < b - fg) ? front(k + fg, y) : back(k + bg, y);
    }
  }
  for (auto post : {BtPostProcessing::kNone, BtPostProcessing::kPropagate}) {
    BirchfieldTomasiOptions o;
    o.post_processing = post;
    const Disparity d = run_bt(left, right, max_d, o);
    int band_far = 0;        // band pixels [a-5, a) given less than the foreground's disparity
    int after_exact = 0;     // background pixels [b, b+5) given exactly the background's
    int fg_start_exact = 0;  // foreground pixels [a, a+5) given exactly the foreground's
    for (int y = 0; y < h; ++y) {
      for (int x = max_d; x < w - 2; ++x) {
        const bool near_edge = (x >= a - 11 && x < a + 6) || (x >= b - 6 && x < b + 6);
        if (near_edge) continue;
        const int want = (x >= a && x < b) ? fg : bg;
        ASSERT_EQ(d(x, y), want) << "x=" << x << " y=" << y;
      }
      for (int i = 0; i < 5; ++i) {
        band_far += d(a - 5 + i, y) < fg ? 1 : 0;
        after_exact += d(b + i, y) == bg ? 1 : 0;
        fg_start_exact += d(a + i, y) == fg ? 1 : 0;
      }
    }
    EXPECT_GE(band_far, 170) << "occlusion band not on the farther surface";
    EXPECT_GE(after_exact, 160) << "a band appeared right of the foreground";
    EXPECT_GE(fg_start_exact, 140) << "foreground's left edge misplaced";
  }
}

// Random-dot stereogram: fronto-parallel layers, each with its own random texture, rendered
// into both views with occlusion; ground truth and visibility follow from the layers.
TEST(BtScenes, RandomDotStereogramHasAtLeast95PercentExact) {
  struct Layer {
    int x0, x1, y0, y1, d;  // extent in left-image coordinates, disparity
  };
  const int w = 200;
  const int h = 120;
  const int max_d = 16;
  const std::vector<Layer> layers = {{0, w + max_d, 0, h, 2},
                                     {30, 110, 20, 90, 6},
                                     {90, 170, 50, 110, 10},
                                     {120, 160, 10, 45, 14}};
  std::mt19937 rng(99);
  std::vector<Gray> tex;
  for (std::size_t i = 0; i < layers.size(); ++i) tex.push_back(noise_image(w + max_d, h, rng));
  auto front_layer = [&](int x, int y, bool in_right) {
    int best = -1;
    for (std::size_t i = 0; i < layers.size(); ++i) {
      const auto& L = layers[i];
      const int lx = in_right ? x + L.d : x;
      if (lx >= L.x0 && lx < L.x1 && y >= L.y0 && y < L.y1) best = static_cast<int>(i);
    }
    return best;  // layers are listed back to front
  };
  Gray left(w, h);
  Gray right(w, h);
  Disparity truth(w, h);
  Gray visible(w, h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = front_layer(x, y, false);
      left(x, y) = tex[i](x, y);
      truth(x, y) = static_cast<std::uint8_t>(layers[i].d);
      const int ir = front_layer(x, y, true);
      right(x, y) = tex[ir](x + layers[ir].d, y);
    }
    for (int x = 0; x < w; ++x) {
      const int k = x - truth(x, y);
      visible(x, y) = (k >= 0 && front_layer(k, y, true) == front_layer(x, y, false)) ? 1 : 0;
    }
  }
  const Disparity d = run_bt(left, right, max_d, BirchfieldTomasiOptions{});
  long count = 0;
  long exact = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!visible(x, y)) continue;
      ++count;
      exact += d(x, y) == truth(x, y) ? 1 : 0;
    }
  }
  ASSERT_GT(count, w * h / 2);
  std::printf("random-dot stereogram: %ld of %ld visible pixels exact\n", exact, count);
  EXPECT_GE(static_cast<double>(exact) / static_cast<double>(count), 0.95)
      << exact << " of " << count << " visible pixels exact";
}

// ---------------------------------------------------------------------------------------------
// Post-processing rules on hand-drawn columns (width 1: the row stage has nothing to do, since
// no horizontal run reaches propagate_min_run)
// ---------------------------------------------------------------------------------------------

Disparity column(const std::vector<int>& values) {
  Disparity d(1, static_cast<int>(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i)
    d(0, static_cast<int>(i)) = static_cast<std::uint8_t>(values[i]);
  return d;
}

std::vector<int> values_of(const Disparity& d) {
  std::vector<int> v;
  for (int y = 0; y < d.height(); ++y) v.push_back(d(0, y));
  return v;
}

BirchfieldTomasiOptions short_runs() {
  BirchfieldTomasiOptions o;
  o.propagate_min_run = 4;
  o.resist_min_run = 3;
  o.overrun_step_min_run = 6;
  return o;
}

std::vector<int> refine_column(const std::vector<int>& values, const BirchfieldTomasiOptions& o,
                               const Gray* left = nullptr) {
  Disparity d = column(values);
  Gray flat(1, d.height(), 100);
  BirchfieldTomasi bt(20, o);
  bt.refine(left ? left->view() : flat.view(), d.view());
  return values_of(d);
}

TEST(BtRefine, FillsOnePixelVerticalOutliers) {
  BirchfieldTomasiOptions o;  // long runs needed: nothing propagates here
  EXPECT_EQ(refine_column({3, 5, 3, 3, 7, 3}, o), (std::vector<int>{3, 3, 3, 3, 3, 3}));
  EXPECT_EQ(refine_column({3, 5, 6, 3}, o), (std::vector<int>{3, 5, 6, 3}));
}

TEST(BtRefine, ReliableRunOverrunsShortSmallerRunsAndAllLargerOnes) {
  const auto o = short_runs();
  // The run of 7 (length 5) propagates; 2 2 (length 2 < resist 3) is overrun, 9 9 9 is larger
  // and overrun whatever its length.
  EXPECT_EQ(refine_column({2, 2, 7, 7, 7, 7, 7, 9, 9, 9}, o),
            (std::vector<int>{7, 7, 7, 7, 7, 7, 7, 7, 7, 7}));
}

TEST(BtRefine, LongSmallerRunResists) {
  const auto o = short_runs();
  EXPECT_EQ(refine_column({2, 2, 2, 7, 7, 7, 7, 7}, o), (std::vector<int>{2, 2, 2, 7, 7, 7, 7, 7}));
}

TEST(BtRefine, ShortSourceStopsAtAOneLevelStepLongSourceOverrunsIt) {
  const auto o = short_runs();  // overrun_step_min_run = 6
  EXPECT_EQ(refine_column({8, 8, 7, 7, 7, 7, 7}, o), (std::vector<int>{8, 8, 7, 7, 7, 7, 7}));
  EXPECT_EQ(refine_column({8, 8, 7, 7, 7, 7, 7, 7}, o), (std::vector<int>{7, 7, 7, 7, 7, 7, 7, 7}));
}

TEST(BtRefine, ZeroDisparityDoesNotPropagate) {
  const auto o = short_runs();
  EXPECT_EQ(refine_column({0, 0, 0, 0, 0, 5}, o), (std::vector<int>{0, 0, 0, 0, 0, 5}));
}

TEST(BtRefine, VerticalIntensityEdgeIsABarrier) {
  const auto o = short_runs();
  // The left image steps from 100 to 200 between rows 2 and 3, so rows 1..3 are edge pixels:
  // the run of 5 (rows 3..8) may not propagate from row 3, and from row 4 it stops at row 3.
  Gray left(1, 9, 100);
  for (int y = 3; y < 9; ++y) left(0, y) = 200;
  EXPECT_EQ(refine_column({1, 1, 2, 5, 5, 5, 5, 5, 5}, o, &left),
            (std::vector<int>{1, 1, 2, 5, 5, 5, 5, 5, 5}));
  // Without the edge it overruns the short smaller runs above it.
  Gray flat(1, 9, 100);
  EXPECT_EQ(refine_column({1, 1, 2, 5, 5, 5, 5, 5, 5}, o, &flat),
            (std::vector<int>{5, 5, 5, 5, 5, 5, 5, 5, 5}));
}

TEST(BtRefine, RowStageStopsAtHorizontalIntensityVariation) {
  const auto o = short_runs();  // propagate 4, resist 3, overrun_step 6
  // One row (height 1: the column stage has nothing to do).
  const std::vector<int> values = {5, 5, 5, 2, 2, 4, 4, 4, 4, 4, 4, 2, 2, 2, 9, 9, 9, 9, 9, 9};
  const int w = static_cast<int>(values.size());
  auto refine_row = [&](const Gray& left) {
    Disparity d(w, 1);
    for (int x = 0; x < w; ++x) d(x, 0) = static_cast<std::uint8_t>(values[x]);
    BirchfieldTomasi bt(20, o);
    bt.refine(left.view(), d.view());
    std::vector<int> out;
    for (int x = 0; x < w; ++x) out.push_back(d(x, 0));
    return out;
  };
  // Flat image: the run of 4s overruns the short 2 2 and the larger 5 5 5 on its left and stops
  // at the 2 2 2 (smaller, run 3 = resist_min_run); the 9s stop there too and at the last three
  // columns, which are barriers (left_varies is open near the right border).
  const Gray flat(w, 1, 50);
  EXPECT_EQ(refine_row(flat),
            (std::vector<int>{4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 2, 2, 2, 9, 9, 9, 9, 9, 9}));
  // A dark pixel at column 2 opens left_varies at columns 3..5: column 5 is no source any more,
  // and the propagation from column 6 stops at it, so the left part is kept.
  Gray textured = flat;
  textured(2, 0) = 0;
  EXPECT_EQ(refine_row(textured), values);
}

// ---------------------------------------------------------------------------------------------
// Real data: the Aloe pair at one-third size
// ---------------------------------------------------------------------------------------------

// Measured with this build (docs/accuracy.md, `stereomap demo`): bt with the birchfield preset
// and D = 70 on aloeL/aloeR resized to 427x370 (INTER_AREA) against aloeGT.png / 3.
constexpr double kAloeBad2WithMissingPercent = 22.33;
constexpr double kAloeBad2Slack = 0.5;  // percentage points

TEST(BtAloe, Bad2AtOneThirdSizeDoesNotRegress) {
  const std::string dir = STEREOMAP_OPENCV_DATA;
  cv::Mat l = cv::imread(dir + "/aloeL.jpg", cv::IMREAD_GRAYSCALE);
  cv::Mat r = cv::imread(dir + "/aloeR.jpg", cv::IMREAD_GRAYSCALE);
  cv::Mat gt = cv::imread(dir + "/aloeGT.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(l.empty() || r.empty() || gt.empty()) << "opencv-doc test data missing in " << dir;
  cv::Mat ls, rs, gts, gtf;
  cv::resize(l, ls, cv::Size(), 1.0 / 3, 1.0 / 3, cv::INTER_AREA);
  cv::resize(r, rs, cv::Size(), 1.0 / 3, 1.0 / 3, cv::INTER_AREA);
  cv::resize(gt, gts, ls.size(), 0, 0, cv::INTER_NEAREST);
  gts.convertTo(gtf, CV_32F, 1.0 / 3.0);
  ASSERT_EQ(ls.cols, 427);
  ASSERT_EQ(ls.rows, 370);
  MatcherOptions mo = *apply_matcher_preset("birchfield");
  mo.max_disparity = 70;
  auto matcher = create_matcher(mo);
  ASSERT_TRUE(matcher.has_value()) << matcher.status().message();
  Disparity d(ls.cols, ls.rows);
  ASSERT_TRUE(
      (*matcher)->compute(as_view<std::uint8_t>(ls), as_view<std::uint8_t>(rs), d.view()).is_ok());
  auto m = evaluate_disparity(d.view(), as_view<float>(gtf));
  ASSERT_TRUE(m.has_value()) << m.status().message();
  const double bad2 = m->bad[1].percent_with_missing;
  std::printf("aloe bt bad-2 with missing %.2f %%, of estimated %.2f %%, density %.2f %%\n", bad2,
              m->bad[1].percent_of_estimated, m->density_percent);
  EXPECT_LE(bad2, kAloeBad2WithMissingPercent + kAloeBad2Slack);
}

}  // namespace
}  // namespace stereomap::stereo
