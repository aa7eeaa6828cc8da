#include <gtest/gtest.h>

#include <filesystem>

#include <unistd.h>

#include "stereomap/core/files.h"
#include "stereomap/io/dataset.h"
#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/simulate.h"

namespace stereomap::sim {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  // The pid keeps concurrent runs (two build folders) apart.
  const fs::path d =
      fs::temp_directory_path() / ("stereomap_sim_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

Scene small_corridor() {
  auto s = builtin_scene("corridor");
  EXPECT_TRUE(s.has_value());
  s->camera.width = 64;
  s->camera.height = 48;
  return *s;
}

// Every file of a folder, by relative path, with its bytes.
std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    out[fs::relative(e.path(), dir).string()] = *read_file(e.path());
  }
  return out;
}

TEST(Simulate, SameSeedGivesTheSameBytes) {
  const Scene s = small_corridor();
  SimulateOptions opt;
  opt.max_frames = 4;
  opt.seed = 11;
  const fs::path a = temp_dir("a"), b = temp_dir("b"), c = temp_dir("c");
  ASSERT_TRUE(simulate_dataset(s, opt, a).has_value());
  ASSERT_TRUE(simulate_dataset(s, opt, b).has_value());
  opt.seed = 12;
  ASSERT_TRUE(simulate_dataset(s, opt, c).has_value());
  const auto fa = files_of(a), fb = files_of(b), fc = files_of(c);
  EXPECT_EQ(fa.size(), 4u * 4u + 9u);  // 4 frames × (left, right, disparity, depth) + 9 others
  EXPECT_TRUE(fa == fb);
  EXPECT_NE(fa.at("left/000000.png"), fc.at("left/000000.png"));
  EXPECT_EQ(fa.at("gt/disparity/000000.png"), fc.at("gt/disparity/000000.png"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Simulate, WritesADataSetTheReaderOpens) {
  const Scene s = small_corridor();
  SimulateOptions opt;
  opt.max_frames = 3;
  const fs::path dir = temp_dir("read");
  auto stats = simulate_dataset(s, opt, dir);
  ASSERT_TRUE(stats.has_value()) << stats.status().message();
  EXPECT_EQ(stats->frames, 3);
  auto ds = io::Dataset::open(dir);
  ASSERT_TRUE(ds.has_value()) << ds.status().message();
  EXPECT_EQ(ds->size(), 3);
  EXPECT_TRUE(ds->has_truth());
  EXPECT_TRUE(ds->calibration().rectified);
  ASSERT_TRUE(ds->calibration().mount.has_value());
  EXPECT_NEAR(ds->calibration().mount->yaw_rad, deg_to_rad(90), 1e-9);
  EXPECT_DOUBLE_EQ(ds->calibration().rig().intrinsics.fx, 50.0);  // 6 mm / (7.68 mm / 64)
  EXPECT_NEAR(ds->frames()[2].truth->y_mm, 60.0, 1e-3);
  ASSERT_TRUE(ds->sonar_setup().has_value());
  EXPECT_EQ(ds->sonar_setup()->transducers.size(), 16u);
  ASSERT_EQ(ds->sonar().size(), 3u);
  auto pair = ds->read_pair(1);
  ASSERT_TRUE(pair.has_value()) << pair.status().message();
  EXPECT_EQ(pair->left.cols, 64);
  auto disp = ds->read_gt_disparity(0);
  ASSERT_TRUE(disp.has_value());
  // Facing the left wall 762 mm away: f·B/Z = 50·90/762 px (stored to 1/256 px).
  EXPECT_NEAR(disp->at<float>(10, 32), 50.0 * 90 / 762, 1.0 / 256);
  EXPECT_TRUE(ds->gt_map_yaml().has_value());
  EXPECT_TRUE(ds->gt_visible_yaml().has_value());
  // A second run into the same folder is refused unless overwriting is asked for.
  auto again = simulate_dataset(s, opt, dir);
  ASSERT_FALSE(again.has_value());
  EXPECT_NE(again.status().message().find("already holds a data set"), std::string::npos);
  opt.overwrite = io::OverwriteMode::kOverwrite;
  EXPECT_TRUE(simulate_dataset(s, opt, dir).has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stereomap::sim
