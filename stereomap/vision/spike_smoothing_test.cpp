#include "stereomap/vision/spike_smoothing.h"

#include <gtest/gtest.h>

#include "stereomap/vision/reference_stages.h"
#include "stereomap/vision/test_images.h"

namespace stereomap::vision {
namespace {

using testing::parse_levels;
using testing::to_text;

Disparity smoothed(const std::string& text, int s, SpikeSmoothingStats* stats = nullptr) {
  Disparity img = parse_levels(text);
  const SpikeSmoothingStats st = smooth_spikes({.max_run = s}, img.view());
  if (stats) *stats = st;
  return img;
}

TEST(SpikeSmoothing, RunOfExactlySIsErasedAndSPlusOneKept) {
  // Column 0: a run of 3 (= s) between zeros; column 1: a run of 4 (= s + 1).
  SpikeSmoothingStats stats;
  Disparity out = smoothed(R"(
    .  .
    7  7
    7  7
    7  7
    .  7
    .  .)", 3, &stats);
  EXPECT_EQ(out, parse_levels(R"(
    .  .
    .  7
    .  7
    .  7
    .  7
    .  .)")) << to_text(out);
  EXPECT_EQ(stats.pixels_erased, 3);
  EXPECT_EQ(stats.runs_erased, 1);
}

TEST(SpikeSmoothing, RunsTouchingTopAndBottomCountTheSame) {
  // Column 0: runs of s at the top and at the bottom; column 1: runs of s + 1 there.
  Disparity out = smoothed(R"(
    4  4
    4  4
    .  4
    .  .
    .  5
    5  5
    5  5)", 2);
  EXPECT_EQ(out, parse_levels(R"(
    .  4
    .  4
    .  4
    .  .
    .  5
    .  5
    .  5)")) << to_text(out);
}

TEST(SpikeSmoothing, AdjacentRunsOfDifferentLevelsAreJudgedSeparately) {
  // 9 9 then 8 8 8 then 9: three runs with no zero between them.
  Disparity out = smoothed(R"(
    9
    9
    8
    8
    8
    9)", 2);
  EXPECT_EQ(out, parse_levels(R"(
    .
    .
    8
    8
    8
    .)")) << to_text(out);
}

TEST(SpikeSmoothing, HorizontalStreaksGoAndVerticalLinesStay) {
  // A one-row streak across the image is the thesis's "horizontal spike"; a one-column line is a
  // vertical spike, which the thesis leaves alone (it does not affect the 2D map).
  Disparity out = smoothed(R"(
    .  .  .  .  3  .
    6  6  6  6  3  6
    .  .  .  .  3  .
    .  .  .  .  3  .)", 2);
  EXPECT_EQ(out, parse_levels(R"(
    .  .  .  .  3  .
    .  .  .  .  3  .
    .  .  .  .  3  .
    .  .  .  .  3  .)")) << to_text(out);
}

TEST(SpikeSmoothing, ZeroDisablesAndLargeSClearsEverything) {
  const std::string text = R"(
    1  2
    1  2
    1  .)";
  EXPECT_EQ(smoothed(text, 0), parse_levels(text));
  Disparity cleared = smoothed(text, 3);
  EXPECT_EQ(cleared, Disparity(2, 3, 0)) << to_text(cleared);
}

TEST(SpikeSmoothing, EmptyImageIsFine) {
  Disparity empty;
  const auto stats = smooth_spikes({.max_run = 5}, empty.view());
  EXPECT_EQ(stats.pixels_erased, 0);
  Disparity zeros(4, 4, 0);
  EXPECT_EQ(smooth_spikes({.max_run = 5}, zeros.view()).pixels_erased, 0);
}

TEST(SpikeSmoothing, ValidateNamesFieldValueAndRule) {
  EXPECT_TRUE(validate(SpikeSmoothingOptions{}).is_ok());
  EXPECT_TRUE(validate(SpikeSmoothingOptions{.max_run = 0}).is_ok());
  const Status bad = validate(SpikeSmoothingOptions{.max_run = -1});
  ASSERT_FALSE(bad.is_ok());
  EXPECT_EQ(bad.message(), "spikes.max_run = -1: must be in [0, 254]");
  EXPECT_FALSE(validate(SpikeSmoothingOptions{.max_run = 255}).is_ok());
  EXPECT_TRUE(validate(SpikeSmoothingOptions{.max_run = 254}).is_ok());
}

TEST(SpikeSmoothing, MatchesTheColumnScanReferenceOnRandomOddSizes) {
  std::uint32_t seed = 1;
  for (auto [w, h] : testing::odd_sizes()) {
    for (int s : {1, 2, 5, 10}) {
      for (int pad : {0, 3}) {
        Disparity in = testing::random_levels(w, h, 20, seed++);
        const Disparity expected = reference::smooth_spikes(in.view(), s);
        auto padded = testing::padded_copy(in.view(), pad);
        const auto stats = smooth_spikes({.max_run = s}, padded.view);
        const Disparity got = Disparity::copy_of(padded.view);
        ASSERT_EQ(got, expected) << w << "x" << h << " s=" << s << " pad=" << pad;
        int erased = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) erased += in(x, y) != got(x, y);
        }
        EXPECT_EQ(stats.pixels_erased, erased);
        // Padding bytes beyond the width are never touched.
        for (int y = 0; y < h; ++y) {
          for (int k = 0; k < pad; ++k) ASSERT_EQ(padded.view.row(y)[w + k], 0xEE);
        }
      }
    }
  }
}

TEST(SpikeSmoothing, IsIdempotentAndCreatesNoValue) {
  for (std::uint32_t seed = 100; seed < 120; ++seed) {
    Disparity img = testing::random_levels(97, 61, 20, seed);
    const Disparity input = img;
    smooth_spikes({.max_run = 6}, img.view());
    for (int y = 0; y < img.height(); ++y) {
      for (int x = 0; x < img.width(); ++x) {
        ASSERT_TRUE(img(x, y) == 0 || img(x, y) == input(x, y));
      }
    }
    const Disparity once = img;
    const auto again = smooth_spikes({.max_run = 6}, img.view());
    EXPECT_EQ(again.pixels_erased, 0);
    EXPECT_EQ(img, once);
  }
}

}  // namespace
}  // namespace stereomap::vision
