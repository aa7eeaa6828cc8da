// `stereomap planes` end to end: runs the built binary on files written here and checks its
// output, exit code and error lines.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/wait.h>

#include "stereomap/core/cv_interop.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/images.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

class PlanesCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stereomap_cmd_planes_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Single-quoted for the shell. Built by appending: GCC 12 gives a false -Wrestrict warning
  // on `"'" + std::string`.
  static std::string quoted(const std::string& s) {
    std::string q;
    q += '\'';
    q += s;
    q += '\'';
    return q;
  }
  CliRun planes(const std::string& args) {
    const std::string out = (dir_ / "stdout").string(), err = (dir_ / "stderr").string();
    std::string cmd = quoted(STEREOMAP_CLI);
    cmd += " planes ";
    cmd += args;
    cmd += " > ";
    cmd += quoted(out);
    cmd += " 2> ";
    cmd += quoted(err);
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::string path(const std::string& name) const { return quoted((dir_ / name).string()); }

  fs::path dir_;
};

// 40×40 at D = 20: a near box (level 19) cut by a 2-row gap, a far box (12) and a 1-row streak.
Disparity scene() {
  Disparity img(40, 40, 0);
  for (int y = 4; y < 36; ++y) {
    if (y == 18 || y == 19) continue;
    for (int x = 4; x < 14; ++x) img(x, y) = 19;
  }
  for (int y = 8; y < 31; ++y) {
    for (int x = 20; x < 30; ++x) img(x, y) = 12;
  }
  for (int x = 15; x < 38; ++x) img(x, 37) = 18;
  return img;
}

void expect_near_box(const nlohmann::json& j) {
  ASSERT_EQ(j["planes"].size(), 1u) << j.dump(2);
  const auto& p = j["planes"][0];
  EXPECT_EQ(p["level"], 19);
  EXPECT_EQ(p["min_x"], 4);
  EXPECT_EQ(p["max_x"], 13);
  EXPECT_EQ(p["min_y"], 4);
  EXPECT_EQ(p["max_y"], 35);
  EXPECT_EQ(p["pixel_count"], 320);
  EXPECT_EQ(j["stages"]["hss"]["pixels_changed"], 23);
  EXPECT_EQ(j["stages"]["meld"]["pixels_melded"], 20);
  EXPECT_EQ(j["stages"]["meld"]["pixels_masked"], 230);
  EXPECT_EQ(j["stages"]["floor"]["ran"], false);
}

