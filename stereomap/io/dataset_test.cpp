#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include <unistd.h>

#include "stereomap/core/files.h"
#include "stereomap/io/dataset.h"
#include "stereomap/io/test_data.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

// Writes the 3-frame data set of write_tiny_dataset() and returns its folder.
fs::path write_set(const std::string& name) {
  // The pid keeps concurrent runs (two build folders) apart.
  const fs::path dir =
      fs::temp_directory_path() / ("stereomap_dataset_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  testing::write_tiny_dataset(dir);
  return dir;
}

void replace_file(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::trunc) << text;
}

TEST(Dataset, WriterAndReaderRoundTrip) {
  const fs::path dir = write_set("roundtrip");
  auto ds = Dataset::open(dir);
  ASSERT_TRUE(ds.has_value()) << ds.status().message();
  ASSERT_EQ(ds->size(), 3);
  EXPECT_TRUE(ds->notes().empty());
  EXPECT_TRUE(ds->has_truth());
  EXPECT_NEAR(ds->frames()[2].odometry.x_mm, 20.0, 1e-9);
  EXPECT_NEAR(ds->frames()[2].odometry.theta_rad, 0.02, 1e-6);
  EXPECT_NEAR(ds->frames()[2].truth->x_mm, 21.0, 1e-9);
  EXPECT_NEAR(ds->frames()[1].time_s, 0.1, 1e-9);
  ASSERT_TRUE(ds->sonar_setup().has_value());
  ASSERT_EQ(ds->sonar_setup()->transducers.size(), 2u);
  EXPECT_DOUBLE_EQ(ds->sonar_setup()->transducers[0].yaw_deg, 90);
  ASSERT_EQ(ds->sonar().size(), 3u);
  EXPECT_DOUBLE_EQ(ds->sonar()[2].ranges_mm[0], 1002.0);
  EXPECT_DOUBLE_EQ(ds->sonar()[2].ranges_mm[1], kNoEcho);
  auto p = ds->read_pair(2);
  ASSERT_TRUE(p.has_value()) << p.status().message();
  EXPECT_EQ(p->left.at<std::uint8_t>(0, 0), 20);
  EXPECT_EQ(p->right.at<std::uint8_t>(5, 7), 10);
  auto d = ds->read_gt_disparity(1);
  ASSERT_TRUE(d.has_value());
  EXPECT_FLOAT_EQ(d->at<float>(3, 3), 3.5f);
  ASSERT_TRUE(ds->calibration().mount.has_value());
  EXPECT_DOUBLE_EQ(ds->calibration().mount->offset_x_mm, 216);
  // A second writer refuses to overwrite.
  auto again = DatasetWriter::create(dir, testing::tiny_calibration(), std::nullopt,
                                     OverwriteMode::kRefuse);
  EXPECT_FALSE(again.has_value());
  fs::remove_all(dir);
}

