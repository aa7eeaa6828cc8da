#include "stereomap/io/map_merge.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "stereomap/io/plane_data.h"
#include "stereomap/io/test_dir.h"
#include "stereomap/mapping/projection.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class MapMerge : public testing::TempDirTest {
 protected:
  MapMerge() : TempDirTest("stereomap_merge_") {}

  // One corridor run as `stereomap run` would leave it: the robot drives 3 m along x between
  // walls at y = ±750 mm; the camera, mounted at `yaw_deg`, sees the wall it faces over the whole
  // image (level 30 = 750 mm), or nothing when it looks down the corridor.
  fs::path corridor_run(const std::string& name, double yaw_deg) {
    const fs::path out = dir_ / name;
    fs::create_directories(out);
    StereoRig rig;
    rig.intrinsics = {250.0, 250.0, 159.5, 119.5, 320, 240};
    rig.baseline_mm = 90.0;
    const auto dist = *mapping::DistanceModel::create(mapping::pinhole_distance(rig));
    Mount mount;
    mount.yaw_rad = deg_to_rad(yaw_deg);
    auto proj = *mapping::Projector::create({}, rig, mount);
    const mapping::GridGeometry g{100};
    auto raster = *mapping::FrameRasterizer::create(g);
    auto occ = *mapping::OccupancyGrid::create(g);
    auto det = *mapping::DetectionGrid::create(g);
    auto cd = PlaneDataWriter::create(out / "map.cd", 100).value();
    Plane wall;
    wall.level = 30;
    wall.disparity_px = 30;
    wall.min_x = 0;
    wall.max_x = 319;
    wall.min_y = 60;
    wall.max_y = 179;
    std::vector<Plane> planes;
    if (yaw_deg != 0) planes.push_back(wall);
    mapping::ProjectedFrame pf;
    mapping::FrameCells cells;
    for (int i = 0; i <= 30; ++i) {
      const Pose2D robot{100.0 * i, 0, 0};
      EXPECT_TRUE(proj.project(planes, dist, robot, pf).is_ok());
      raster.rasterize(pf, cells);
      occ.update(cells);
      det.update(cells);
      EXPECT_TRUE(cd.write(make_cd_frame(robot, pf.segments, cells, &occ, g)).is_ok());
    }
    EXPECT_TRUE(write_ros_map(out / "map", occupancy_to_ros_map(occ, occ.bounds())).is_ok());
    EXPECT_TRUE(write_ros_map(out / "detections", detections_to_ros_map(det, det.bounds())).is_ok());
    return out;
  }

};

TEST_F(MapMerge, ThreeCorridorRunsUnionIntoBothWallsAndAFreeMiddle) {
  const std::vector<fs::path> runs{corridor_run("cam270", 270), corridor_run("cam0", 0),
                                   corridor_run("cam90", 90)};
  auto merged = merge_maps(runs);
  ASSERT_TRUE(merged.has_value()) << merged.status().message();
  ASSERT_TRUE(merged->detections.has_value());
  EXPECT_EQ(merged->robot_paths.size(), 3u);
  EXPECT_EQ(merged->robot_paths[0].size(), 31u);
  // Right wall (y = -750, cell row -8) from the 270 run, left wall (row 7) from the 90 run.
  for (int x = 5; x <= 25; ++x) {
    EXPECT_GT(*merged->occupancy->probability({x, -8}), 0.65) << x;
    EXPECT_GT(*merged->occupancy->probability({x, 7}), 0.65) << x;
    EXPECT_GE(merged->detections->hits({x, -8}), 1u);
    EXPECT_GE(merged->detections->hits({x, 7}), 1u);
    EXPECT_LT(*merged->occupancy->probability({x, 0}), 0.196) << x;  // the corridor's middle
  }
  EXPECT_EQ(merged->detections->hits({10, 0}), 0u);
  ASSERT_TRUE(write_merged_maps(dir_ / "merged", *merged).is_ok());
  for (const char* f : {"map.pgm", "map.yaml", "detections.pgm", "detections.yaml", "map.png"}) {
    EXPECT_TRUE(fs::exists(dir_ / "merged" / f)) << f;
  }
  EXPECT_FALSE(fs::exists(dir_ / "merged" / "sonar.yaml"));
  // The written map reads back with both walls.
  auto back = read_ros_map(dir_ / "merged" / "map.yaml");
  ASSERT_TRUE(back.has_value());
  auto box = ros_map_cells(*back, 100, "map.yaml");
  ASSERT_TRUE(box.has_value());
  EXPECT_EQ(*box, merged->box);
  EXPECT_EQ(back->cells(10 - box->min_x, 7 - box->min_y), kPgmOccupied);
  EXPECT_EQ(back->cells(10 - box->min_x, -8 - box->min_y), kPgmOccupied);
  EXPECT_EQ(back->cells(10 - box->min_x, 0 - box->min_y), kPgmFree);
}

TEST_F(MapMerge, BadInputsAreNamedAndNothingIsWritten) {
  const fs::path run = corridor_run("run", 270);
  fs::create_directories(dir_ / "empty");
  EXPECT_NE(merge_maps(std::vector<fs::path>{dir_ / "empty"}).status().message().find(
                "empty: folder has no map.yaml"),
            std::string::npos);
  EXPECT_NE(merge_maps(std::vector<fs::path>{run, dir_ / "absent"}).status().message().find(
                "absent: no such file or folder"),
            std::string::npos);
  EXPECT_NE(merge_maps(std::vector<fs::path>{run / "map.pgm"}).status().message().find(
                "expected a run output folder or a map .yaml file"),
            std::string::npos);
  // A map of another resolution.
  RosMap fine;
  fine.cells = Image<std::uint8_t>(2, 2, kPgmFree);
  fine.resolution_m = 0.05;
  ASSERT_TRUE(write_ros_map(dir_ / "fine", fine).is_ok());
  const auto r = merge_maps(std::vector<fs::path>{run, dir_ / "fine.yaml"});
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.status().message().find("fine.yaml: resolution 0.05 m differs"), std::string::npos);
  // A map whose origin is a million metres away: the union would be 1e7 rows (issue 16's probe:
  // 1 GB and three 200 MB PGMs); refused by the map span limit, naming the file.
  RosMap far;
  far.cells = Image<std::uint8_t>(2, 2, kPgmFree);
  far.resolution_m = 0.1;
  far.origin_x_m = -1e6;
  far.origin_y_m = -0.1;
  ASSERT_TRUE(write_ros_map(dir_ / "far", far).is_ok());
  const auto f = merge_maps(std::vector<fs::path>{run, dir_ / "far.yaml"});
  ASSERT_FALSE(f.has_value());
  EXPECT_NE(f.status().message().find("merge: " + (dir_ / "far.yaml").string() +
                                      ": the map would span 10000035 x 9 cells"),
            std::string::npos)
      << f.status().message();
  // Output onto a file.
  auto ok = merge_maps(std::vector<fs::path>{run / "map.yaml"});
  ASSERT_TRUE(ok.has_value());
  std::ofstream(dir_ / "afile") << "x";
  EXPECT_NE(write_merged_maps(dir_ / "afile", *ok).message().find("is not a folder"),
            std::string::npos);
}

}  // namespace
}  // namespace stereomap::io