TEST_F(PlanesCli, SixteenBitPngGivesTheNearBoxAsJson) {
  ASSERT_TRUE(io::write_disparity_png(dir_ / "d.png", scene().view()).is_ok());
  const CliRun r = planes(path("d.png") + " --preset thesis-corridor --max-disparity 20 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const auto j = nlohmann::json::parse(r.out);
  expect_near_box(j);
  EXPECT_EQ(j["width"], 40);
  EXPECT_EQ(j["max_disparity"], 20);
  EXPECT_EQ(j["options"]["meld"]["mask_level"], 17);
  EXPECT_EQ(j["stages"]["labels"]["objects"], 1);
  EXPECT_TRUE(j["stages"]["hss"]["ms"].is_number());
}

// One preset vocabulary (issue 19): `planes` takes the names `run` takes; its old names still
// work, the same settings, with one line saying the new name.
TEST_F(PlanesCli, AnOldPresetNameGivesTheSameStagesWithALineNamingTheNewOne) {
  ASSERT_TRUE(io::write_disparity_png(dir_ / "d.png", scene().view()).is_ok());
  const CliRun now = planes(path("d.png") + " --preset thesis-corridor --max-disparity 20 --json");
  const CliRun old = planes(path("d.png") + " --preset corridor --max-disparity 20 --json");
  ASSERT_EQ(old.exit_code, 0) << old.err;
  EXPECT_EQ(old.err,
            "stereomap: --preset corridor is an old name (still accepted): use thesis-corridor, "
            "as every command does\n");
  auto a = nlohmann::json::parse(now.out);
  auto b = nlohmann::json::parse(old.out);
  EXPECT_EQ(b["preset"], "thesis-corridor");
  a.erase("stages");  // they hold the stages' times
  b.erase("stages");
  EXPECT_EQ(a, b);
}

TEST_F(PlanesCli, EightBitRawLevelsGiveTheSameAndSubPixelValuesRound) {
  Disparity img = scene();
  ASSERT_TRUE(cv::imwrite((dir_ / "d8.png").string(), as_mat(img.view())));
  const CliRun r = planes(path("d8.png") + " --preset thesis-corridor --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  expect_near_box(j);
  EXPECT_EQ(j["max_disparity"], 19);  // the largest level present

  // 16-bit sub-pixel values: 18.6 and 19.4 both round to level 19.
  cv::Mat sub(40, 40, CV_32F, cv::Scalar(0));
  for (int y = 4; y < 36; ++y) {
    for (int x = 4; x < 14; ++x) sub.at<float>(y, x) = (x % 2) ? 18.6f : 19.4f;
  }
  ASSERT_TRUE(io::write_disparity_png(dir_ / "sub.png", sub).is_ok());
  const CliRun s = planes(path("sub.png") + " --preset thesis-corridor --max-disparity 20 --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto k = nlohmann::json::parse(s.out);
  ASSERT_EQ(k["planes"].size(), 1u);
  EXPECT_EQ(k["planes"][0]["level"], 19);
  EXPECT_EQ(k["planes"][0]["pixel_count"], 320);
}

TEST_F(PlanesCli, OverridesReachTheStagesAndTheTableShowsThem) {
  ASSERT_TRUE(io::write_disparity_png(dir_ / "d.png", scene().view()).is_ok());
  // --meld 1 cannot close the 2-row gap: the box stays in two pieces.
  const CliRun j = planes(path("d.png") + " --preset thesis-corridor --meld 1 --json");
  ASSERT_EQ(j.exit_code, 0) << j.err;
  EXPECT_EQ(nlohmann::json::parse(j.out)["planes"].size(), 2u);
  // --mask 12 keeps the far box (230 px); --min-pixels 250 then drops it and keeps the near
  // box (320 px).
  const CliRun k = planes(path("d.png") + " --preset thesis-corridor --mask 12 --min-pixels 250 --json");
  ASSERT_EQ(k.exit_code, 0) << k.err;
  const auto kj = nlohmann::json::parse(k.out);
  ASSERT_EQ(kj["planes"].size(), 1u);
  EXPECT_EQ(kj["stages"]["planes"]["objects_dropped"], 1);  // the far box, 230 px
  const CliRun t = planes(path("d.png") + " --preset thesis-corridor --hull");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("planes: 1\n"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("13,35"), std::string::npos) << t.out;  // a hull corner
  EXPECT_NE(t.out.find("masked 230, melded 20 in 10 gaps"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("off (preset)"), std::string::npos) << t.out;
}

TEST_F(PlanesCli, DebugDirGetsEveryStagesPicture) {
  ASSERT_TRUE(io::write_disparity_png(dir_ / "d.png", scene().view()).is_ok());
  const CliRun r = planes(path("d.png") + " --preset thesis-corridor --hull --debug-dir " + path("dbg/a"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"0_input", "1_floor", "1_floor_removed", "2_hss", "2_hss_removed",
                           "3_meld", "3_meld_changed", "4_objects", "5_hulls"}) {
    const cv::Mat m = cv::imread((dir_ / "dbg/a" / (std::string(name) + ".png")).string(),
                                 cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(m.empty()) << name;
    EXPECT_EQ(m.cols, 40) << name;
  }
}

// A level camera 470 mm above a flat floor, 40×40 pixels: levels follow d = fx·B·(v − cy)/(fy·h)
// below the horizon; a box at 1.5 m fills columns 10..29 above the floor.
TEST_F(PlanesCli, CalibWithAMountTurnsFloorRemovalOn) {
  stereo::Calibration calib;
  calib.image_width = 40;
  calib.image_height = 40;
  calib.rectified = true;
  calib.rectified_intrinsics = {.fx = 100, .fy = 100, .cx = 19.5, .cy = 19.5};
  calib.baseline_mm = 90;
  calib.mount = Mount{.height_mm = 470};
  ASSERT_TRUE(io::write_calibration(dir_ / "calib.yaml", calib).is_ok());
  Disparity img(40, 40, 0);
  const int box_level = static_cast<int>(std::lround(100.0 * 90 / 1500));  // 6
  for (int v = 0; v < 40; ++v) {
    const double floor = 100.0 * 90 * (v - 19.5) / (100 * 470.0);
    for (int u = 0; u < 40; ++u) {
      if (floor > 0.5) img(u, v) = static_cast<std::uint8_t>(std::lround(floor));
      // The box's foot meets the floor at row cy + fy·h/1500 = 50.8, below the image.
      if (u >= 10 && u < 30 && v >= 5) img(u, v) = static_cast<std::uint8_t>(box_level);
    }
  }
  ASSERT_TRUE(io::write_disparity_png(dir_ / "floor.png", img.view()).is_ok());
  const std::string common = path("floor.png") + " --mask 1 --hss 0 --meld 0 --json";
  const CliRun on = planes(common + " --calib " + path("calib.yaml"));
  ASSERT_EQ(on.exit_code, 0) << on.err;
  const auto j = nlohmann::json::parse(on.out);
  EXPECT_EQ(j["stages"]["floor"]["ran"], true);
  // Floor rows 20..39 outside the box's columns: 20 rows × 20 columns that are non-zero.
  int floor_pixels = 0;
  for (int v = 20; v < 40; ++v) {
    for (int u = 0; u < 40; ++u) floor_pixels += (u < 10 || u >= 30) && img(u, v) != 0;
  }
  EXPECT_EQ(j["stages"]["floor"]["floor_pixels_removed"], floor_pixels);
  ASSERT_EQ(j["planes"].size(), 1u) << j.dump(2);
  EXPECT_EQ(j["planes"][0]["level"], box_level);
  EXPECT_EQ(j["planes"][0]["pixel_count"], 20 * 35);

  const CliRun off = planes(common + " --calib " + path("calib.yaml") + " --no-floor");
  ASSERT_EQ(off.exit_code, 0) << off.err;
  const auto k = nlohmann::json::parse(off.out);
  EXPECT_EQ(k["stages"]["floor"]["ran"], false);
  EXPECT_EQ(k["stages"]["floor"]["status"], "off (--no-floor)");
  EXPECT_GT(k["planes"].size(), 1u);  // the floor's rows come back as objects
}

TEST_F(PlanesCli, BadInputIsOneLineNamingFileOrOptionWithExitCode2) {
  ASSERT_TRUE(io::write_disparity_png(dir_ / "d.png", scene().view()).is_ok());
  std::ofstream(dir_ / "bad.png") << "not a png";
  stereo::Calibration calib;
  calib.image_width = 64;
  calib.image_height = 48;
  calib.rectified = true;
  calib.rectified_intrinsics = {.fx = 100, .fy = 100, .cx = 31.5, .cy = 23.5};
  calib.baseline_mm = 90;
  ASSERT_TRUE(io::write_calibration(dir_ / "nomount.yaml", calib).is_ok());
  calib.mount = Mount{.height_mm = 470};
  ASSERT_TRUE(io::write_calibration(dir_ / "other.yaml", calib).is_ok());
  const std::string d = (dir_ / "d.png").string();
  struct Case {
    std::string args;
    std::string message;
  };
  const Case cases[] = {
      {path("nope.png"), (dir_ / "nope.png").string() + ": no such file"},
      {path("bad.png"), (dir_ / "bad.png").string() + ": not an image format stereomap reads"},
      {path("d.png") + " --hss 300", "--hss 300: spikes.max_run = 300: must be in [0, 254]"},
      {path("d.png") + " --mask 0", "--mask 0: meld.mask_level = 0: must be in [1, 255]"},
      {path("d.png") + " --meld 255", "--meld 255: meld.proximity_px = 255: must be in [0, 254]"},
      {path("d.png") + " --variance -1", "--variance -1: meld.variance_levels = -1"},
      {path("d.png") + " --min-pixels -5", "--min-pixels -5: planes.min_pixels = -5: must be >= 0"},
      {path("d.png") + " --preset hallway", "--preset: hallway not in {default,thesis-corridor,thesis-lowlight,thesis-open-area}"},
      {path("d.png") + " --max-disparity 0", "--max-disparity 0: must be in [1, 255]"},
      {path("d.png") + " --max-disparity 18", d + ": level 19 at (x 4, y 4) exceeds --max-disparity 18"},
      {path("d.png") + " --max-disparity 10 --preset thesis-corridor", "--mask 17: above --max-disparity 10"},
      {path("d.png") + " --calib " + path("none.yaml"), "none.yaml"},
      {path("d.png") + " --calib " + path("nomount.yaml"), "nomount.yaml: has no mount"},
      {path("d.png") + " --calib " + path("other.yaml"), d + ": is 40x40, but "},
  };
  for (const Case& c : cases) {
    const CliRun r = planes(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_EQ(r.out, "") << c.args;
    EXPECT_EQ(r.err.rfind("stereomap planes: ", 0), 0u) << c.args << " → " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << " → " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
}  // namespace stereomap
