#include "stereomap/stereo/semi_global.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>
#include <utility>
#include <sstream>
#include <string>

#include "stereomap/core/cv_interop.h"
#include "stereomap/stereo/semi_global_reference.h"

namespace stereomap::stereo {
namespace {

using Gray = Image<std::uint8_t>;
using Sixteenths = Image<std::uint16_t>;

Gray random_image(int w, int h, unsigned seed, int lo = 0, int hi = 255) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(lo, hi);
  Gray img(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) img(x, y) = static_cast<std::uint8_t>(v(rng));
  }
  return img;
}

// A textured plane at `shift` pixels, smoothed a little: R(k) = L(k + shift), plus noise.
void shifted_pair(int w, int h, double shift, unsigned seed, Gray& left, Gray& right,
                  double noise = 0.0) {
  const int margin = static_cast<int>(shift) + 2;
  Gray wide = random_image(w + margin, h, seed);
  cv::Mat m = as_mat(wide);
  cv::GaussianBlur(m, m, cv::Size(3, 3), 0.8);
  left = Gray(w, h);
  right = Gray(w, h);
  cv::Mat shifted;
  const cv::Mat affine = (cv::Mat_<double>(2, 3) << 1, 0, -shift, 0, 1, 0);
  cv::Mat wide_f;
  m.convertTo(wide_f, CV_32F);
  cv::warpAffine(wide_f, shifted, affine, wide_f.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> n(0.0, noise);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      left(x, y) = wide(x, y);
      const double v = shifted.at<float>(y, x) + (noise > 0 ? n(rng) : 0.0);
      right(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
}

SemiGlobalOptions raw_options() {
  SemiGlobalOptions o;
  o.median = MedianMode::kOff;
  o.speckle_window_size = 0;
  o.fill = FillMode::kNone;
  o.threads = 1;
  return o;
}

Sixteenths run_fast(const Gray& l, const Gray& r, int d, const SemiGlobalOptions& o,
                    SgmKernels kernels = sgm_supported_kernels()) {
  SemiGlobal sgm(d, o);
  sgm.use_kernels(kernels);
  EXPECT_EQ(sgm.kernels(), kernels);
  Sixteenths out(l.width(), l.height(), 0xbeef);
  sgm.compute(l.view(), r.view(), out.view());
  return out;
}

// Every kernel level this machine runs, from the portable loops up.
std::vector<SgmKernels> kernel_levels() {
  std::vector<SgmKernels> out;
  for (SgmKernels k : {SgmKernels::kPortable, SgmKernels::kAvx2, SgmKernels::kAvx512}) {
    if (k <= sgm_supported_kernels()) out.push_back(k);
  }
  return out;
}

std::string first_difference(const Sixteenths& a, const Sixteenths& b, int y0 = 0, int y1 = -1) {
  if (y1 < 0) y1 = a.height();
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < a.width(); ++x) {
      if (a(x, y) != b(x, y)) {
        std::ostringstream text;
        text << "(" << x << ", " << y << "): " << a(x, y) << " vs " << b(x, y);
        return text.str();
      }
    }
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Census
// ---------------------------------------------------------------------------------------------

TEST(Census, BitsAreTheDarkerNeighboursInRowOrder) {
  // A 3×3 patch inside a 5×5 window: the centre 100, its right neighbour 50, the rest 200.
  Gray img(5, 5, 200);
  img(2, 2) = 100;
  img(3, 2) = 50;
  Image<std::uint64_t> out(5, 5);
  census_transform(img.view(), CensusWindow::k5x5, out.view(), sgm_supported_kernels());
  // Window of (2, 2): bit k for the k-th pixel in row order, the centre skipped; (3, 2) comes
  // after the two rows above (10 pixels) and two pixels of its own row: bit 12.
  int bit = 0;
  std::uint64_t expected = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      if (dx == 0 && dy == 0) continue;
      if (dx == 1 && dy == 0) expected |= std::uint64_t{1} << bit;
      ++bit;
    }
  }
  EXPECT_EQ(bit, 24);
  EXPECT_EQ(out(2, 2), expected);
  EXPECT_EQ(expected, std::uint64_t{1} << 12);
  // The dark pixel itself sees nothing darker.
  EXPECT_EQ(out(3, 2), 0u);
}

