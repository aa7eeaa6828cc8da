#include "stereomap/io/frame_source.h"

#include <gtest/gtest.h>

#include "stereomap/io/test_source.h"

namespace stereomap::io {
namespace {

using testing::flat_frame;
using testing::ScriptedSource;

// A video's first frame, read for the image size, comes first, and none of the rest is lost.
TEST(PrependFrame, GivesTheFirstFrameThenTheRestThenTheEnd) {
  std::vector<Expected<StereoFrame>> rest;
  rest.emplace_back(flat_frame(1, 4, 3, 20));
  rest.emplace_back(flat_frame(2, 4, 3, 30));
  auto source = prepend_frame(flat_frame(0, 4, 3, 10),
                              std::make_unique<ScriptedSource>(std::move(rest), 3, 25.0));
  EXPECT_EQ(source->size(), 3);
  EXPECT_DOUBLE_EQ(source->rate_hz(), 25.0);
  for (long k = 0; k < 3; ++k) {
    auto f = source->next();
    ASSERT_TRUE(f.has_value() && f->has_value()) << "frame " << k;
    EXPECT_EQ((*f)->index, k);
    EXPECT_EQ((*f)->name, "frame-" + std::to_string(k));
    EXPECT_EQ((*f)->left.at<std::uint8_t>(2, 3), 10 * (k + 1));
  }
  for (int again = 0; again < 2; ++again) {
    auto end = source->next();
    ASSERT_TRUE(end.has_value());
    EXPECT_FALSE(end->has_value());
  }
}

TEST(PrependFrame, PassesTheRestsErrorsThrough) {
  std::vector<Expected<StereoFrame>> rest;
  rest.emplace_back(Status::error("camera:0: frame 1 lost"));
  rest.emplace_back(flat_frame(2, 4, 3, 30));
  auto source = prepend_frame(flat_frame(0, 4, 3, 10),
                              std::make_unique<ScriptedSource>(std::move(rest)));
  EXPECT_EQ(source->size(), -1);
  EXPECT_DOUBLE_EQ(source->rate_hz(), 0.0);
  auto first = source->next();
  ASSERT_TRUE(first.has_value() && first->has_value());
  EXPECT_EQ((*first)->index, 0);
  auto bad = source->next();
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.status().message(), "camera:0: frame 1 lost");
  auto after = source->next();
  ASSERT_TRUE(after.has_value() && after->has_value());
  EXPECT_EQ((*after)->index, 2);
}

}  // namespace
}  // namespace stereomap::io
