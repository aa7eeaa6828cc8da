#include "stereomap/vision/planes.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "stereomap/vision/test_images.h"

namespace stereomap::vision {
namespace {

using testing::parse_levels;

std::vector<Plane> planes_of(ConstDisparityView img, PlaneOptions options,
                             PlaneStats* stats = nullptr, Labelling* out = nullptr) {
  Labelling l;
  label_objects({}, img, l);
  std::vector<Plane> planes;
  const PlaneStats st = fit_planes(options, l, planes);
  if (stats) *stats = st;
  if (out) *out = l;
  return planes;
}

// Twice the signed area (shoelace); positive for counter-clockwise with y up.
long long twice_area_y_up(const std::vector<PixelPoint>& hull) {
  long long sum = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const PixelPoint& a = hull[i];
    const PixelPoint& b = hull[(i + 1) % hull.size()];
    sum += static_cast<long long>(a.x) * b.y - static_cast<long long>(b.x) * a.y;
  }
  return sum;
}

TEST(Planes, EachObjectBecomesItsBoundingRectangle) {
  Disparity img = parse_levels(R"(
    .  .  .  .  .  .  .  .
    .  8  8  8  .  .  .  .
    .  8  8  8  8  8  .  .
    .  8  8  8  .  .  .  .
    .  .  .  .  .  3  3  3
    .  .  .  .  .  3  3  3
    .  .  .  .  .  3  3  3)");
  PlaneStats stats;
  const auto planes = planes_of(img.view(), {}, &stats);
  ASSERT_EQ(planes.size(), 2u);
  EXPECT_EQ(planes[0].level, 8);
  EXPECT_EQ((std::array{planes[0].min_x, planes[0].max_x, planes[0].min_y, planes[0].max_y}),
            (std::array{1, 5, 1, 3}));
  EXPECT_EQ(planes[0].pixel_count, 11);
  EXPECT_TRUE(planes[0].hull.empty());
  EXPECT_EQ(planes[1].level, 3);
  EXPECT_EQ((std::array{planes[1].min_x, planes[1].max_x, planes[1].min_y, planes[1].max_y}),
            (std::array{5, 7, 4, 6}));
  EXPECT_EQ(stats.planes, 2);
  EXPECT_EQ(stats.objects_dropped, 0);
}

TEST(Planes, MinPixelsDropsSmallerObjects) {
  Disparity img(12, 5, 0);
  for (int y = 1; y < 4; ++y) {
    for (int x = 1; x < 4; ++x) img(x, y) = 5;  // 9 pixels
    for (int x = 5; x < 11; ++x) img(x, y) = 6;  // 18 pixels
  }
  PlaneStats stats;
  auto planes = planes_of(img.view(), {.min_pixels = 10}, &stats);
  ASSERT_EQ(planes.size(), 1u);
  EXPECT_EQ(planes[0].pixel_count, 18);
  EXPECT_EQ(stats.objects_dropped, 1);
  EXPECT_EQ(planes_of(img.view(), {.min_pixels = 9}).size(), 2u);
  EXPECT_EQ(planes_of(img.view(), {.min_pixels = 19}).size(), 0u);
}

TEST(Planes, HullOfATriangleHasItsThreeCornersCounterClockwiseWithYUp) {
  // A right triangle (rows grow by one pixel), corners (1,1), (1,5), (5,5).
  Disparity img = parse_levels(R"(
    .  .  .  .  .  .  .
    .  4  .  .  .  .  .
    .  4  4  .  .  .  .
    .  4  4  4  .  .  .
    .  4  4  4  4  .  .
    .  4  4  4  4  4  .
    .  .  .  .  .  .  .)");
  PlaneStats stats;
  const auto planes = planes_of(img.view(), {.shape = PlaneShape::kRectangleAndHull}, &stats);
  ASSERT_EQ(planes.size(), 1u);
  std::vector<PixelPoint> hull = planes[0].hull;
  ASSERT_EQ(hull.size(), 3u);
  EXPECT_GT(twice_area_y_up(hull), 0);
  EXPECT_EQ(twice_area_y_up(hull), 16);  // legs of 4 pixels (between centres): 4·4
  std::sort(hull.begin(), hull.end(),
            [](PixelPoint a, PixelPoint b) { return std::tie(a.x, a.y) < std::tie(b.x, b.y); });
  EXPECT_EQ(hull, (std::vector<PixelPoint>{{1, 1}, {1, 5}, {5, 5}}));
  EXPECT_EQ(stats.hull_points, 3);
}

TEST(Planes, HullFromRowEndsEqualsHullOfAllPixelsAndContainsThem) {
  for (std::uint32_t seed = 40; seed < 60; ++seed) {
    Disparity img = testing::random_levels(67, 45, 4, seed, 10, 0.1);
    Labelling l;
    const auto planes = planes_of(img.view(), {.shape = PlaneShape::kRectangleAndHull}, nullptr, &l);
    ASSERT_EQ(planes.size(), l.objects.size());
    for (std::size_t i = 0; i < planes.size(); ++i) {
      std::vector<cv::Point> all;
      for (int y = 0; y < img.height(); ++y) {
        for (int x = 0; x < img.width(); ++x) {
          if (l.labels(x, y) == l.objects[i].label) all.emplace_back(x, y);
        }
      }
      std::vector<cv::Point> expected;
      cv::convexHull(all, expected, false, true);
      std::vector<cv::Point> got;
      for (const PixelPoint& p : planes[i].hull) got.emplace_back(p.x, p.y);
      ASSERT_EQ(got, expected) << "seed " << seed << " object " << i;
      EXPECT_GE(twice_area_y_up(planes[i].hull), 0);
      for (const cv::Point& p : all) {
        ASSERT_GE(cv::pointPolygonTest(got, cv::Point2f(p), false), 0) << p;
      }
    }
  }
}

TEST(Planes, EveryRectangleContainsItsObjectsPixels) {
  for (std::uint32_t seed = 60; seed < 80; ++seed) {
    Disparity img = testing::random_levels(89, 57, 5, seed, 12, 0.1);
    Labelling l;
    const auto planes = planes_of(img.view(), {}, nullptr, &l);
    ASSERT_EQ(planes.size(), l.objects.size());
    for (std::size_t i = 0; i < planes.size(); ++i) {
      const Plane& p = planes[i];
      int inside = 0;
      for (int y = 0; y < img.height(); ++y) {
        for (int x = 0; x < img.width(); ++x) {
          if (l.labels(x, y) != l.objects[i].label) continue;
          ASSERT_TRUE(x >= p.min_x && x <= p.max_x && y >= p.min_y && y <= p.max_y);
          ASSERT_EQ(img(x, y), p.level);
          ++inside;
        }
      }
      EXPECT_EQ(inside, p.pixel_count);
    }
  }
}

TEST(Planes, ValidateNamesFieldValueAndRule) {
  EXPECT_TRUE(validate(PlaneOptions{}).is_ok());
  EXPECT_EQ(validate(PlaneOptions{.min_pixels = -3}).message(),
            "planes.min_pixels = -3: must be >= 0");
}

}  // namespace
}  // namespace stereomap::vision