TEST(Census, EqualsThePlainVersionOnRandomImagesAtTheBorders) {
  for (auto window : {CensusWindow::k5x5, CensusWindow::k7x7, CensusWindow::k9x7}) {
    // Few grey levels (many ties); a width that is neither below nor a multiple of 32.
    const Gray img = random_image(71, 11, 5, 0, 7);
    for (SgmKernels k : kernel_levels()) {
      Image<std::uint64_t> out(71, 11);
      census_transform(img.view(), window, out.view(), k);
      for (int y = 0; y < 11; ++y) {
        for (int x = 0; x < 71; ++x) {
          ASSERT_EQ(out(x, y), reference::census_at(img.view(), window, x, y))
              << "window " << census_shape(window).width << " at " << x << ", " << y << ", "
              << to_string(k);
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The fast matcher equals the plain reference
// ---------------------------------------------------------------------------------------------

struct EqualCase {
  std::string name;
  int width, height, max_disparity;
  std::function<void(SemiGlobalOptions&)> change;
};

class SemiGlobalEqualsReference : public ::testing::TestWithParam<EqualCase> {};

TEST_P(SemiGlobalEqualsReference, OnRandomImagesOfOddSizes) {
  const EqualCase& c = GetParam();
  SemiGlobalOptions o = raw_options();
  c.change(o);
  for (unsigned seed : {1u, 2u}) {
    // A shifted texture, so that there is a real match, and pure noise, so that there is none.
    Gray l, r;
    shifted_pair(c.width, c.height, 3.4, seed, l, r, 4.0);
    if (seed == 2) r = random_image(c.width, c.height, 99, 0, 40);
    const Sixteenths ref =
        reference::semi_global(l.view(), r.view(), c.max_disparity, o, 0, c.height);
    for (SgmKernels k : kernel_levels()) {
      const Sixteenths fast = run_fast(l, r, c.max_disparity, o, k);
      EXPECT_EQ(first_difference(fast, ref), "") << "seed " << seed << ", " << to_string(k);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Options, SemiGlobalEqualsReference,
    ::testing::Values(
        EqualCase{"Defaults8Paths", 37, 19, 9, [](SemiGlobalOptions&) {}},
        EqualCase{"CensusOnly", 37, 19, 9, [](SemiGlobalOptions& o) { o.intensity_weight = 0; }},
        EqualCase{"NoPrefilter", 37, 19, 9, [](SemiGlobalOptions& o) { o.prefilter_sigma_px = 0; }},
        EqualCase{"SmallPenalties", 37, 19, 9,
                  [](SemiGlobalOptions& o) { o.p1 = 7; o.p2 = 100; }},
        EqualCase{"StrongIntensity", 37, 19, 9,
                  [](SemiGlobalOptions& o) { o.intensity_weight = 4; o.intensity_cap = 190; }},
        EqualCase{"FourPaths", 41, 13, 12, [](SemiGlobalOptions& o) { o.paths = 4; }},
        EqualCase{"Census5x5", 29, 17, 7, [](SemiGlobalOptions& o) { o.census = CensusWindow::k5x5; }},
        EqualCase{"Census7x7", 31, 15, 15, [](SemiGlobalOptions& o) { o.census = CensusWindow::k7x7; }},
        EqualCase{"ConstantP2", 33, 11, 8,
                  [](SemiGlobalOptions& o) { o.p2_adaptation = P2Adaptation::kConstant; }},
        EqualCase{"LargePenalties", 27, 14, 16,
                  [](SemiGlobalOptions& o) { o.p1 = 255; o.p2 = 2000; }},
        EqualCase{"NoUniquenessNoLrNoSubpixel", 35, 12, 10,
                  [](SemiGlobalOptions& o) {
                    o.uniqueness_ratio = 0;
                    o.lr_max_diff = -1;
                    o.subpixel = SubpixelMode::kNone;
                  }},
        EqualCase{"StrictChecks", 30, 9, 11,
                  [](SemiGlobalOptions& o) { o.uniqueness_ratio = 30; o.lr_max_diff = 0; }},
        EqualCase{"DisparityNearWidth", 18, 10, 17, [](SemiGlobalOptions&) {}},
        EqualCase{"LargestDisparity", 270, 9, 255, [](SemiGlobalOptions&) {}},
        // 48 levels: the AVX-512 steps' 32-level vector and then a 16-level one.
        EqualCase{"WideAndNarrowVectors", 75, 13, 40, [](SemiGlobalOptions&) {}},
        EqualCase{"WideAndNarrowVectorsFourPaths", 61, 11, 33,
                  [](SemiGlobalOptions& o) { o.paths = 4; }},
        EqualCase{"TwoThreads", 39, 21, 13, [](SemiGlobalOptions& o) { o.threads = 2; }},
        EqualCase{"ThreeThreads", 39, 21, 13, [](SemiGlobalOptions& o) { o.threads = 3; }}),
    [](const ::testing::TestParamInfo<EqualCase>& p) { return p.param.name; });

TEST(SemiGlobalBands, EachBandEqualsTheReferenceWithPathsStartingAtItsOverlap) {
  // Little memory, so that the image is matched in several bands; with one and two threads.
  const int w = 300;
  const int h = 151;
  const int d = 60;
  Gray l, r;
  shifted_pair(w, h, 9.3, 4, l, r, 3.0);
  // One thread; two: the band's two passes side by side, each completing about half of its
  // rows, and in the first and the last band (overlap rows on one side only) the pass with fewer
  // overlap rows storing more rows and picking the winners of some that the other completes
  // (with 12 overlap rows, as many as the other completes); four: two bands at once, each with
  // its two passes on two threads.
  for (const auto& [threads, overlap] : {std::pair{1, 5}, std::pair{2, 5}, std::pair{2, 12},
                                         std::pair{4, 5}, std::pair{4, 12}}) {
    SemiGlobalOptions o = raw_options();
    o.threads = threads;
    o.memory_mib = 4;
    o.band_overlap_rows = overlap;
    SemiGlobal sgm(d, o);
    const int rows = sgm.band_rows(w, h);
    ASSERT_LT(rows, h) << "the test needs several bands (threads " << threads << ")";
    const Sixteenths fast = run_fast(l, r, d, o, SgmKernels::kPortable);
    EXPECT_EQ(first_difference(fast, run_fast(l, r, d, o)), "")
        << "threads " << threads << ", overlap " << overlap;
    const int bands = (h + rows - 1) / rows;
    const int band_height = (h + bands - 1) / bands;
    for (int b = 0; b < bands; ++b) {
      const int y0 = b * band_height;
      const int y1 = std::min(h, y0 + band_height);
      const Sixteenths ref = reference::semi_global(
          l.view(), r.view(), d, o, std::max(0, y0 - overlap), std::min(h, y1 + overlap));
      EXPECT_EQ(first_difference(fast, ref, y0, y1), "")
          << "band " << b << " of " << bands << ", threads " << threads << ", overlap "
          << overlap;
    }
  }
}

TEST(SemiGlobalBands, WorkingMemoryStaysWithinTheBudget) {
  SemiGlobalOptions o;
  o.threads = 2;
  o.memory_mib = 64;
  SemiGlobal sgm(128, o);
  EXPECT_LE(sgm.working_bytes(1280, 1024), std::size_t{64} << 20);
  EXPECT_LT(sgm.band_rows(1280, 1024), 1024);
  // A small image fits whole.
  EXPECT_EQ(sgm.band_rows(320, 240), 240);
}

// What compute() really holds, every buffer's capacity, stays within what working_bytes counts,
// in one band and in several, on one thread and on more: the count once left out OpenCV's
// speckle buffer and the smoothed images (about 11 bytes a pixel).
TEST(SemiGlobalBands, HeldMemoryIsWhatTheBudgetCounts) {
  const Gray l = random_image(300, 170, 5);
  const Gray r = random_image(300, 170, 6);
  for (const int threads : {1, 2, 4}) {
    for (const int memory_mib : {4, 8, 64}) {
      SemiGlobalOptions o;
      o.threads = threads;
      o.memory_mib = memory_mib;
      SemiGlobal sgm(64, o);
      Sixteenths out(l.width(), l.height());
      sgm.compute(l, r, out.view());
      sgm.compute(l, r, out.view());
      EXPECT_LE(sgm.held_bytes(), sgm.working_bytes(l.width(), l.height()))
          << threads << " threads, " << memory_mib << " MiB, " << sgm.band_rows(300, 170)
          << " rows a band";
      EXPECT_GT(sgm.held_bytes(), sgm.working_bytes(l.width(), l.height()) / 2)
          << "the count is a bound, not a guess far above";
    }
  }
}

// ---------------------------------------------------------------------------------------------
// What it finds
// ---------------------------------------------------------------------------------------------

double share_within(const Sixteenths& d, double truth, double tol_px, int x0, int margin) {
  long n = 0;
  long hit = 0;
  for (int y = margin; y < d.height() - margin; ++y) {
    for (int x = x0; x < d.width() - margin; ++x) {
      ++n;
      hit += d(x, y) != 0 && std::abs(d(x, y) / 16.0 - truth) <= tol_px ? 1 : 0;
    }
  }
  return static_cast<double>(hit) / static_cast<double>(n);
}

TEST(SemiGlobal, RecoversAFractionalShift) {
  Gray l, r;
  shifted_pair(160, 80, 6.25, 7, l, r, 1.0);
  SemiGlobalOptions o;
  const Sixteenths out = run_fast(l, r, 24, o);
  // Measured: 100 % within 0.5 px, mean error about 0.1 px (parabola fitting's bias on census).
  EXPECT_GE(share_within(out, 6.25, 0.5, 10, 6), 0.98);
  double err = 0;
  long n = 0;
  for (int y = 6; y < 74; ++y) {
    for (int x = 10; x < 154; ++x) {
      err += std::abs(out(x, y) / 16.0 - 6.25);
      ++n;
    }
  }
  EXPECT_LT(err / static_cast<double>(n), 0.25);
}

TEST(SemiGlobal, SearchesTheLeftBandInsteadOfBlankingIt) {
  // Columns x < D: a pixel with x ≥ its true disparity still has its match in the right image.
  Gray l, r;
  shifted_pair(120, 60, 5, 8, l, r);
  SemiGlobalOptions o;
  o.fill = FillMode::kNone;
  const Sixteenths out = run_fast(l, r, 40, o);
  long found = 0;
  long n = 0;
  for (int y = 5; y < 55; ++y) {
    for (int x = 8; x < 40; ++x) {
      ++n;
      found += std::abs(out(x, y) - 5 * 16) <= 8 ? 1 : 0;
    }
  }
  EXPECT_GE(static_cast<double>(found) / static_cast<double>(n), 0.95);
}

TEST(SemiGlobal, FlatWallBetweenTexturedEdgesGetsTheEdgesDisparity) {
  // A plane at d = 12 whose middle is a flat wall: census sees nothing there, the paths carry
  // the edges' disparity across and the fill takes what they leave. `filled` marks exactly the
  // pixels that the matcher without fill left empty.
  Gray l, r;
  shifted_pair(200, 40, 12, 9, l, r);
  for (int y = 0; y < 40; ++y) {
    for (int x = 70; x < 150; ++x) l(x, y) = 128;
    for (int x = 58; x < 138; ++x) r(x, y) = 128;
  }
  SemiGlobalOptions o;
  o.fill = FillMode::kNone;
  const Sixteenths raw = run_fast(l, r, 30, o);
  o.fill = FillMode::kBackground;
  SemiGlobal sgm(30, o);
  Sixteenths out(200, 40);
  sgm.compute(l.view(), r.view(), out.view());
  long near = 0;
  long n = 0;
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 200; ++x) {
      const bool was_empty = raw(x, y) == 0;
      ASSERT_EQ(sgm.filled()(x, y), was_empty && out(x, y) != 0 ? 1 : 0) << x << ", " << y;
      if (!was_empty) {
        ASSERT_EQ(out(x, y), raw(x, y)) << x << ", " << y;
      }
      if (y >= 5 && y < 35 && x >= 70 && x < 150) {
        ++n;
        near += std::abs(out(x, y) - 12 * 16) <= 16 ? 1 : 0;
      }
    }
  }
  EXPECT_GE(static_cast<double>(near) / static_cast<double>(n), 0.95);
}

// ---------------------------------------------------------------------------------------------
// The background fill
// ---------------------------------------------------------------------------------------------

TEST(FillMissingBackground, RunsTakeTheSmallerEndAndRowEndsTheirOneEnd) {
  Image<std::uint8_t> d(12, 3, 0);
  // row 0: 0 0 5 0 0 9 0 9 0 0 0 0
  const std::uint8_t r0[12] = {0, 0, 5, 0, 0, 9, 0, 9, 0, 0, 0, 0};
  const std::uint8_t r1[12] = {4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2};
  for (int x = 0; x < 12; ++x) {
    d(x, 0) = r0[x];
    d(x, 1) = r1[x];
  }
  Image<std::uint8_t> mark(12, 3, 7);
  const long n = fill_missing_background(d.view(), 0, mark.view());
  const std::uint8_t e0[12] = {5, 5, 5, 5, 5, 9, 9, 9, 9, 9, 9, 9};
  const std::uint8_t e1[12] = {4, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2};
  for (int x = 0; x < 12; ++x) {
    EXPECT_EQ(d(x, 0), e0[x]) << x;
    EXPECT_EQ(d(x, 1), e1[x]) << x;
    EXPECT_EQ(d(x, 2), 0) << "an empty row stays empty";
    EXPECT_EQ(mark(x, 0), r0[x] == 0 ? 1 : 0) << x;
    EXPECT_EQ(mark(x, 2), 0) << x;
  }
  EXPECT_EQ(n, 9 + 10);
}

TEST(FillMissingBackground, WideRunsAreLeftWhenLimited) {
  Image<std::uint16_t> d(10, 1, 0);
  d(0, 0) = 80;
  d(9, 0) = 48;
  d(3, 0) = 64;
  // Runs: [1, 3) width 2 between 80 and 64; [4, 9) width 5 between 64 and 48.
  EXPECT_EQ(fill_missing_background(d.view(), 3), 2);
  EXPECT_EQ(d(1, 0), 64);
  EXPECT_EQ(d(2, 0), 64);
  EXPECT_EQ(d(5, 0), 0);
}

// ---------------------------------------------------------------------------------------------
// Speckle removal: the same pixels as OpenCV's flood fill
// ---------------------------------------------------------------------------------------------

// What cv::filterSpeckles (newVal 0) leaves of `d`: the peer remove_speckles must equal.
Sixteenths opencv_speckles(const Sixteenths& d, int max_size, int max_diff) {
  cv::Mat s;
  as_mat(d).convertTo(s, CV_16S);
  cv::filterSpeckles(s, 0, max_size, max_diff);
  Sixteenths out(d.width(), d.height());
  s.convertTo(as_mat(out), CV_16U);
  return out;
}

// Blobs of a few values with holes (0) and steps of various sizes, so that regions of every size
// form, join through chains of small steps, and touch the borders.
Sixteenths speckled(int w, int h, unsigned seed, int zero_percent) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(1, 6);
  std::uniform_int_distribution<int> jitter(-20, 20);
  std::uniform_int_distribution<int> percent(0, 99);
  Sixteenths d(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int block = level(rng) * 32 + ((x / 7 + y / 5) % 3) * 100;
      d(x, y) = static_cast<std::uint16_t>(
          percent(rng) < zero_percent ? 0 : std::clamp(block + jitter(rng), 1, 4080));
    }
  }
  return d;
}

TEST(RemoveSpeckles, ClearsTheSamePixelsAsOpenCvsFloodFill) {
  SpeckleScratch scratch;
  int cases = 0;
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{1, 37}, std::pair{41, 1}, std::pair{64, 48},
                            std::pair{203, 117}}) {
    for (const int zeros : {0, 15, 60}) {
      for (const auto& [max_size, max_diff] :
           {std::pair{1, 0}, std::pair{20, 16}, std::pair{100, 32}, std::pair{400, 8},
            std::pair{100000, 32}}) {
        const Sixteenths in = speckled(w, h, static_cast<unsigned>(w * 31 + h + zeros), zeros);
        const Sixteenths want = opencv_speckles(in, max_size, max_diff);
        Sixteenths got = in;
        const long cleared = remove_speckles(got.view(), max_size, max_diff, scratch);
        long differ = 0;
        long want_cleared = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            differ += got(x, y) != want(x, y) ? 1 : 0;
            want_cleared += in(x, y) != 0 && want(x, y) == 0 ? 1 : 0;
          }
        }
        EXPECT_EQ(differ, 0) << w << "x" << h << " zeros " << zeros << "% size " << max_size
                             << " diff " << max_diff;
        EXPECT_EQ(cleared, want_cleared);
        cases += want_cleared > 0 ? 1 : 0;
      }
    }
  }
  EXPECT_GT(cases, 30) << "most cases must clear something, or the test shows nothing";
}

