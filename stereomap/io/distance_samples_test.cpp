#include "stereomap/io/distance_samples.h"

#include <gtest/gtest.h>

#include <fstream>

#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

class DistanceSamples : public testing::TempDirTest {
 protected:
  DistanceSamples() : TempDirTest("stereomap_distance_samples_") {}
  std::filesystem::path write(const std::string& text) {
    const auto p = dir_ / "samples.csv";
    std::ofstream(p) << text;
    return p;
  }
};

TEST_F(DistanceSamples, HeaderCommentsSeparatorsAndUnit) {
  auto s = read_distance_samples(write("disparity,distance_ft\n# Table 3.3\n1,10.6\n\n2;10.2\n"
                                       "3\t9.5 # trailing\n"),
                                 304.8);
  ASSERT_TRUE(s.has_value()) << s.status().message();
  ASSERT_EQ(s->size(), 3u);
  EXPECT_DOUBLE_EQ((*s)[0].disparity_px, 1.0);
  EXPECT_DOUBLE_EQ((*s)[0].distance_mm, 10.6 * 304.8);
  EXPECT_DOUBLE_EQ((*s)[2].disparity_px, 3.0);
  EXPECT_DOUBLE_EQ((*s)[2].distance_mm, 9.5 * 304.8);
}

TEST_F(DistanceSamples, ErrorsNameTheFileAndLine) {
  const auto p = write("d,z\n1,1000\n2,900,5\n");
  auto s = read_distance_samples(p, 1.0);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.status().message(),
            p.string() + ":3: expected 'disparity_px, distance' (two numbers)");
  const auto empty = write("# nothing\ndisparity,distance\n");
  EXPECT_EQ(read_distance_samples(empty, 1.0).status().message(), empty.string() + ": no samples");
}

}  // namespace
}  // namespace stereomap::io
