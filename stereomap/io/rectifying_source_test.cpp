#include "stereomap/io/rectifying_source.h"

#include <gtest/gtest.h>

#include "stereomap/io/test_data.h"
#include "stereomap/io/test_source.h"

namespace stereomap::io {
namespace {

using testing::flat_frame;
using testing::raw_calibration;
using testing::ScriptedSource;

// A frame of raw_calibration()'s size whose images are ramps, so that moving pixels changes them.
StereoFrame ramp_frame(long index) {
  StereoFrame f = flat_frame(index, 640, 480, 0);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      f.left.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x + y) / 5);
      f.right.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((2 * y + x) / 7);
    }
  }
  return f;
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(RectifyingSource, AppliesTheRectifiersMapsAndKeepsTheRestOfTheFrame) {
  auto rectifier = stereo::Rectifier::create(raw_calibration());
  ASSERT_TRUE(rectifier.has_value()) << rectifier.status().message();
  ASSERT_FALSE(rectifier->passes_through());
  const StereoFrame raw = ramp_frame(7);
  stereo::RectifiedPair expected;
  ASSERT_TRUE(rectifier->rectify(raw.left, raw.right, expected).is_ok());
  ASSERT_FALSE(same_pixels(expected.left, raw.left));  // the maps do move pixels

  std::vector<Expected<StereoFrame>> script;
  script.emplace_back(ramp_frame(7));
  auto source = make_rectifying_source(std::make_unique<ScriptedSource>(std::move(script), 1, 15.0),
                                       std::move(*rectifier));
  EXPECT_EQ(source->size(), 1);
  EXPECT_DOUBLE_EQ(source->rate_hz(), 15.0);
  auto f = source->next();
  ASSERT_TRUE(f.has_value() && f->has_value()) << f.status().message();
  EXPECT_TRUE(same_pixels((*f)->left, expected.left));
  EXPECT_TRUE(same_pixels((*f)->right, expected.right));
  EXPECT_EQ((*f)->index, 7);
  EXPECT_EQ((*f)->name, "frame-7");
  ASSERT_TRUE((*f)->odometry.has_value());
  EXPECT_DOUBLE_EQ((*f)->odometry->x_mm, 70.0);
  auto end = source->next();
  ASSERT_TRUE(end.has_value());
  EXPECT_FALSE(end->has_value());
}

// The inner source's errors pass as they are; a pair of the wrong size is an error that names
// the frame; either way the next frame follows.
TEST(RectifyingSource, PassesErrorsThroughAndNamesTheFrameItCannotRectify) {
  auto rectifier = stereo::Rectifier::create(raw_calibration());
  ASSERT_TRUE(rectifier.has_value()) << rectifier.status().message();
  std::vector<Expected<StereoFrame>> script;
  script.emplace_back(Status::error("left/000000.png: cannot decode"));
  script.emplace_back(flat_frame(1, 32, 24, 50));
  script.emplace_back(ramp_frame(2));
  auto source = make_rectifying_source(std::make_unique<ScriptedSource>(std::move(script)),
                                       std::move(*rectifier));
  auto inner_error = source->next();
  ASSERT_FALSE(inner_error.has_value());
  EXPECT_EQ(inner_error.status().message(), "left/000000.png: cannot decode");
  auto wrong_size = source->next();
  ASSERT_FALSE(wrong_size.has_value());
  EXPECT_EQ(wrong_size.status().message().rfind("frame-1: ", 0), 0u)
      << wrong_size.status().message();
  auto next = source->next();
  ASSERT_TRUE(next.has_value() && next->has_value()) << next.status().message();
  EXPECT_EQ((*next)->index, 2);
  EXPECT_EQ((*next)->left.size(), cv::Size(640, 480));
}

}  // namespace
}  // namespace stereomap::io
