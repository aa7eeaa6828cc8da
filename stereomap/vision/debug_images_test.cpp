#include "stereomap/vision/debug_images.h"

#include <gtest/gtest.h>

#include "stereomap/vision/test_images.h"

namespace stereomap::vision {
namespace {

using testing::parse_levels;

TEST(DebugImages, LevelsAreScaledToTheMaximumDisparity) {
  Disparity img = parse_levels("0 10 20 30");
  const cv::Mat m = render_levels(img.view(), 20);
  ASSERT_EQ(m.type(), CV_8UC1);
  EXPECT_EQ(m.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(m.at<std::uint8_t>(0, 1), 127);
  EXPECT_EQ(m.at<std::uint8_t>(0, 2), 255);
  EXPECT_EQ(m.at<std::uint8_t>(0, 3), 255);  // above D: saturated, not wrapped
}

TEST(DebugImages, ChangesShowErasedRedSetGreenKeptGray) {
  Disparity before = parse_levels("5 5 0 7 0");
  Disparity after = parse_levels("0 6 9 7 0");
  const cv::Mat m = render_changes(before.view(), after.view());
  ASSERT_EQ(m.type(), CV_8UC3);
  EXPECT_EQ(m.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(m.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 200, 0));
  EXPECT_EQ(m.at<cv::Vec3b>(0, 2), cv::Vec3b(0, 200, 0));
  EXPECT_EQ(m.at<cv::Vec3b>(0, 3), cv::Vec3b(70, 70, 70));
  EXPECT_EQ(m.at<cv::Vec3b>(0, 4), cv::Vec3b(0, 0, 0));
}

TEST(DebugImages, ObjectsInFalseColourWithRectanglesAndHulls) {
  Disparity img(20, 12, 0);
  for (int y = 2; y < 9; ++y) {
    for (int x = 3; x < 3 + (y - 1); ++x) img(x, y) = 9;  // a triangle
    for (int x = 12; x < 18; ++x) img(x, y) = 5;
  }
  VisionOptions o = *vision_preset("corridor");
  o.spikes.max_run = 0;
  o.meld.mask_level = 1;
  o.labels.min_level = 1;
  o.planes.shape = PlaneShape::kRectangleAndHull;
  auto result = run_vision_stages(o, img.view(), {}, KeepIntermediates::kYes);
  ASSERT_TRUE(result.has_value());
  ASSERT_EQ(result->planes.size(), 2u);

  const cv::Mat rect = render_objects(result->labelling, result->planes);
  const Plane& tri = result->planes[0];
  // Rectangle corners are white; an inner pixel has its label's colour, not black or white.
  EXPECT_EQ(rect.at<cv::Vec3b>(tri.min_y, tri.min_x), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(rect.at<cv::Vec3b>(tri.max_y, tri.max_x), cv::Vec3b(255, 255, 255));
  const cv::Vec3b inner = rect.at<cv::Vec3b>(7, 5);
  EXPECT_NE(inner, cv::Vec3b(0, 0, 0));
  EXPECT_NE(inner, cv::Vec3b(255, 255, 255));
  EXPECT_NE(inner, rect.at<cv::Vec3b>(5, 14));  // the other object has another colour
  // The hull picture leaves the rectangle's empty corner (top right of the triangle) black.
  const cv::Mat hull = render_objects(result->labelling, result->planes, PlaneOutline::kHull);
  EXPECT_EQ(hull.at<cv::Vec3b>(tri.min_y, tri.max_x), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(hull.at<cv::Vec3b>(tri.max_y, tri.max_x), cv::Vec3b(0, 255, 255));

  std::vector<std::string> names;
  for (const auto& d : render_debug_images(*result, 20)) {
    names.push_back(d.name);
    EXPECT_EQ(d.image.cols, 20);
    EXPECT_EQ(d.image.rows, 12);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"0_input", "1_floor", "1_floor_removed", "2_hss",
                                             "2_hss_removed", "3_meld", "3_meld_changed",
                                             "4_objects", "5_hulls"}));
  result->intermediates.reset();
  for (Plane& p : result->planes) p.hull.clear();
  const auto only = render_debug_images(*result, 20);
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0].name, "4_objects");
}

}  // namespace
}  // namespace stereomap::vision
