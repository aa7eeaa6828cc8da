#include "stereomap/mapping/distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace stereomap::mapping {
namespace {

TEST(DistanceModel, ThesisTableIsTable33InMillimetres) {
  auto m = DistanceModel::create(thesis_distance_table());
  ASSERT_TRUE(m.has_value()) << m.status().message();
  EXPECT_NEAR(*m->range_mm(1), 10.6 * 304.8, 1e-9);
  EXPECT_NEAR(*m->range_mm(10), 7.0 * 304.8, 1e-9);
  EXPECT_NEAR(*m->range_mm(20), 3.0 * 304.8, 1e-9);
  EXPECT_FALSE(m->range_mm(0).has_value());   // no disparity
  EXPECT_FALSE(m->range_mm(21).has_value());  // past the table
  EXPECT_FALSE(m->range_mm(-1).has_value());
  EXPECT_FALSE(m->range_mm(256).has_value());
}

TEST(DistanceModel, UserTableAndPinholeWithOffset) {
  DistanceModelOptions t;
  t.kind = DistanceModelKind::kTable;
  t.table_mm = {3000, 2000, 2000, 1500};
  auto table = DistanceModel::create(t);
  ASSERT_TRUE(table.has_value());
  EXPECT_EQ(*table->range_mm(3), 2000.0);
  EXPECT_FALSE(table->range_mm(5).has_value());

  StereoRig rig;
  rig.intrinsics.fx = 250;
  rig.baseline_mm = 90;
  auto plain = DistanceModel::create(pinhole_distance(rig));
  ASSERT_TRUE(plain.has_value());
  EXPECT_DOUBLE_EQ(*plain->range_mm(10), 2250.0);
  auto offset = DistanceModel::create(pinhole_distance(rig, -2.0));
  ASSERT_TRUE(offset.has_value());
  EXPECT_FALSE(offset->range_mm(2).has_value());  // d + d0 = 0: at infinity
  EXPECT_DOUBLE_EQ(*offset->range_mm(3), 22500.0);
  EXPECT_DOUBLE_EQ(*offset->range_mm(12), 2250.0);
}

TEST(DistanceModel, ValidateNamesFieldValueAndRule) {
  DistanceModelOptions t;
  t.kind = DistanceModelKind::kTable;
  EXPECT_NE(validate(t).message().find("distance.table_mm"), std::string::npos);
  t.table_mm = {3000, -1};
  EXPECT_NE(validate(t).message().find("distance.table_mm[1] = -1"), std::string::npos);
  t.table_mm = {1000, 2000};
  EXPECT_NE(validate(t).message().find("must not exceed"), std::string::npos);
  DistanceModelOptions p;
  EXPECT_NE(validate(p).message().find("distance.focal_baseline_px_mm = 0"), std::string::npos);
  p.focal_baseline_px_mm = 1000;
  p.disparity_offset_px = std::nan("");
  EXPECT_NE(validate(p).message().find("distance.disparity_offset_px"), std::string::npos);
  EXPECT_FALSE(DistanceModel::create(p).has_value());
}

TEST(FitDistance, ExactSamplesGiveExactParameters) {
  std::vector<DistanceSample> s;
  for (double d = 1; d <= 20; d += 0.5) s.push_back({d, 22500.0 / (d + 1.5)});
  auto fit = fit_distance(s);
  ASSERT_TRUE(fit.has_value()) << fit.status().message();
  EXPECT_NEAR(fit->focal_baseline_px_mm, 22500.0, 1e-6);
  EXPECT_NEAR(fit->disparity_offset_px, 1.5, 1e-9);
  EXPECT_LT(fit->max_abs_residual_mm, 1e-6);
  ASSERT_EQ(fit->residual_mm.size(), s.size());
  // Rows per rounded level, increasing; 1.5 and 2.0 both round to 2 (lround: halves away from 0).
  ASSERT_FALSE(fit->levels.empty());
  EXPECT_EQ(fit->levels.front().level, 1);
  EXPECT_EQ(fit->levels.back().level, 20);
  for (std::size_t i = 1; i < fit->levels.size(); ++i) {
    EXPECT_LT(fit->levels[i - 1].level, fit->levels[i].level);
  }
  EXPECT_NEAR(fit->levels.back().model_mm, 22500.0 / 21.5, 1e-6);
}

TEST(FitDistance, RecoversFocalBaselineAndOffsetFromNoisySamples) {
  // Synthetic version of the thesis's procedure: an object moved away step by step, ten
  // readings per step, disparity measured with 0.25 px of noise (a DP matcher's sub-level
  // jitter). Measured errors: +0.36 % and +0.055 px with this seed, at most 0.92 % and 0.10 px
  // over seeds 1-8; the bounds below hold for all of them (docs/accuracy.md, "Distance fit").
  const double fb = 22500, d0 = 1.5;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.25);
  std::vector<DistanceSample> s;
  for (double z = 900; z <= 3300; z += 100) {
    for (int i = 0; i < 10; ++i) s.push_back({fb / z - d0 + noise(rng), z});
  }
  auto fit = fit_distance(s);
  ASSERT_TRUE(fit.has_value()) << fit.status().message();
  EXPECT_NEAR(fit->focal_baseline_px_mm, fb, 0.01 * fb);
  EXPECT_NEAR(fit->disparity_offset_px, d0, 0.15);
  EXPECT_GT(fit->rms_residual_mm, 0.0);
}

