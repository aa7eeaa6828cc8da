#include "stereomap/mapping/projection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "stereomap/core/thesis_rig.h"
#include "stereomap/mapping/frame_cells.h"
#include "stereomap/mapping/rasterize.h"
#include "stereomap/mapping/test_cells.h"

namespace stereomap::mapping {
namespace {

// f·B = 20000 px·mm puts level 10 at exactly 2000 mm.
DistanceModel model_2000_at_10() {
  DistanceModelOptions o;
  o.focal_baseline_px_mm = 20000;
  return *DistanceModel::create(o);
}

// Columns 110..209 (pixel edges 109.5 and 209.5, 50 px either side of cx): 800 mm wide at 2 m;
// rows centred on cy.
Plane wall_ahead() {
  Plane p;
  p.level = 10;
  p.disparity_px = 10;
  p.min_x = 110;
  p.max_x = 209;
  p.min_y = 100;
  p.max_y = 139;
  p.pixel_count = 100 * 40;
  return p;
}

Projector make(const Mount& mount, ProjectionOptions o = {}) {
  auto p = Projector::create(o, kThesisRig, mount);
  EXPECT_TRUE(p.has_value()) << p.status().message();
  return *p;
}

Mount mount_yaw(double deg, double ox = 0, double oy = 0) {
  Mount m;
  m.yaw_rad = deg_to_rad(deg);
  m.offset_x_mm = ox;
  m.offset_y_mm = oy;
  return m;
}

// Draws the segment's cells ('#') and the robot's cell ('R') over `box`, top row = largest y.
std::vector<std::string> draw(const WorldSegment& s, Point2 robot, const CellBox& box,
                              double res) {
  const GridGeometry g{res};
  testing::CellPicture picture(box);
  trace_line(g.cell_of(s.a_mm), g.cell_of(s.b_mm), LineEnd::kInclude,
             [&](CellIndex c) { picture.put(c, '#'); });
  picture.put(g.cell_of(robot), 'R');
  return picture.rows;
}

TEST(Projection, WallAheadLandsInTheDrawnCellsForMountYaw0_90_270) {
  const DistanceModel dist = model_2000_at_10();
  const std::vector<Plane> planes{wall_ahead()};
  const Pose2D robot{100, 100, 0};  // centre of cell (0, 0) at 200 mm cells
  ProjectedFrame f;

  Projector ahead = make(mount_yaw(0));
  ASSERT_TRUE(ahead.project(planes, dist, robot, f).is_ok());
  ASSERT_EQ(f.segments.size(), 1u);
  EXPECT_EQ(draw(f.segments[0], {100, 100}, {0, -2, 10, 2}, 200),
            (std::vector<std::string>{
                "..........#",
                "..........#",
                "R.........#",
                "..........#",
                "..........#",
            }));

  Projector left = make(mount_yaw(90));
  ASSERT_TRUE(left.project(planes, dist, robot, f).is_ok());
  EXPECT_EQ(draw(f.segments[0], {100, 100}, {-2, 0, 2, 10}, 200),
            (std::vector<std::string>{
                "#####", ".....", ".....", ".....", ".....", ".....",
                ".....", ".....", ".....", ".....", "..R..",
            }));

  Projector right = make(mount_yaw(270));
  ASSERT_TRUE(right.project(planes, dist, robot, f).is_ok());
  EXPECT_EQ(draw(f.segments[0], {100, 100}, {-2, -10, 2, 0}, 200),
            (std::vector<std::string>{
                "..R..", ".....", ".....", ".....", ".....", ".....",
                ".....", ".....", ".....", ".....", "#####",
            }));
  // The camera looks right: its left image edge is the world's +x end.
  EXPECT_GT(f.segments[0].a_mm.x, f.segments[0].b_mm.x);
}

TEST(Projection, WallAheadForEveryHeadingQuadrantMountYawAndOffset) {
  const DistanceModel dist = model_2000_at_10();
  const std::vector<Plane> planes{wall_ahead()};
  const GridGeometry g{100};
  for (double heading_deg : {0.0, 30.0, 90.0, 120.0, 180.0, 210.0, 270.0, 300.0, -45.0}) {
    for (double yaw_deg : {0.0, 90.0, 270.0}) {
      const Mount mount = mount_yaw(yaw_deg, 215.9, -40.0);  // 8.5" forward, a little right
      Projector p = make(mount);
      const Pose2D robot{-3210.0, 4567.0, deg_to_rad(heading_deg)};
      ProjectedFrame f;
      ASSERT_TRUE(p.project(planes, dist, robot, f).is_ok());
      ASSERT_EQ(f.segments.size(), 1u);
      // By hand: the camera sits at robot + R(heading)·offset and looks along heading + yaw;
      // the wall's centre is 2000 mm along that direction, its left edge 400 mm to the left.
      const double h = robot.theta_rad, phi = h + mount.yaw_rad;
      const Point2 cam{robot.x_mm + std::cos(h) * 215.9 + std::sin(h) * 40.0,
                       robot.y_mm + std::sin(h) * 215.9 - std::cos(h) * 40.0};
      const Point2 centre{cam.x + 2000 * std::cos(phi), cam.y + 2000 * std::sin(phi)};
      const Point2 left{centre.x - 400 * std::sin(phi), centre.y + 400 * std::cos(phi)};
      const Point2 right{centre.x + 400 * std::sin(phi), centre.y - 400 * std::cos(phi)};
      const WorldSegment& s = f.segments[0];
      const std::string where =
          "heading " + std::to_string(heading_deg) + " yaw " + std::to_string(yaw_deg);
      EXPECT_NEAR(f.camera.x_mm, cam.x, 1e-6) << where;
      EXPECT_NEAR(f.camera.y_mm, cam.y, 1e-6) << where;
      EXPECT_NEAR(s.a_mm.x, left.x, 1e-6) << where;
      EXPECT_NEAR(s.a_mm.y, left.y, 1e-6) << where;
      EXPECT_NEAR(s.b_mm.x, right.x, 1e-6) << where;
      EXPECT_NEAR(s.b_mm.y, right.y, 1e-6) << where;
      // Every cell drawn lies on the true wall (within a cell's half diagonal), and the end
      // cells hold the ends.
      std::vector<CellIndex> cells;
      trace_line(g.cell_of(s.a_mm), g.cell_of(s.b_mm), LineEnd::kInclude,
                 [&](CellIndex c) { cells.push_back(c); });
      EXPECT_EQ(cells.front(), g.cell_of(left)) << where;
      EXPECT_EQ(cells.back(), g.cell_of(right)) << where;
      for (CellIndex c : cells) {
        const Point2 m = g.centre_of(c);
        const double ux = right.x - left.x, uy = right.y - left.y;
        const double dist_to_line =
            std::abs((m.x - left.x) * uy - (m.y - left.y) * ux) / std::hypot(ux, uy);
        EXPECT_LE(dist_to_line, 100 * std::sqrt(2.0)) << where;
      }
    }
  }
}

TEST(Projection, TiltUsesThePlanesCentreRow) {
  Mount m;
  m.tilt_rad = deg_to_rad(20);
  Projector p = make(m);
  Plane centred = wall_ahead();
  auto [l0, r0] = p.camera_segment(centred, 2000);
  EXPECT_NEAR(l0.x, 2000 * std::cos(m.tilt_rad), 1e-9);
  EXPECT_NEAR(r0.x, l0.x, 1e-12);
  Plane low = wall_ahead();
  low.min_y += 50;
  low.max_y += 50;  // centre row 50 px below cy: 400 mm below the axis at 2 m
  auto [l1, r1] = p.camera_segment(low, 2000);
  EXPECT_NEAR(l1.x, 2000 * std::cos(m.tilt_rad) + 400 * std::sin(m.tilt_rad), 1e-9);
  // A level camera ignores the row.
  Projector level = make(Mount{});
  EXPECT_NEAR(level.camera_segment(low, 2000).first.x, 2000, 1e-9);
}

TEST(Projection, ThesisScalingIsNarrowerByBaselineTimesColumnsOverWidth) {
  // Eq. 3.1–3.6 on the thesis's head: mm per pixel = (2·Z·3.84/6 − 90) / 320 = Z/250 − 0.28125,
  // against the pinhole's Z/250. A plane N columns wide loses N·B/W mm at every range.
  ProjectionOptions thesis;
  thesis.scaling = LateralScaling::kThesis;
  Projector pin = make(Mount{});
  Projector th = make(Mount{}, thesis);
  const Plane plane = wall_ahead();  // N = 100 columns
  const double expected_loss = 100 * 90.0 / 320;  // 28.125 mm
  struct Row { double z, relative; };
  // Relative difference = B·fx / (W·Z): 7.03 % at 1 m, 3.52 % at 2 m, 2.34 % at 3 m.
  for (Row row : {Row{1000, 0.0703125}, Row{2000, 0.03515625}, Row{3000, 0.0234375}}) {
    auto [pl, pr] = pin.camera_segment(plane, row.z);
    auto [tl, tr] = th.camera_segment(plane, row.z);
    const double w_pin = pl.y - pr.y, w_th = tl.y - tr.y;
    EXPECT_NEAR(w_pin, 100 * row.z / 250, 1e-9);
    EXPECT_NEAR(w_pin - w_th, expected_loss, 1e-9) << row.z;
    EXPECT_NEAR((w_pin - w_th) / w_pin, row.relative, 1e-12) << row.z;
    EXPECT_NEAR(tl.x, pl.x, 1e-12);  // same range: only the lateral scale differs
  }
  // A plane over the whole image spans the two lenses' overlap, 2·Z·tanΘ − B.
  Plane full = wall_ahead();
  full.min_x = 0;
  full.max_x = 319;
  auto [fl, fr] = th.camera_segment(full, 2000);
  EXPECT_NEAR(fl.y - fr.y, 2 * 2000 * 3.84 / 6 - 90, 1e-9);
}

TEST(Projection, StatsCountDroppedPlanes) {
  Projector p = make(Mount{});
  DistanceModel table = *DistanceModel::create(thesis_distance_table());
  std::vector<Plane> planes(4, wall_ahead());
  planes[1].disparity_px = 25;  // past Table 3.3
  planes[2].max_x = 320;  // outside a 320-wide image
  planes[3].disparity_px = 1;   // 3231 mm: beyond max_range_mm below
  ProjectionOptions o;
  o.max_range_mm = 3000;
  o.free_range_mm = 1000;
  Projector q = make(Mount{}, o);
  ProjectedFrame f;
  ASSERT_TRUE(q.project(planes, table, {}, f).is_ok());
  EXPECT_EQ(f.stats.planes, 4);
  EXPECT_EQ(f.stats.projected, 1);
  EXPECT_EQ(f.stats.no_range, 1);
  EXPECT_EQ(f.stats.invalid, 1);
  EXPECT_EQ(f.stats.out_of_range, 1);
  EXPECT_EQ(f.segments[0].plane_index, 0);
  EXPECT_NEAR(f.segments[0].range_mm, 7.0 * 304.8, 1e-9);
}

TEST(Projection, FreeRaysFanAcrossUncoveredColumnsAtTheFreeRange) {
  ProjectionOptions o;
  o.free_range_mm = 1500;
  Projector p = make(Mount{}, o);
  const DistanceModel dist = model_2000_at_10();
  const Pose2D robot{500, -200, deg_to_rad(90)};
  ProjectedFrame none;
  ASSERT_TRUE(p.project({}, dist, robot, none).is_ok());
  ASSERT_GT(none.free_ends.size(), 20u);
  const double half_fov = std::atan(160.0 / 250.0);
  for (Point2 e : none.free_ends) {
    const double dx = e.x - none.camera.x_mm, dy = e.y - none.camera.y_mm;
    EXPECT_NEAR(std::hypot(dx, dy), 1500, 1e-6);
    EXPECT_LE(std::abs(wrap_angle(std::atan2(dy, dx) - deg_to_rad(90))), half_fov);
  }
  // Neighbouring ends no further apart than the spacing asked for.
  for (std::size_t i = 1; i < none.free_ends.size(); ++i) {
    const Point2 d = none.free_ends[i] - none.free_ends[i - 1];
    EXPECT_LE(std::hypot(d.x, d.y), o.free_ray_spacing_mm + 1e-9);
  }
  // A plane shadows its columns: fewer rays, none inside the plane's angular span.
  ProjectedFrame with;
  const std::vector<Plane> planes{wall_ahead()};
  ASSERT_TRUE(p.project(planes, dist, robot, with).is_ok());
  EXPECT_LT(with.free_ends.size(), none.free_ends.size());
  const double edge = std::atan(50.0 / 250.0);
  for (Point2 e : with.free_ends) {
    const double a = wrap_angle(std::atan2(e.y - with.camera.y_mm, e.x - with.camera.x_mm) -
                                deg_to_rad(90));
    EXPECT_GE(std::abs(a), edge - 1e-9);
  }
  // Off: no free rays.
  o.free_range_mm = 0;
  Projector off = make(Mount{}, o);
  ProjectedFrame f;
  ASSERT_TRUE(off.project({}, dist, robot, f).is_ok());
  EXPECT_TRUE(f.free_ends.empty());
}

TEST(Projection, BadInputIsReportedNotProjected) {
  ProjectedFrame f;
  Projector p = make(Mount{});
  const Status st = p.project({}, model_2000_at_10(), {std::nan(""), 0, 0}, f);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("robot pose"), std::string::npos);
  EXPECT_FALSE(p.project({}, model_2000_at_10(), {2e9, 0, 0}, f).is_ok());

