#include "stereomap/pipeline/thumbnails.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "stereomap/io/test_dir.h"

namespace stereomap::pipeline {
namespace {

namespace fs = std::filesystem;

class ThumbnailsTest : public io::testing::TempDirTest {
 protected:
  ThumbnailsTest() : TempDirTest("stereomap_thumbnails_test_") {}

  static cv::Mat decode(const fs::path& p) {
    const std::string bytes = slurp(p);
    return cv::imdecode(std::vector<unsigned char>(bytes.begin(), bytes.end()), cv::IMREAD_UNCHANGED);
  }
  std::vector<std::string> files_in_thumbs() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_ / "thumbs")) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }
};

TEST(ThumbnailNames, AreTheFrameNumberInSixDigits) {
  EXPECT_EQ(left_thumbnail_name(0), "thumbs/000000-left.jpg");
  EXPECT_EQ(disparity_thumbnail_name(12), "thumbs/000012-disparity.png");
  EXPECT_EQ(left_thumbnail_name(1234567), "thumbs/1234567-left.jpg");
}

TEST_F(ThumbnailsTest, WritesEveryNthFrameShrunkWithTheLivePagesScale) {
  auto w = ThumbnailWriter::create(dir_, 3, 20);
  ASSERT_TRUE(w) << w.status().message();
  Image<std::uint8_t> left(640, 480, 90);
  Disparity disparity(640, 480, 10);
  for (long frame = 0; frame < 7; ++frame) {
    ASSERT_TRUE(w->write(frame, left.view(), disparity.view()));
  }
  EXPECT_EQ(files_in_thumbs(),
            (std::vector<std::string>{"000000-disparity.png", "000000-left.jpg",
                                      "000003-disparity.png", "000003-left.jpg",
                                      "000006-disparity.png", "000006-left.jpg"}));
  const cv::Mat l = decode(dir_ / left_thumbnail_name(3));
  ASSERT_EQ(l.cols, 320);
  ASSERT_EQ(l.rows, 240);
  EXPECT_EQ(l.type(), CV_8UC1);
  EXPECT_NEAR(l.at<std::uint8_t>(120, 160), 90, 2);  // JPEG: close, not exact
  const cv::Mat d = decode(dir_ / disparity_thumbnail_name(3));
  ASSERT_EQ(d.cols, 320);
  EXPECT_EQ(d.at<std::uint8_t>(120, 160), 128);  // 10 · 255 / 20, rounded
  EXPECT_EQ(w->frames_written(), 3);
  long long bytes = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "thumbs")) bytes += fs::file_size(e.path());
  EXPECT_EQ(w->bytes_written(), bytes);
  const nlohmann::json j = w->json();
  EXPECT_EQ(j["every_frames"], 3);
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["bytes"], bytes);
  EXPECT_EQ(j["max_width_px"], 320);
  EXPECT_EQ(j["left"], "thumbs/%06ld-left.jpg");
  EXPECT_EQ(j["disparity"], "thumbs/%06ld-disparity.png");
}

TEST_F(ThumbnailsTest, AFolderThatCannotBeMadeIsOneLineNamingIt) {
  std::ofstream(dir_ / "thumbs") << "a file where the folder goes";
  auto w = ThumbnailWriter::create(dir_, 1, 20);
  ASSERT_FALSE(w);
  const std::string& m = w.status().message();
  EXPECT_EQ(m.rfind((dir_ / "thumbs").string() + ": cannot create the thumbnails' folder", 0), 0u) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  EXPECT_EQ(ThumbnailWriter::create(dir_, 0, 20).status().message(),
            "thumbnails_every_frames = 0: must be in [1, 100000]");
}

TEST_F(ThumbnailsTest, AFailedWriteNamesTheFileAndKeepsWhatWasWritten) {
  auto w = ThumbnailWriter::create(dir_, 1, 20);
  ASSERT_TRUE(w);
  Image<std::uint8_t> left(64, 48, 90);
  Disparity disparity(64, 48, 10);
  ASSERT_TRUE(w->write(0, left.view(), disparity.view()));
  const std::string before = slurp(dir_ / left_thumbnail_name(0));
  // A folder where frame 1's left thumbnail goes: the rename over it fails.
  fs::create_directories(dir_ / left_thumbnail_name(1) / "x");
  const Status st = w->write(1, left.view(), disparity.view());
  ASSERT_FALSE(st);
  EXPECT_EQ(st.message().rfind((dir_ / left_thumbnail_name(1)).string() + ": ", 0), 0u)
      << st.message();
  EXPECT_EQ(st.message().find('\n'), std::string::npos);
  EXPECT_EQ(slurp(dir_ / left_thumbnail_name(0)), before);
  EXPECT_TRUE(fs::exists(dir_ / disparity_thumbnail_name(0)));
  EXPECT_EQ(w->frames_written(), 1);
  // No temporary file is left behind.
  for (const auto& name : files_in_thumbs()) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
}

TEST_F(ThumbnailsTest, AnEmptyImageIsAnErrorNamingTheFile) {
  auto w = ThumbnailWriter::create(dir_, 1, 20);
  ASSERT_TRUE(w);
  Disparity disparity(64, 48, 10);
  const Status st = w->write(0, ImageView<const std::uint8_t>(), disparity.view());
  EXPECT_EQ(st.message(),
            (dir_ / left_thumbnail_name(0)).string() + ": thumbnail: the image is empty");
}

}  // namespace
}  // namespace stereomap::pipeline
