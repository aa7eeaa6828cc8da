#include "stereomap/vision/meld_mask.h"

#include <gtest/gtest.h>

#include <set>

#include "stereomap/vision/reference_stages.h"
#include "stereomap/vision/test_images.h"

namespace stereomap::vision {
namespace {

using testing::parse_levels;
using testing::to_text;

Disparity melded(const std::string& text, MeldMaskOptions o, MeldMaskStats* stats = nullptr) {
  Disparity img = parse_levels(text);
  const MeldMaskStats st = meld_and_mask(o, img.view());
  if (stats) *stats = st;
  return img;
}

// A one-column image, top to bottom ('0' is empty).
Disparity column(std::initializer_list<int> levels) {
  Disparity img(1, static_cast<int>(levels.size()), 0);
  int y = 0;
  for (int v : levels) img(0, y++) = static_cast<std::uint8_t>(v);
  return img;
}

// m = 10, p = 3, v = 1 unless a test says otherwise.
constexpr MeldMaskOptions kOptions{.mask_level = 10, .proximity_px = 3, .variance_levels = 1};

TEST(MeldMask, MaskKeepsLevelsAtOrAboveMAndErasesTheRest) {
  MeldMaskStats stats;
  Disparity out = melded(R"(
    9  10  11  .  255)", kOptions, &stats);
  EXPECT_EQ(out, parse_levels("0 10 11 0 255")) << to_text(out);
  EXPECT_EQ(stats.pixels_masked, 1);
  EXPECT_EQ(stats.pixels_melded, 0);
}

TEST(MeldMask, GapsOfPMinusOneAndPAreFilledAndPPlusOneIsErased) {
  // Columns: gap of 2 (p − 1), 3 (p), 4 (p + 1) rows between two pixels of level 12; the gaps
  // hold zeros and low levels, which melding replaces alike.
  MeldMaskStats stats;
  Disparity out = melded(R"(
    12  12  12
     .   3   .
     5   .   .
    12   .   4
     .  12   .
     .   .  12)", kOptions, &stats);
  EXPECT_EQ(out, parse_levels(R"(
    12  12  12
    12  12   .
    12  12   .
    12  12   .
     .  12   .
     .   .  12)")) << to_text(out);
  EXPECT_EQ(stats.gaps_filled, 2);
  EXPECT_EQ(stats.pixels_melded, 5);
  // Masked counts only non-zero pixels that end up 0: the 4 in the p + 1 gap; the 3 and 5 were
  // melded, not masked.
  EXPECT_EQ(stats.pixels_masked, 1);
  EXPECT_EQ(stats.pixels_changed(), 6);
}

TEST(MeldMask, BoundsDifferingByVAreMeldedWithTheLargerAndByVPlusOneAreNot) {
  Disparity out = melded(R"(
    12  12  12
     .   .   .
    13  11  14)", kOptions);
  EXPECT_EQ(out, parse_levels(R"(
    12  12  12
    13  12   .
    13  11  14)")) << to_text(out);
  // With v = 0 only equal bounds meld.
  Disparity strict = melded(R"(
    12  12
     .   .
    12  13)", {.mask_level = 10, .proximity_px = 3, .variance_levels = 0});
  EXPECT_EQ(strict, parse_levels(R"(
    12  12
    12   .
    12  13)")) << to_text(strict);
}

TEST(MeldMask, GapsTouchingTopOrBottomHaveOneBoundAndAreErased) {
  Disparity out = melded(R"(
     5
     .
    12
     .
     7)", kOptions);
  EXPECT_EQ(out, column({0, 0, 12, 0, 0})) << to_text(out);
}

TEST(MeldMask, ALongGapIsErasedWholeNotFilledInTheMiddle) {
  // Gap of p + 2 = 5: its middle pixels see both bounds within p, its end pixels do not. The
  // whole gap is one decision: erased.
  Disparity out = melded(R"(
    12
     .
     .
     .
     .
     .
    12)", kOptions);
  EXPECT_EQ(out, column({12, 0, 0, 0, 0, 0, 12})) << to_text(out);
}

TEST(MeldMask, DecisionsReadTheInputNotFilledPixels) {
  // An in-place scan deciding pixel by pixel would fill rows 4..6 of the gap of p + 1 = 4
  // (rows 3..6): row 4 sees both bounds within p, and then each next pixel sees the one filled
  // above it. The gap of 1 at row 1 is filled with 13; its bound at row 2 serves both gaps.
  Disparity out = melded(R"(
    12
     .
    13
     9
     .
     .
     .
    13)", kOptions);
  EXPECT_EQ(out, column({12, 13, 13, 0, 0, 0, 0, 13})) << to_text(out);
}

TEST(MeldMask, ZeroProximityMasksOnly) {
  Disparity out = melded(R"(
    12
     .
    12)", {.mask_level = 10, .proximity_px = 0, .variance_levels = 1});
  EXPECT_EQ(out, column({12, 0, 12})) << to_text(out);
}

TEST(MeldMask, ValidateNamesFieldValueAndRule) {
  EXPECT_TRUE(validate(MeldMaskOptions{}).is_ok());
  EXPECT_EQ(validate(MeldMaskOptions{.mask_level = 0}).message(),
            "meld.mask_level = 0: must be in [1, 255]");
  EXPECT_EQ(validate(MeldMaskOptions{.proximity_px = 255}).message(),
            "meld.proximity_px = 255: must be in [0, 254]");
  EXPECT_TRUE(validate(MeldMaskOptions{.proximity_px = 254}).is_ok());
  EXPECT_EQ(validate(MeldMaskOptions{.variance_levels = -1}).message(),
            "meld.variance_levels = -1: must be in [0, 255]");
}

TEST(MeldMask, EmptyImageIsFine) {
  Disparity empty;
  EXPECT_EQ(meld_and_mask(kOptions, empty.view()).pixels_changed(), 0);
}

TEST(MeldMask, MatchesThePixelByPixelReferenceOnRandomOddSizes) {
  std::uint32_t seed = 7;
  for (auto [w, h] : testing::odd_sizes()) {
    for (MeldMaskOptions o : {MeldMaskOptions{.mask_level = 10, .proximity_px = 5, .variance_levels = 1},
                              MeldMaskOptions{.mask_level = 1, .proximity_px = 2, .variance_levels = 0},
                              MeldMaskOptions{.mask_level = 17, .proximity_px = 10, .variance_levels = 3},
                              MeldMaskOptions{.mask_level = 5, .proximity_px = 0, .variance_levels = 1}}) {
      for (int pad : {0, 5}) {
        Disparity in = testing::random_levels(w, h, 20, seed++, 8, 0.3);
        const Disparity expected =
            reference::meld_and_mask(in.view(), o.mask_level, o.proximity_px, o.variance_levels);
        auto padded = testing::padded_copy(in.view(), pad);
        const MeldMaskStats stats = meld_and_mask(o, padded.view);
        const Disparity got = Disparity::copy_of(padded.view);
        ASSERT_EQ(got, expected) << w << "x" << h << " m=" << o.mask_level
                                 << " p=" << o.proximity_px << " v=" << o.variance_levels;
        int masked = 0, melded_px = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            if (in(x, y) != got(x, y)) (got(x, y) == 0 ? masked : melded_px) += 1;
          }
          for (int k = 0; k < pad; ++k) ASSERT_EQ(padded.view.row(y)[w + k], 0xEE);
        }
        EXPECT_EQ(stats.pixels_masked, masked);
        EXPECT_EQ(stats.pixels_melded, melded_px);
      }
    }
  }
}

TEST(MeldMask, CreatesNoValueThatItsColumnDidNotHold) {
  for (std::uint32_t seed = 300; seed < 320; ++seed) {
    Disparity img = testing::random_levels(83, 59, 20, seed, 6, 0.4);
    const Disparity input = img;
    meld_and_mask({.mask_level = 8, .proximity_px = 6, .variance_levels = 2}, img.view());
    for (int x = 0; x < img.width(); ++x) {
      std::set<int> column;
      for (int y = 0; y < img.height(); ++y) column.insert(input(x, y));
      for (int y = 0; y < img.height(); ++y) {
        ASSERT_TRUE(img(x, y) == 0 || column.count(img(x, y))) << x << "," << y;
        ASSERT_TRUE(img(x, y) == 0 || img(x, y) >= 8);
      }
    }
  }
}

}  // namespace
}  // namespace stereomap::vision

namespace stereomap::vision {
namespace {

TEST(MeldMask, AnUpperLimitErasesAndMeldsLikeTheLowerOne) {
  // Column: 5, 9 (above the limit 8), 5, 3 (below m = 4), 6.
  Image<std::uint16_t> img(1, 5);
  const std::uint16_t col[] = {5, 9, 5, 3, 6};
  for (int y = 0; y < 5; ++y) img(0, y) = col[y];
  MeldMaskOptions o{.mask_level = 4, .mask_max_level = 8, .proximity_px = 1, .variance_levels = 1};
  ASSERT_TRUE(validate(o).is_ok());
  const MeldMaskStats s = meld_and_mask(o, img.view());
  // Both one-pixel gaps have bounds within 1 of each other: 9 becomes 5, 3 becomes 6.
  const std::uint16_t want[] = {5, 5, 5, 6, 6};
  for (int y = 0; y < 5; ++y) EXPECT_EQ(img(0, y), want[y]) << y;
  EXPECT_EQ(s.gaps_filled, 2);
  EXPECT_EQ(s.pixels_masked, 0);
  o.proximity_px = 0;
  Image<std::uint16_t> again(1, 5);
  for (int y = 0; y < 5; ++y) again(0, y) = col[y];
  EXPECT_EQ(meld_and_mask(o, again.view()).pixels_masked, 2);
  EXPECT_EQ(again(0, 1), 0);
  EXPECT_EQ(validate(MeldMaskOptions{.mask_level = 10, .mask_max_level = 9}).message(),
            "meld.mask_max_level = 9: must be in [10, 65535]");
}

}  // namespace
}  // namespace stereomap::vision
