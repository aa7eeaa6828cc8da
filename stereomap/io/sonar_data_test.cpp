#include "stereomap/io/sonar_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class SonarData : public testing::TempDirTest {
 protected:
  SonarData() : TempDirTest("stereomap_sd_") {}
};

std::vector<SdFrame> sample_frames() {
  std::vector<SdFrame> frames;
  for (long i = 0; i < 4; ++i) {
    SdFrame f;
    f.frame = i;
    f.robot = {100.0 * static_cast<double>(i), -25.5, deg_to_rad(-90.0 + 10.0 * static_cast<double>(i))};
    for (int k = 0; k < 16; ++k) f.ranges_mm.push_back(k == 3 ? 0.0 : 150.0 + 300.0 * k + static_cast<double>(i));
    frames.push_back(f);
  }
  return frames;
}

TEST_F(SonarData, HeaderAndLinesAreAsDocumented) {
  auto w = SonarDataWriter::create(dir_ / "sonar.sd", mapping::p2at8_sonar_ring());
  ASSERT_TRUE(w.has_value()) << w.status().message();
  SdFrame f;
  f.frame = 7;
  f.robot = {1234.56, -7.04, deg_to_rad(-90)};
  f.ranges_mm = std::vector<double>(16, 0.0);
  f.ranges_mm[0] = 2000.4;
  f.ranges_mm[15] = std::nan("");  // written as 0: no echo
  ASSERT_TRUE(w->write(f).is_ok());
  const std::string text = slurp(dir_ / "sonar.sd");
  EXPECT_EQ(text.substr(0, text.find('\n') + 1),
            "# stereomap-sd 1 sonars=16 units: frame index, robot x y in mm, theta in degrees "
            "0-360, ranges in mm, 0 = no echo\n");
  EXPECT_NE(text.find("# sensors x_mm y_mm yaw_deg: 147.0 136.0 90.00;193.0 119.0 50.00;"),
            std::string::npos);
  EXPECT_NE(text.find("\n7 1234.6 -7.0 270.00 2000 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"),
            std::string::npos);
}

TEST_F(SonarData, RoundTripKeepsPosesRangesAndSensors) {
  auto w = SonarDataWriter::create(dir_ / "sonar.sd", mapping::p2at8_sonar_ring());
  ASSERT_TRUE(w.has_value());
  for (const SdFrame& f : sample_frames()) ASSERT_TRUE(w->write(f).is_ok());
  ASSERT_TRUE(w->close().is_ok());
  auto r = read_sonar_data(dir_ / "sonar.sd");
  ASSERT_TRUE(r.has_value()) << r.status().message();
  EXPECT_FALSE(r->truncated);
  const auto ring = mapping::p2at8_sonar_ring();
  ASSERT_EQ(r->sensors.size(), ring.size());
  for (std::size_t i = 0; i < ring.size(); ++i) {
    EXPECT_NEAR(r->sensors[i].x_mm, ring[i].x_mm, 0.05);
    EXPECT_NEAR(r->sensors[i].yaw_rad, ring[i].yaw_rad, 1e-4);
  }
  const auto frames = sample_frames();
  ASSERT_EQ(r->frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(r->frames[i].frame, frames[i].frame);
    EXPECT_NEAR(r->frames[i].robot.x_mm, frames[i].robot.x_mm, 0.05);
    EXPECT_NEAR(r->frames[i].robot.y_mm, frames[i].robot.y_mm, 0.05);
    EXPECT_NEAR(wrap_angle(r->frames[i].robot.theta_rad - frames[i].robot.theta_rad), 0, 1e-4);
    EXPECT_EQ(r->frames[i].ranges_mm, frames[i].ranges_mm);  // whole mm survive exactly
  }
}

TEST_F(SonarData, TruncatedLastLineIsDroppedAndReported) {
  {
    auto w = SonarDataWriter::create(dir_ / "full.sd", mapping::p2at8_sonar_ring());
    for (const SdFrame& f : sample_frames()) ASSERT_TRUE(w->write(f).is_ok());
  }
  const std::string full = slurp(dir_ / "full.sd");
  const std::size_t last_line = full.rfind('\n', full.size() - 2) + 1;
  for (std::size_t cut = last_line + 1; cut < full.size(); ++cut) {
    std::ofstream(dir_ / "cut.sd", std::ios::binary) << full.substr(0, cut);
    auto r = read_sonar_data(dir_ / "cut.sd");
    ASSERT_TRUE(r.has_value()) << cut << ": " << r.status().message();
    EXPECT_TRUE(r->truncated);
    EXPECT_EQ(r->frames.size(), 3u);
    EXPECT_NE(r->truncation.find("cut.sd:6: last line is incomplete"), std::string::npos)
        << r->truncation;
  }
  std::ofstream(dir_ / "cut.sd", std::ios::binary) << full.substr(0, last_line);
  auto whole = read_sonar_data(dir_ / "cut.sd");
  ASSERT_TRUE(whole.has_value());
  EXPECT_FALSE(whole->truncated);
  EXPECT_EQ(whole->frames.size(), 3u);
}

TEST_F(SonarData, BadFilesAreErrorsNamingFileAndLine) {
  const std::string header =
      "# stereomap-sd 1 sonars=2 units: whatever\n# sensors x_mm y_mm yaw_deg: 0 0 0;0 0 180\n";
  struct Case { std::string text; std::string expect; };
  const Case cases[] = {
      {"hello\n", "bad.sd:1: not a stereomap .sd file"},
      {"# stereomap-sd 2 sonars=2\n", "bad.sd:1: unsupported .sd version"},
      {"# stereomap-sd 1\n", "bad.sd:1: header needs sonars=N"},
      {"# stereomap-sd 1 sonars=2\n1 0 0 0 5 5\n", "bad.sd:2: frame before the '# sensors'"},
      {header + "1 0 0 0 5\n", "bad.sd:3: expected frame, x_mm, y_mm, theta_deg and 2 ranges"},
      {header + "1 0 0 0 5 -3\n", "bad.sd:3: range 1 must be a number >= 0"},
      {header + "1 0 nan 0 5 3\n", "bad.sd:3: frame index and pose must be numbers"},
      {"# stereomap-sd 1 sonars=2\n# sensors x_mm y_mm yaw_deg: 0 0 0\n", "bad.sd:2: lists 1"},
  };
  for (const Case& c : cases) {
    std::ofstream(dir_ / "bad.sd", std::ios::binary) << c.text;
    auto r = read_sonar_data(dir_ / "bad.sd");
    ASSERT_FALSE(r.has_value()) << c.text;
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos) << r.status().message();
  }
  auto w = SonarDataWriter::create(dir_ / "w.sd", mapping::p2at8_sonar_ring());
  SdFrame short_frame;
  short_frame.ranges_mm = {1, 2};
  EXPECT_NE(w->write(short_frame).message().find("has 2 ranges"), std::string::npos);
}

}  // namespace
}  // namespace stereomap::io
