#include "stereomap/io/thumbnail.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace stereomap::io {
namespace {

TEST(EncodeThumbnail, ShrinksScalesAndDecodes) {
  Image<std::uint8_t> img(640, 480, 10);
  for (int x = 0; x < 640; ++x) img(x, 0) = 10;
  auto png = encode_thumbnail(img.view(), {.max_width_px = 160, .gain = 2.0});
  ASSERT_TRUE(png) << png.status().message();
  EXPECT_EQ(png->substr(1, 3), "PNG");
  const std::vector<unsigned char> bytes(png->begin(), png->end());
  const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(decoded.cols, 160);
  ASSERT_EQ(decoded.rows, 120);
  EXPECT_EQ(decoded.type(), CV_8UC1);
  EXPECT_EQ(decoded.at<std::uint8_t>(60, 80), 20);
  // A narrow image keeps its size.
  Image<std::uint8_t> small(40, 30, 7);
  auto same = encode_thumbnail(small.view(), {});
  ASSERT_TRUE(same);
  const std::vector<unsigned char> b2(same->begin(), same->end());
  EXPECT_EQ(cv::imdecode(b2, cv::IMREAD_UNCHANGED).cols, 40);
}

TEST(EncodeThumbnail, RefusesEmptyImagesAndBadOptions) {
  EXPECT_EQ(encode_thumbnail(ImageView<const std::uint8_t>(), {}).status().message(),
            "thumbnail: the image is empty");
  Image<std::uint8_t> img(20, 20);
  EXPECT_EQ(encode_thumbnail(img.view(), {.max_width_px = 8}).status().message(),
            "thumbnail.max_width_px = 8: must be in [16, 4096]");
  EXPECT_FALSE(encode_thumbnail(img.view(), {.gain = 0.0}));
  EXPECT_FALSE(encode_thumbnail(img.view(), {.gain = std::nan("")}));
}

TEST(EncodeThumbnail, JpegOfACameraImageDecodesAtTheThumbnailSize) {
  Image<std::uint8_t> img(1242, 375);
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) img(x, y) = static_cast<std::uint8_t>((x / 8 + y / 8) % 2 ? 200 : 40);
  }
  auto jpg = encode_thumbnail(img.view(), {.format = ThumbnailFormat::kJpeg});
  ASSERT_TRUE(jpg) << jpg.status().message();
  EXPECT_EQ(static_cast<unsigned char>((*jpg)[0]), 0xFF);  // the JPEG SOI marker
  EXPECT_EQ(static_cast<unsigned char>((*jpg)[1]), 0xD8);
  const std::vector<unsigned char> bytes(jpg->begin(), jpg->end());
  const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(decoded.cols, 320);
  EXPECT_EQ(decoded.rows, 97);  // 375 · 320 / 1242, rounded
  EXPECT_EQ(decoded.type(), CV_8UC1);
  EXPECT_EQ(encode_thumbnail(img.view(), {.jpeg_quality = 0}).status().message(),
            "thumbnail.jpeg_quality = 0: must be in [1, 100]");
}

// The live page's panel and `run --save-thumbnails` both show a disparity this way: D is white,
// level d is 255·d / D rounded, more than D saturates, and the PNG keeps the levels exact.
TEST(EncodeDisparityThumbnail, StretchesLevelsSoThatTheMaximumIsWhite) {
  constexpr int kMaxDisparity = 20;
  Image<std::uint8_t> disparity(40, 30, 0);
  const int levels[] = {0, 1, 8, 19, 20, 25};
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) disparity(x, y) = static_cast<std::uint8_t>(levels[x / 7]);
  }
  auto png = encode_disparity_thumbnail(disparity.view(), kMaxDisparity);
  ASSERT_TRUE(png) << png.status().message();
  const std::vector<unsigned char> bytes(png->begin(), png->end());
  const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(decoded.type(), CV_8UC1);
  ASSERT_EQ(decoded.size(), cv::Size(40, 30));
  const int expected[] = {0, 13, 102, 242, 255, 255};  // 255·d / 20, rounded; 25 saturates
  for (int i = 0; i < 6; ++i) EXPECT_EQ(decoded.at<std::uint8_t>(15, 7 * i + 3), expected[i]) << i;
  // The bytes of encode_thumbnail with the gain 255 / D: the helper is only that gain.
  auto same = encode_thumbnail(disparity.view(), {.gain = 255.0 / kMaxDisparity});
  ASSERT_TRUE(same);
  EXPECT_EQ(*png, *same);
  EXPECT_EQ(encode_disparity_thumbnail(disparity.view(), 255).value(),
            encode_thumbnail(disparity.view(), {}).value());  // a gain of 1
  EXPECT_FALSE(encode_disparity_thumbnail(disparity.view(), 0));
  EXPECT_FALSE(encode_disparity_thumbnail(disparity.view(), -4));
}

}  // namespace
}  // namespace stereomap::io
