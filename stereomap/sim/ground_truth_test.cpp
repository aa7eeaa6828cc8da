#include <gtest/gtest.h>

#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/ground_truth.h"
#include "stereomap/sim/renderer.h"
#include "stereomap/sim/test_scenes.h"
#include "stereomap/sim/trajectory.h"

namespace stereomap::sim {
namespace {

// A 1 m × 0.6 m room (walls on cell boundaries and off them) with one doorway.
Scene tiny_room() {
  Scene s;
  Material m;
  m.name = "paint";
  s.materials = {m};
  Wall w;
  w.points = {{0, 0}, {1000, 0}, {1000, 650}, {0, 650}, {0, 0}};
  w.height_mm = 2000;
  w.material = "paint";
  w.doorways = {{1000 + 650 + 280, 1000 + 650 + 520, 0}};  // x from 720 down to 480 on y = 650
  s.walls = {w};
  s.floor.material = "paint";
  s.ceiling = {true, 2000, "paint"};
  s.path.waypoints_mm = {{250, 250}, {260, 250}};
  s.path.robot_radius_mm = 0;
  return s;
}

TEST(GroundTruth, WallsAndDoorwaysRasteriseAsDrawn) {
  const Scene s = tiny_room();
  auto world = World::build(s);
  ASSERT_TRUE(world.has_value()) << world.status().message();
  const GroundTruth g = GroundTruth::create(**world, s);
  // The map starts 1 m (10 cells) left of and below the room.
  ASSERT_EQ(g.origin_i(), -10);
  ASSERT_EQ(g.origin_j(), -10);
  // y = 0 lies on a cell boundary, so the cell rows on both sides of it are walls; y = 650
  // does not, so one row is, except where the doorway (x 480..720) leaves cells 5 and 6 open.
  auto cell = [&](int i, int j) { return g.full_cells()(i - g.origin_i(), j - g.origin_j()); };
  for (int i = 0; i <= 9; ++i) {
    EXPECT_EQ(cell(i, 0), 2) << i;   // the wall y = 0 marks the row above the boundary
    EXPECT_EQ(cell(i, -1), 2) << i;  // and the row below it
  }
  for (int i = 0; i <= 9; ++i) {
    const bool door = i == 5 || i == 6;
    EXPECT_EQ(cell(i, 6), door ? 1 : 2) << i;  // y = 650: one row, open where the doorway is
  }
  for (int j = 1; j <= 5; ++j)
    for (int i = 1; i <= 8; ++i) EXPECT_EQ(cell(i, j), 1) << i << "," << j;
  // Free space stops at the walls' extent: through the doorway to nowhere is unknown.
  EXPECT_EQ(cell(5, 8), 0);
  EXPECT_EQ(cell(-3, 3), 0);
}

TEST(GroundTruth, VisibleIsASubsetOfTheFullMap) {
  auto scene = testing::corridor_looking_ahead();
  ASSERT_TRUE(scene.has_value());
  scene->camera.width = 160;
  scene->camera.height = 120;
  auto world = World::build(*scene);
  ASSERT_TRUE(world.has_value());
  auto r = Renderer::create(*world, scene->camera);
  ASSERT_TRUE(r.has_value());
  GroundTruth g = GroundTruth::create(**world, *scene);
  const auto traj = sample_trajectory(scene->path, scene->odometry, 1);
  StereoRender f;
  for (std::size_t i = 0; i < traj.size(); i += 60) {
    r->render(traj[i].truth, 1, static_cast<std::int64_t>(i), f);
    g.add_view(f);
  }
  const VisibilityStats st = g.stats();
  EXPECT_EQ(st.seen_outside_map, 0);
  EXPECT_GT(st.cells_seen_occupied, 50);
  EXPECT_GT(st.cells_seen_free, 50);
  long full_occupied = 0;
  for (int j = 0; j < g.height(); ++j)
    for (int i = 0; i < g.width(); ++i) {
      const std::uint8_t v = g.visible_cells()(i, j), m = g.full_cells()(i, j);
      full_occupied += m == 2;
      if (v == 2) {
        ASSERT_EQ(m, 2) << i << "," << j;
      }
      if (v == 1) {
        ASSERT_EQ(m, 1) << i << "," << j;
      }
    }
  EXPECT_LT(st.cells_seen_occupied, full_occupied);  // the camera faces forward: not every wall
  // The ROS maps carry the same cells and the contract's origin.
  const io::RosMap full = g.full_map();
  EXPECT_DOUBLE_EQ(full.origin_x_m, g.origin_i() * 0.1);
  EXPECT_EQ(full.cells(5, 5), g.full_cells()(5, 5) == 2 ? io::kPgmOccupied
                                                        : (g.full_cells()(5, 5) == 1 ? io::kPgmFree
                                                                                      : io::kPgmUnknown));
}

}  // namespace
}  // namespace stereomap::sim