// A U-shaped region joins its arms only at the bottom row: labels met first as two regions must
// end as one (its size counts both arms), and a chain of small steps joins values far apart
// (100 on the left arm, 140 on the right, steps of 10 between them along the bottom).
TEST(RemoveSpeckles, RegionsJoinedLateAndThroughChainsCountAsOne) {
  Sixteenths d(5, 4, 0);
  for (int y = 0; y < 3; ++y) {
    d(0, y) = 100;
    d(4, y) = 140;
  }
  for (int x = 0; x < 5; ++x) d(x, 3) = static_cast<std::uint16_t>(100 + 10 * x);
  SpeckleScratch scratch;
  Sixteenths a = d;
  EXPECT_EQ(remove_speckles(a.view(), 10, 10, scratch), 0) << "one region of 11 pixels: kept";
  Sixteenths b = d;
  EXPECT_EQ(remove_speckles(b.view(), 11, 10, scratch), 11) << "11 pixels: at most 11 go";
  EXPECT_EQ(b(4, 0), 0);
  // Steps of 10 > 9: the arms (4 pixels each with their bottom corner) stay, the bottom row's
  // three middle pixels are regions of one.
  Sixteenths c = d;
  EXPECT_EQ(remove_speckles(c.view(), 3, 9, scratch), 3);
  EXPECT_EQ(c(2, 3), 0);
  EXPECT_EQ(c(0, 3), 100);
  EXPECT_EQ(c(4, 3), 140);
}