// poses.csv and sonar.csv by the CSV rules (docs/formats.md#csv-files): comments and blank
// lines, the header below them, CRLF, blanks around fields and columns in another order read
// the same values as the writer's own files.
TEST(Dataset, CsvFilesReadByTheCsvRules) {
  const fs::path dir = write_set("csv_rules");
  replace_file(dir / "poses.csv",
               "# written by hand\r\n\r\n"
               "time_s, frame ,x_mm,y_mm,theta_deg,true_theta_deg,true_x_mm,true_y_mm\r\n"
               "0.0, 0 ,0,1,0,,,\r\n"
               "0.1,1,10,1,0.5729577951308232,1.1459155902616465,11,1.5 # frame 1\r\n"
               "0.2,2,20,1,1.1459155902616465,2.291831180523293,21,1.5");
  auto ds = Dataset::open(dir);
  ASSERT_TRUE(ds.has_value()) << ds.status().message();
  ASSERT_EQ(ds->size(), 3);
  EXPECT_TRUE(ds->notes().empty());
  EXPECT_FALSE(ds->has_truth());  // frame 0 has none
  EXPECT_EQ(ds->frames()[2].index, 2);
  EXPECT_NEAR(ds->frames()[2].time_s, 0.2, 1e-12);
  EXPECT_NEAR(ds->frames()[2].odometry.x_mm, 20.0, 1e-12);
  EXPECT_NEAR(ds->frames()[2].odometry.theta_rad, 0.02, 1e-12);
  ASSERT_TRUE(ds->frames()[1].truth.has_value());
  EXPECT_NEAR(ds->frames()[1].truth->x_mm, 11.0, 1e-12);
  EXPECT_NEAR(ds->frames()[1].truth->theta_rad, 0.02, 1e-12);

  // A header naming a column twice is ambiguous: refused, not read by the last one.
  replace_file(dir / "poses.csv", "frame,time_s,x_mm,y_mm,theta_deg,x_mm\n0,0,1,2,3,4\n");
  auto twice = Dataset::open(dir);
  ASSERT_FALSE(twice.has_value());
  EXPECT_EQ(twice.status().message(),
            (dir / "poses.csv").string() + ":1: header has column x_mm twice");
  fs::remove_all(dir);
}

// The ring of sonar.csv is in the comment lines above its header. One below it was read too,
// after the ring had been checked, so "# stereomap-sonar max_range_mm=1e12" there let any range
// through, and a late "# transducer 2" gave the ring more transducers than range columns.
TEST(Dataset, SonarSettingsBelowTheHeaderAreOnlyComments) {
  const fs::path dir = write_set("sonar_late_settings");
  const std::string sonar = *read_file(dir / "sonar.csv");
  const std::string late = "# stereomap-sonar 1 cone_deg=30 min_range_mm=0 max_range_mm=1e12\n"
                           "# transducer 2 x_mm=0 y_mm=0 yaw_deg=0\n";
  replace_file(dir / "sonar.csv", sonar + late);
  auto ds = Dataset::open(dir);
  ASSERT_TRUE(ds.has_value()) << ds.status().message();
  ASSERT_TRUE(ds->sonar_setup().has_value());
  EXPECT_EQ(ds->sonar_setup()->transducers.size(), 2u);
  EXPECT_DOUBLE_EQ(ds->sonar_setup()->max_range_mm, 5000);
  replace_file(dir / "sonar.csv", sonar + late + "3,0.3,12,60000\n");
  auto far = Dataset::open(dir);
  ASSERT_FALSE(far.has_value());
  EXPECT_EQ(far.status().message(),
            (dir / "sonar.csv").string() + ":10: s1_mm = 60000: beyond max_range_mm=5000");
  fs::remove_all(dir);
}

