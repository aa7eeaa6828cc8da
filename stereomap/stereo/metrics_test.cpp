#include "stereomap/stereo/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace stereomap::stereo {
namespace {

ImageView<const float> view_of(const std::vector<float>& v, int w, int h) {
  return {v.data(), w, h};
}

// truth  10   10    0    5    NaN
// est    10.5 13    7    0    3
// Pixels with truth: 0, 1, 3. Estimated among them: 0 (error 0.5) and 1 (error 3); 3 missing.
const std::vector<float> kTruth = {10, 10, 0, 5, std::numeric_limits<float>::quiet_NaN()};
const std::vector<float> kEstimate = {10.5f, 13, 7, 0, 3};

TEST(Metrics, HandComputedFigures) {
  auto m = evaluate_disparity(view_of(kEstimate, 5, 1), view_of(kTruth, 5, 1));
  ASSERT_TRUE(m.has_value()) << m.status().message();
  EXPECT_EQ(m->gt_pixels, 3);
  EXPECT_EQ(m->estimated_pixels, 2);
  EXPECT_NEAR(m->density_percent, 200.0 / 3.0, 1e-9);
  EXPECT_NEAR(m->mean_abs_error_px, 1.75, 1e-9);
  EXPECT_EQ(m->bad[0].threshold_px, 1.0);
  EXPECT_EQ(m->bad[1].threshold_px, 2.0);
  EXPECT_EQ(m->bad[2].threshold_px, 4.0);
  // bad-1 and bad-2: pixel 1 is bad, pixel 3 missing.
  EXPECT_NEAR(m->bad[0].percent_with_missing, 200.0 / 3.0, 1e-9);
  EXPECT_NEAR(m->bad[0].percent_of_estimated, 50.0, 1e-9);
  EXPECT_NEAR(m->bad[1].percent_with_missing, 200.0 / 3.0, 1e-9);
  EXPECT_NEAR(m->bad[1].percent_of_estimated, 50.0, 1e-9);
  // bad-4: an error of 3 is fine; only the missing pixel counts.
  EXPECT_NEAR(m->bad[2].percent_with_missing, 100.0 / 3.0, 1e-9);
  EXPECT_NEAR(m->bad[2].percent_of_estimated, 0.0, 1e-9);
}

TEST(Metrics, ThresholdIsStrict) {
  const std::vector<float> truth = {10, 10};
  const std::vector<float> est = {12, 14};  // errors exactly 2 and 4
  auto m = evaluate_disparity(view_of(est, 2, 1), view_of(truth, 2, 1));
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->bad[1].percent_of_estimated, 50.0, 1e-9);  // 2 is not > 2
  EXPECT_NEAR(m->bad[2].percent_of_estimated, 0.0, 1e-9);   // 4 is not > 4
}

TEST(Metrics, MaskRestrictsThePixels) {
  const std::vector<std::uint8_t> mask = {1, 0, 1, 1, 1};  // drop the bad pixel 1
  auto m = evaluate_disparity(view_of(kEstimate, 5, 1), view_of(kTruth, 5, 1),
                              ImageView<const std::uint8_t>(mask.data(), 5, 1));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->gt_pixels, 2);
  EXPECT_EQ(m->estimated_pixels, 1);
  EXPECT_NEAR(m->bad[1].percent_of_estimated, 0.0, 1e-9);
  EXPECT_NEAR(m->bad[1].percent_with_missing, 50.0, 1e-9);
}

TEST(Metrics, IntegerLevelsGiveTheSameFigures) {
  const std::vector<std::uint8_t> levels = {10, 13, 7, 0, 3};
  const std::vector<float> as_float = {10, 13, 7, 0, 3};
  auto a = evaluate_disparity(ConstDisparityView(levels.data(), 5, 1), view_of(kTruth, 5, 1));
  auto b = evaluate_disparity(view_of(as_float, 5, 1), view_of(kTruth, 5, 1));
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_EQ(a->estimated_pixels, b->estimated_pixels);
  EXPECT_DOUBLE_EQ(a->mean_abs_error_px, b->mean_abs_error_px);
  EXPECT_DOUBLE_EQ(a->bad[1].percent_with_missing, b->bad[1].percent_with_missing);
}

TEST(Metrics, NonFiniteEstimateCountsAsMissing) {
  const std::vector<float> truth = {5, 5};
  const std::vector<float> est = {std::numeric_limits<float>::infinity(), 5};
  auto m = evaluate_disparity(view_of(est, 2, 1), view_of(truth, 2, 1));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->estimated_pixels, 1);
  EXPECT_NEAR(m->density_percent, 50.0, 1e-9);
}

TEST(Metrics, Errors) {
  auto sizes = evaluate_disparity(view_of(kEstimate, 5, 1), view_of(kTruth, 1, 5));
  ASSERT_FALSE(sizes.has_value());
  EXPECT_EQ(sizes.status().message(),
            "estimate is 5x1 but ground truth is 1x5: sizes must be equal");
  const std::vector<std::uint8_t> mask = {1, 1};
  auto masksize = evaluate_disparity(view_of(kEstimate, 5, 1), view_of(kTruth, 5, 1),
                                     ImageView<const std::uint8_t>(mask.data(), 2, 1));
  ASSERT_FALSE(masksize.has_value());
  EXPECT_EQ(masksize.status().message(),
            "mask is 2x1 but ground truth is 5x1: sizes must be equal");
  const std::vector<float> zeros = {0, 0, 0, 0, 0};
  auto none = evaluate_disparity(view_of(kEstimate, 5, 1), view_of(zeros, 5, 1));
  ASSERT_FALSE(none.has_value());
  EXPECT_EQ(none.status().message(), "ground truth has no valid pixel (all 0 or not finite)");
  const std::vector<std::uint8_t> off = {0, 0, 1, 0, 0};  // only a pixel without truth
  auto masked_none = evaluate_disparity(view_of(kEstimate, 5, 1), view_of(kTruth, 5, 1),
                                        ImageView<const std::uint8_t>(off.data(), 5, 1));
  ASSERT_FALSE(masked_none.has_value());
  EXPECT_EQ(masked_none.status().message(), "no pixel inside the mask has ground truth");
}

}  // namespace
}  // namespace stereomap::stereo