// The two halves at once on two threads, and the lower one first: the same pixels as OpenCV's
// (the regions cross the seam at h / 2 in most cases, and the U above joins its arms below it).
TEST(RemoveSpeckles, HalvesOnTwoThreadsOrInEitherOrderClearTheSamePixels) {
  const RunBoth at_once = [](const std::function<void(int)>& fn) {
    std::thread lower(fn, 1);
    fn(0);
    lower.join();
  };
  const RunBoth lower_first = [](const std::function<void(int)>& fn) {
    fn(1);
    fn(0);
  };
  SpeckleScratch scratch;
  int crossing = 0;
  for (const auto& [w, h] : {std::pair{1, 2}, std::pair{3, 1}, std::pair{64, 48},
                            std::pair{203, 117}}) {
    for (const auto& [max_size, max_diff] : {std::pair{20, 48}, std::pair{100, 32}}) {
      const Sixteenths in = speckled(w, h, static_cast<unsigned>(w + 7 * h), 15);
      const Sixteenths want = opencv_speckles(in, max_size, max_diff);
      for (const RunBoth* both : {&at_once, &lower_first}) {
        Sixteenths got = in;
        remove_speckles(got.view(), max_size, max_diff, scratch, *both);
        long differ = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) differ += got(x, y) != want(x, y) ? 1 : 0;
        }
        EXPECT_EQ(differ, 0) << w << "x" << h << " size " << max_size << " diff " << max_diff;
      }
      // Kept estimates joined across the seam: the join matters in this case.
      for (int x = 0; h > 1 && x < w; ++x) {
        const int a = want(x, h / 2);
        const int b = want(x, h / 2 - 1);
        crossing += a != 0 && b != 0 && std::abs(a - b) <= max_diff ? 1 : 0;
      }
    }
  }
  EXPECT_GE(crossing, 10) << "(15 when written)";
  Sixteenths u(5, 4, 0);  // the U of the test above: arms in the upper half, bottom in the lower
  for (int y = 0; y < 3; ++y) {
    u(0, y) = 100;
    u(4, y) = 140;
  }
  for (int x = 0; x < 5; ++x) u(x, 3) = static_cast<std::uint16_t>(100 + 10 * x);
  EXPECT_EQ(remove_speckles(u.view(), 10, 10, scratch, at_once), 0);
}

TEST(SgmJumpPenalty, FollowsTheIntensityStepAndStopsAtP1) {
  EXPECT_EQ(sgm_jump_penalty(7, 100, P2Adaptation::kConstant, 50), 100);
  EXPECT_EQ(sgm_jump_penalty(7, 100, P2Adaptation::kIntensity, 0), 100);
  EXPECT_EQ(sgm_jump_penalty(7, 100, P2Adaptation::kIntensity, 1), 100);
  EXPECT_EQ(sgm_jump_penalty(7, 100, P2Adaptation::kIntensity, 4), 25);
  EXPECT_EQ(sgm_jump_penalty(7, 100, P2Adaptation::kIntensity, 50), 7);
}

}  // namespace
}  // namespace stereomap::stereo