  EXPECT_NE(validate(ProjectionOptions{.max_range_mm = 0}).message().find(
                "projection.max_range_mm = 0"),
            std::string::npos);
  EXPECT_NE(validate(ProjectionOptions{.free_range_mm = 2e4}).message().find(
                "projection.free_range_mm"),
            std::string::npos);
  StereoRig rig = kThesisRig;
  rig.intrinsics.fx = 0;
  EXPECT_FALSE(Projector::create({}, rig, Mount{}).has_value());
  Mount tilt;
  tilt.tilt_rad = deg_to_rad(95);
  EXPECT_FALSE(Projector::create({}, kThesisRig, tilt).has_value());
}

}  // namespace
}  // namespace stereomap::mapping

namespace stereomap::mapping {
namespace {

TEST(Projection, PlanesTooShortForTheirRangeAreDropped) {
  // wall_ahead is 40 rows tall at 2 m: 40 · 2000 / fy mm.
  const DistanceModel dist = model_2000_at_10();
  const Plane plane = wall_ahead();
  for (const double min_mm : {0.0, 100.0, 1000.0}) {
    ProjectionOptions o;
    o.min_plane_height_mm = min_mm;
    Projector p = make(Mount{}, o);
    const double height = 40 * 2000.0 / p.rig().intrinsics.fy;
    ProjectedFrame f;
    ASSERT_TRUE(p.project(std::vector<Plane>{plane}, dist, {}, f).is_ok());
    EXPECT_EQ(f.stats.too_small, height < min_mm ? 1 : 0) << min_mm;
    EXPECT_EQ(f.stats.projected, height < min_mm ? 0 : 1) << min_mm;
  }
  ProjectionOptions bad;
  bad.min_plane_height_mm = -1;
  EXPECT_EQ(validate(bad).message(), "projection.min_plane_height_mm = -1: must be in [0, 10000]");
}

}  // namespace
}  // namespace stereomap::mapping
