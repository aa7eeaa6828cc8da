#include "stereomap/vision/disparity_bins.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stereomap::vision {
namespace {

TEST(DisparityBins, LevelBinsRoundLikeTheMatchersWholeLevels) {
  auto b = DisparityBins::create({.mode = BinMode::kLevels}, 48);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->count(), 48);
  EXPECT_EQ(b->of_sixteenths(0), 0);
  for (int s = 1; s <= 16 * 48 + 40; ++s) {
    const int want = std::clamp((s + 8) >> 4, 1, 48);  // stereo::sixteenths_to_levels
    ASSERT_EQ(b->of_sixteenths(static_cast<std::uint16_t>(s)), want) << s;
  }
  EXPECT_EQ(b->centre_px(12), 12.0);
  EXPECT_EQ(b->last_at_or_below(4.0), 4);   // the floor thresholds: floor(threshold)
  EXPECT_EQ(b->last_at_or_below(4.99), 4);
  EXPECT_EQ(b->first_at_or_above(12.0), 12);  // the mask: levels >= m
  EXPECT_EQ(b->first_at_or_above(11.5), 12);
  EXPECT_EQ(b->per_px(20), 1.0);
}

TEST(DisparityBins, FixedBinsAreStepWideAndCentredOnMultiplesOfTheStep) {
  auto b = DisparityBins::create({.mode = BinMode::kFixed, .step_px = 0.25}, 10);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->count(), 40);
  EXPECT_EQ(b->of_sixteenths(1), 1);   // below the first centre: still bin 1
  EXPECT_EQ(b->of_sixteenths(4), 1);   // 0.25 px
  EXPECT_EQ(b->of_sixteenths(5), 1);
  EXPECT_EQ(b->of_sixteenths(6), 2);   // 0.375 rounds up to 0.5
  EXPECT_EQ(b->of_sixteenths(160), 40);
  EXPECT_EQ(b->centre_px(8), 2.0);
  EXPECT_EQ(b->first_at_or_above(3.0), 12);
  EXPECT_EQ(b->per_px(5), 4.0);
}

TEST(DisparityBins, DepthBinsSpanAtMostOneDepthStepAndGrowWithDisparity) {
  const DisparityToRange camera{22500.0, 0.0};
  auto b = DisparityBins::create({.mode = BinMode::kDepth, .depth_step_mm = 100}, 48, camera);
  ASSERT_TRUE(b.has_value());
  int previous = 0;
  int first_s = 1;
  for (int s = 1; s <= 16 * 48; ++s) {
    const int bin = b->of_sixteenths(static_cast<std::uint16_t>(s));
    ASSERT_GE(bin, previous) << s;
    ASSERT_LE(bin, previous + 1) << s;
    if (bin != previous) first_s = s;
    // Every sixteenth of a bin lies in one 100 mm slot of range.
    ASSERT_EQ(std::floor(camera.range_mm(s / 16.0) / 100),
              std::floor(camera.range_mm(first_s / 16.0) / 100))
        << s;
    previous = bin;
  }
  EXPECT_EQ(previous, b->count());
  // At 2 m (d = 11.25 px) a 100 mm slot is about 0.53 px of disparity.
  EXPECT_NEAR(1.0 / b->per_px(11.25), 0.56, 0.07);
  for (int bin = 2; bin <= b->count(); ++bin) EXPECT_GT(b->centre_px(bin), b->centre_px(bin - 1));
}

TEST(DisparityBins, BadOptionsAreErrorsNamingTheKey) {
  auto step = DisparityBins::create({.mode = BinMode::kFixed, .step_px = 0.3}, 48);
  ASSERT_FALSE(step.has_value());
  EXPECT_EQ(step.status().message(),
            "bins.step_px = 0.3: must be a multiple of 1/16 (0.0625) in [0.0625, 4]");
  auto depth = DisparityBins::create({.mode = BinMode::kDepth}, 48);
  ASSERT_FALSE(depth.has_value());
  EXPECT_EQ(depth.status().message(), "bins.mode = depth: needs the camera's fx and baseline");
  EXPECT_FALSE(DisparityBins::create({.depth_step_mm = 0.5}, 48).has_value());
  EXPECT_FALSE(DisparityBins::create({}, 0).has_value());
  EXPECT_EQ(parse_bin_mode("depth").value(), BinMode::kDepth);
  EXPECT_FALSE(parse_bin_mode("quarter").has_value());
}

TEST(DisparityBins, QuantiseMapsEveryPixel) {
  auto b = DisparityBins::create({.mode = BinMode::kFixed, .step_px = 0.5}, 4);
  ASSERT_TRUE(b.has_value());
  Image<std::uint16_t> in(3, 2);
  const std::uint16_t values[] = {0, 8, 16, 24, 64, 900};
  for (int i = 0; i < 6; ++i) in(i % 3, i / 3) = values[i];
  Image<std::uint16_t> out(3, 2);
  b->quantize(in.view(), out.view());
  const std::uint16_t want[] = {0, 1, 2, 3, 8, 8};  // above 16·D: D's bin
  for (int i = 0; i < 6; ++i) EXPECT_EQ(out(i % 3, i / 3), want[i]) << i;
}

}  // namespace
}  // namespace stereomap::vision