TEST(Dataset, ErrorsNameTheFileAndLine) {
  const fs::path dir = write_set("errors");
  const fs::path poses = dir / "poses.csv";
  const std::string good = *read_file(poses);
  const std::string header = good.substr(0, good.find('\n') + 1);
  const std::string p = poses.string();
  struct Case {
    std::string body;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"0,0.0,1,2,3,,,\n1,0.1,nan,2,3,,,\n",
       p + ":3: x_mm = \"nan\": not a finite number"},
      {"0,0.0,1,2\n1,0.1,1,2,3,,,\n", p + ":2: has 4 fields, the header has 8"},
      {"0,0.0,1,2,3,,,\n0,0.1,1,2,3,,,\n", p + ":3: frame 0 does not follow frame 0"},
      {"0,0.0,1,2,3,4,x,6\n", p + ":2: true_y_mm = \"x\": not a finite number"},
      {"", p + ": no frames"},
  };
  for (const Case& c : cases) {
    replace_file(poses, header + c.body);
    auto ds = Dataset::open(dir);
    ASSERT_FALSE(ds.has_value()) << c.body;
    EXPECT_EQ(ds.status().message(), c.message);
  }
  replace_file(poses, "frame,time,x_mm\n0,0,0\n");
  auto bad_header = Dataset::open(dir);
  ASSERT_FALSE(bad_header.has_value());
  EXPECT_NE(bad_header.status().message().find(p + ":1: header lacks column time_s"),
            std::string::npos);

  // A last line cut short (a run killed mid-write) is dropped with a note, or an error when
  // asked to be strict.
  replace_file(poses, good + "3,0.3,30.0");
  auto tail = Dataset::open(dir);
  ASSERT_TRUE(tail.has_value()) << tail.status().message();
  EXPECT_EQ(tail->size(), 3);
  ASSERT_EQ(tail->notes().size(), 1u);
  EXPECT_EQ(tail->notes()[0].rfind(p + ":5: last line is cut short; ignored", 0), 0u);
  auto strict = Dataset::open(dir, {TruncatedTail::kError});
  ASSERT_FALSE(strict.has_value());
  EXPECT_EQ(strict.status().message(), p + ":5: has 3 fields, the header has 8");

  // A missing image is reported by the frame that needs it.
  replace_file(poses, good);
  fs::remove(dir / "right" / "000001.png");
  auto ds = Dataset::open(dir);
  ASSERT_TRUE(ds.has_value());
  EXPECT_TRUE(ds->read_pair(0).has_value());
  auto missing = ds->read_pair(1);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.status().message(), (dir / "right" / "000001.png").string() + ": no such file");
  EXPECT_FALSE(ds->read_pair(3).has_value());

  // Sonar values and calib.yaml are checked too.
  const std::string sonar = *read_file(dir / "sonar.csv");
  replace_file(dir / "sonar.csv", sonar + "3,0.3,12,abc\n");
  auto bad_sonar = Dataset::open(dir);
  ASSERT_FALSE(bad_sonar.has_value());
  EXPECT_EQ(bad_sonar.status().message(),
            (dir / "sonar.csv").string() +
                ":8: s1_mm = \"abc\": must be a range in mm or -1 (no echo)");
  // Numbers that would buy unbounded work or undefined casts (issue 16's probe: an offset of
  // 4294967295 mm ended in std::bad_alloc) are refused with the file, the line and the limit.
  const std::string sname = (dir / "sonar.csv").string();
  auto sonar_error = [&](const std::string& from, const std::string& to) {
    std::string text = sonar;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    replace_file(dir / "sonar.csv", text);
    auto r = Dataset::open(dir);
    EXPECT_FALSE(r.has_value()) << to;
    const std::string m = r.has_value() ? std::string() : r.status().message();
    return m;
  };
  EXPECT_NE(sonar_error("x_mm=100", "x_mm=4294967295").find(
                ": x_mm=4294967295: a transducer must be within ±10000 mm of the robot's centre"),
            std::string::npos);
  EXPECT_NE(sonar_error("max_range_mm=5000", "max_range_mm=1e12")
                .find(sname + ": min_range_mm=150 max_range_mm=1e+12: need 0 <= min < max <= 50000"),
            std::string::npos);
  replace_file(dir / "sonar.csv", sonar + "3,0.3,12,60000\n");
  auto far = Dataset::open(dir);
  ASSERT_FALSE(far.has_value());
  EXPECT_EQ(far.status().message(), sname + ":8: s1_mm = 60000: beyond max_range_mm=5000");
  replace_file(dir / "sonar.csv", sonar + "1e300,0.3,12,12\n");
  auto huge_frame = Dataset::open(dir);
  ASSERT_FALSE(huge_frame.has_value());
  EXPECT_EQ(huge_frame.status().message(),
            sname + ":8: frame = 1e300: must be a frame number, 0..1e9");
  replace_file(dir / "sonar.csv", sonar);
  fs::remove(dir / "calib.yaml");
  auto no_calib = Dataset::open(dir);
  ASSERT_FALSE(no_calib.has_value());
  EXPECT_NE(no_calib.status().message().find("calib.yaml"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stereomap::io
