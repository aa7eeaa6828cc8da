#include "stereomap/io/dataset_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "stereomap/io/test_data.h"
#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

class DatasetSourceTest : public testing::TempDirTest {
 protected:
  DatasetSourceTest() : TempDirTest("stereomap_dataset_source_") {}

  void write_set() { testing::write_tiny_dataset(dir_); }

  std::unique_ptr<FrameSource> open(GtDisparity gt) {
    auto ds = Dataset::open(dir_);
    EXPECT_TRUE(ds.has_value()) << ds.status().message();
    return ds ? make_dataset_source(std::move(*ds), gt) : nullptr;
  }
};

namespace fs = std::filesystem;

TEST_F(DatasetSourceTest, YieldsTheFramesWithTheirPosesSonarAndTrueDisparity) {
  write_set();
  auto source = open(GtDisparity::kRead);
  ASSERT_NE(source, nullptr);
  EXPECT_EQ(source->size(), 3);
  EXPECT_NEAR(source->rate_hz(), 10.0, 1e-9);  // 2 intervals in 0.2 s
  for (int i = 0; i < 3; ++i) {
    auto f = source->next();
    ASSERT_TRUE(f.has_value()) << f.status().message();
    ASSERT_TRUE(f->has_value()) << "frame " << i;
    const StereoFrame& frame = **f;
    EXPECT_EQ(frame.index, i);
    EXPECT_NEAR(frame.time_s, 0.1 * i, 1e-9);
    EXPECT_EQ(frame.name, "left/00000" + std::to_string(i) + ".png");
    ASSERT_EQ(frame.left.type(), CV_8UC1);
    EXPECT_EQ(frame.left.size(), cv::Size(8, 6));
    EXPECT_EQ(frame.left.at<std::uint8_t>(5, 7), 10 * i);
    EXPECT_EQ(frame.right.at<std::uint8_t>(0, 0), 5 * i);
    ASSERT_TRUE(frame.odometry.has_value());
    EXPECT_NEAR(frame.odometry->x_mm, 10.0 * i, 1e-9);
    EXPECT_NEAR(frame.odometry->theta_rad, 0.01 * i, 1e-6);
    ASSERT_TRUE(frame.truth.has_value());
    EXPECT_NEAR(frame.truth->x_mm, 10.0 * i + 1, 1e-9);
    EXPECT_NEAR(frame.truth->y_mm, 1.5, 1e-9);
    // The grids' "no echo" is 0, sonar.csv's is -1.
    EXPECT_EQ(frame.sonar_mm, (std::vector<double>{1000.0 + i, 0.0}));
    ASSERT_EQ(frame.gt_disparity.type(), CV_32F);
    EXPECT_FLOAT_EQ(frame.gt_disparity.at<float>(3, 3), static_cast<float>(2.5 + i));
  }
  auto end = source->next();
  ASSERT_TRUE(end.has_value());
  EXPECT_FALSE(end->has_value());
}

TEST_F(DatasetSourceTest, LeavesTheTrueDisparityUnreadWhenNotAsked) {
  write_set();
  fs::remove_all(dir_ / "gt" / "disparity");  // not even looked for
  auto source = open(GtDisparity::kSkip);
  ASSERT_NE(source, nullptr);
  auto f = source->next();
  ASSERT_TRUE(f.has_value() && f->has_value()) << f.status().message();
  EXPECT_TRUE((*f)->gt_disparity.empty());
  EXPECT_EQ((*f)->left.size(), cv::Size(8, 6));
}

// A frame without a sonar.csv line has no ranges; the frames after it keep theirs.
TEST_F(DatasetSourceTest, AFrameWithoutSonarHasNoRanges) {
  write_set();
  std::ifstream in(dir_ / "sonar.csv");
  std::stringstream kept;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("1,", 0) != 0) kept << line << "\n";  // drops frame 1's line
  }
  in.close();
  std::ofstream(dir_ / "sonar.csv", std::ios::trunc) << kept.str();
  auto source = open(GtDisparity::kSkip);
  ASSERT_NE(source, nullptr);
  std::vector<std::size_t> ranges;
  for (int i = 0; i < 3; ++i) {
    auto f = source->next();
    ASSERT_TRUE(f.has_value() && f->has_value()) << f.status().message();
    ranges.push_back((*f)->sonar_mm.size());
  }
  EXPECT_EQ(ranges, (std::vector<std::size_t>{2, 0, 2}));
}

// A frame whose image is gone is an error naming the file; the run may go on with the next.
TEST_F(DatasetSourceTest, AnUnreadableFrameIsAnErrorAndTheNextOneFollows) {
  write_set();
  fs::remove(dir_ / "right" / "000001.png");
  auto source = open(GtDisparity::kSkip);
  ASSERT_NE(source, nullptr);
  auto first = source->next();
  ASSERT_TRUE(first.has_value() && first->has_value()) << first.status().message();
  auto bad = source->next();
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.status().message().find((dir_ / "right" / "000001.png").string()),
            std::string::npos)
      << bad.status().message();
  auto third = source->next();
  ASSERT_TRUE(third.has_value() && third->has_value()) << third.status().message();
  EXPECT_EQ((*third)->index, 2);
}

}  // namespace
}  // namespace stereomap::io