namespace stereomap::vision {
namespace {

TEST(Planes, SubpixelPlanesSpreadingTooMuchAreDropped) {
  // Two 10×10 objects on bin 1 (fixed 1 px bins): one at 5 px exactly, one whose pixels are
  // 4.6 and 5.4 px (spread 0.4 px).
  Image<std::uint16_t> bins(24, 12, 0), sixteenths(24, 12, 0);
  for (int y = 1; y < 11; ++y) {
    for (int x = 1; x < 11; ++x) {
      bins(x, y) = 5;
      sixteenths(x, y) = 80;
      bins(x + 12, y) = 6;
      sixteenths(x + 12, y) = static_cast<std::uint16_t>((x + y) % 2 ? 90 : 102);
    }
  }
  Labelling l;
  label_objects({}, ImageView<const std::uint16_t>(bins.view()),
                ImageView<const std::uint16_t>(sixteenths.view()), l);
  ASSERT_EQ(l.objects.size(), 2u);
  std::vector<Plane> planes;
  PlaneStats s = fit_subpixel_planes({}, l, planes);
  ASSERT_EQ(planes.size(), 2u);
  EXPECT_DOUBLE_EQ(planes[0].disparity_px, 6.0);  // larger bin first
  EXPECT_DOUBLE_EQ(planes[0].disparity_spread_px, 6.0 / 16);
  EXPECT_DOUBLE_EQ(planes[1].disparity_spread_px, 0.0);
  s = fit_subpixel_planes({.max_spread_px = 0.3}, l, planes);
  ASSERT_EQ(planes.size(), 1u);
  EXPECT_EQ(planes[0].level, 5);
  EXPECT_EQ(s.spread_dropped, 1);
  EXPECT_FALSE(validate(PlaneOptions{.max_spread_px = -1}).is_ok());
}

}  // namespace
}  // namespace stereomap::vision