TEST(FitDistance, RejectsDegenerateInput) {
  EXPECT_NE(fit_distance(std::vector<DistanceSample>{{5, 1000}}).status().message().find(
                "at least 2"),
            std::string::npos);
  EXPECT_NE(fit_distance(std::vector<DistanceSample>{{5, 1000}, {5, 1200}}).status().message().find(
                "two different disparities"),
            std::string::npos);
  EXPECT_NE(fit_distance(std::vector<DistanceSample>{{5, 1000}, {10, 2000}}).status().message().find(
                "does not fall"),
            std::string::npos);
  EXPECT_NE(fit_distance(std::vector<DistanceSample>{{5, 1000}, {10, -2}}).status().message().find(
                "sample 2"),
            std::string::npos);
  EXPECT_FALSE(fit_distance(std::vector<DistanceSample>{{std::nan(""), 1000}, {10, 500}}).has_value());
}

}  // namespace
}  // namespace stereomap::mapping

namespace stereomap::mapping {
namespace {

TEST(DistanceModel, SubpixelRangesAgreeWithLevelsAndInterpolateTables) {
  DistanceModelOptions o;
  o.focal_baseline_px_mm = 22500;
  o.disparity_offset_px = 0.5;
  auto pin = DistanceModel::create(o);
  ASSERT_TRUE(pin.has_value());
  for (int level = 1; level <= 255; ++level) {
    ASSERT_EQ(pin->range_at_mm(level), pin->range_mm(level)) << level;
  }
  EXPECT_DOUBLE_EQ(*pin->range_at_mm(11.25), 22500 / 11.75);
  EXPECT_DOUBLE_EQ(*pin->range_at_mm(0.25), 22500 / 0.75);
  EXPECT_FALSE(pin->range_at_mm(0.0).has_value());
  EXPECT_FALSE(pin->range_at_mm(std::nan("")).has_value());
  EXPECT_FALSE(pin->range_at_mm(300.0).has_value());
  auto table = DistanceModel::create(thesis_distance_table());
  ASSERT_TRUE(table.has_value());
  const double l3 = *table->range_mm(3), l4 = *table->range_mm(4);
  EXPECT_DOUBLE_EQ(*table->range_at_mm(3.25), l3 + 0.25 * (l4 - l3));
  EXPECT_FALSE(table->range_at_mm(20.5).has_value());  // past the table's last level
  EXPECT_FALSE(table->range_at_mm(0.5).has_value());   // below level 1
}

}  // namespace
}  // namespace stereomap::mapping
