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
  // Runs of separators are one, as before the one CSV reader; CRLF and a signed number too.
  auto loose = read_distance_samples(write("1,,1000,\r\n 2 ; +900\r\n"), 1.0);
  ASSERT_TRUE(loose.has_value()) << loose.status().message();
  ASSERT_EQ(loose->size(), 2u);
  EXPECT_DOUBLE_EQ((*loose)[0].distance_mm, 1000.0);
  EXPECT_DOUBLE_EQ((*loose)[1].disparity_px, 2.0);
  EXPECT_DOUBLE_EQ((*loose)[1].distance_mm, 900.0);
}

TEST_F(DistanceSamples, ErrorsNameTheFileAndLine) {
  const auto p = write("d,z\n1,1000\n2,900,5\n");
  auto s = read_distance_samples(p, 1.0);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.status().message(),
            p.string() + ":3: has 3 fields, expected 2 (disparity_px, distance)");
  const auto word = write("d,z\n1,1000\n2,9oo\n");
  EXPECT_EQ(read_distance_samples(word, 1.0).status().message(),
            word.string() + ":3: distance = \"9oo\": not a finite number");
  // A first line that starts with a number is a sample, so a typo in it is not taken for a
  // header and dropped.
  const auto typo = write("1,1o00\n2,900\n");
  EXPECT_EQ(read_distance_samples(typo, 1.0).status().message(),
            typo.string() + ":1: distance = \"1o00\": not a finite number");
  const auto empty = write("# nothing\ndisparity,distance\n");
  EXPECT_EQ(read_distance_samples(empty, 1.0).status().message(), empty.string() + ": no samples");
}

}  // namespace
}  // namespace stereomap::io
