#include "stereomap/mapping/occupancy.h"
#include "stereomap/mapping/sonar.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "stereomap/core/thesis_rig.h"
#include "stereomap/mapping/frame_cells.h"
#include "stereomap/mapping/projection.h"
#include "stereomap/mapping/test_cells.h"

namespace stereomap::mapping {
namespace {

const GridGeometry kCells100{100};

FrameRasterizer rasterizer() { return *FrameRasterizer::create(kCells100); }

WorldSegment segment(Point2 a, Point2 b) { return {a, b, 0.0, 0}; }

// One character per cell over `box`, top row = largest y:
// 'C' camera, '#' hit, '-' miss, '.' neither.
std::vector<std::string> draw(const FrameCells& f, const CellBox& box) {
  testing::CellPicture picture(box);
  for (CellIndex c : f.misses) picture.put(c, '-');
  for (CellIndex c : f.hits) picture.put(c, '#');
  picture.put(f.camera, 'C');
  return picture.rows;
}

// One character per cell of an occupancy grid: '#' p > 0.65, '.' p < 0.196 (the ROS map
// thresholds), '?' in between, ' ' unknown.
std::vector<std::string> draw(const OccupancyGrid& g, const CellBox& box) {
  std::vector<std::string> rows;
  for (int y = box.max_y; y >= box.min_y; --y) {
    std::string row;
    for (int x = box.min_x; x <= box.max_x; ++x) {
      const auto p = g.probability({x, y});
      row += !p ? ' ' : *p > 0.65 ? '#' : *p < 0.196 ? '.' : '?';
    }
    rows.push_back(row);
  }
  return rows;
}

TEST(FrameCells, HitsOnTheSegmentMissesOnTheRaysEachCellOnce) {
  FrameRasterizer r = rasterizer();
  FrameCells f;
  const std::vector<WorldSegment> segs{segment({450, -150}, {450, 250})};
  r.rasterize({50, 50}, segs, {}, f);
  EXPECT_EQ(draw(f, {0, -2, 4, 2}),
            (std::vector<std::string>{
                "...-#",
                ".---#",
                "C---#",
                ".---#",
                "...-#",
            }));
  ASSERT_EQ(f.segment_count(), 1u);
  EXPECT_EQ(f.segment(0).size(), 5u);
  EXPECT_EQ(f.segment(0).front(), (CellIndex{4, -2}));  // in order from a to b
  // Unique, and no miss is a hit.
  std::vector<CellIndex> all = f.hits;
  all.insert(all.end(), f.misses.begin(), f.misses.end());
  std::sort(all.begin(), all.end());
  EXPECT_EQ(std::adjacent_find(all.begin(), all.end()), all.end());
  EXPECT_EQ(f.hits.size(), 5u);
  EXPECT_EQ(f.misses.size(), 12u);
}

TEST(FrameCells, HitsWinOverMissesOfTheSameFrame) {
  // A box in front of a wall: the rays to the wall cross the box, which must stay a hit.
  FrameRasterizer r = rasterizer();
  FrameCells f;
  const std::vector<WorldSegment> segs{segment({650, -150}, {650, 250}),
                                       segment({250, -50}, {250, 150})};
  r.rasterize({50, 50}, segs, {}, f);
  EXPECT_EQ(draw(f, {0, -2, 6, 2}),
            (std::vector<std::string>{
                ".....-#",
                ".-#---#",
                "C-#---#",
                ".-#---#",
                ".....-#",
            }));
  auto g = OccupancyGrid::create(kCells100);
  ASSERT_TRUE(g.has_value());
  g->update(f);
  EXPECT_NEAR(*g->probability({2, 0}), 0.7, 1e-6);  // a hit, not hit and missed
}

TEST(FrameCells, FreeRaysStopBeforeTheirEndAndTheWindowClips) {
  auto r = FrameRasterizer::create(kCells100, RasterOptions{300});
  ASSERT_TRUE(r.has_value());
  FrameCells f;
  const std::vector<Point2> ends{{550, 50}};
  const std::vector<WorldSegment> far{segment({5050, -50}, {5050, 150})};
  r->rasterize({50, 50}, far, ends, f);
  // Window of 3 cells around the camera: the far segment has no cells, and its rays and the
  // free ray are cut at x = 3.
  EXPECT_EQ(f.segment_count(), 1u);
  EXPECT_TRUE(f.segment(0).empty());
  EXPECT_TRUE(f.hits.empty());
  EXPECT_EQ(draw(f, {-1, -1, 5, 1}),
            (std::vector<std::string>{
                ".......",
                ".C---..",
                ".......",
            }));
}

TEST(OccupancyGrid, LogOddsUpdatesMatchHandComputedValuesAndClamp) {
  auto g = OccupancyGrid::create(kCells100);
  ASSERT_TRUE(g.has_value());
  FrameCells hit, miss;
  hit.hits = {{0, 0}};
  miss.misses = {{0, 0}};
  EXPECT_FALSE(g->known({0, 0}));
  EXPECT_FALSE(g->probability({0, 0}).has_value());
  // Odds multiply: a hit by 7/3, a miss by 2/3; p = odds / (1 + odds); clamp at 0.97 / 0.12.
  const double hits_expected[] = {0.7, 49.0 / 58, 343.0 / 370, 2401.0 / 2482, 0.97, 0.97};
  for (double e : hits_expected) {
    const GridUpdateStats st = g->update(hit);
    EXPECT_EQ(st.hits, 1);
    EXPECT_NEAR(*g->probability({0, 0}), e, 1e-6);
  }
  // From the upper clamp one miss: odds 97/3 · 2/3.
  g->update(miss);
  EXPECT_NEAR(*g->probability({0, 0}), 194.0 / 203, 1e-6);

  auto h = OccupancyGrid::create(kCells100);
  const double misses_expected[] = {0.4, 4.0 / 13, 8.0 / 35, 16.0 / 97, 0.12, 0.12};
  for (double e : misses_expected) {
    const GridUpdateStats st = h->update(miss);
    EXPECT_EQ(st.misses, 1);
    EXPECT_NEAR(*h->probability({0, 0}), e, 1e-6);
  }
  // Hit then miss: odds 7/3 · 2/3 = 14/9.
  auto k = OccupancyGrid::create(kCells100);
  EXPECT_EQ(k->update(hit).newly_known, 1);
  EXPECT_EQ(k->update(miss).newly_known, 0);
  EXPECT_NEAR(*k->probability({0, 0}), 14.0 / 23, 1e-6);
}

TEST(OccupancyGrid, OptionsAreValidatedWithFieldNames) {
  OccupancyOptions o;
  o.hit_probability = 0.4;
  EXPECT_NE(validate(o).message().find("occupancy.hit_probability = 0.4"), std::string::npos);
  o = {};
  o.min_probability = 0.45;
  EXPECT_NE(validate(o).message().find("occupancy.min_probability"), std::string::npos);
  o = {};
  o.max_probability = 1.0;
  EXPECT_EQ(validate(o).message(), "occupancy.max_probability = 1: must be in [hit_probability, 1)");
  EXPECT_FALSE(OccupancyGrid::create(GridGeometry{0}).has_value());
}

// Merging a grid with itself doubles its evidence, clamped; unknown cells stay unknown.
TEST(OccupancyGrid, MergingWithItselfDoublesTheEvidence) {
  auto g = OccupancyGrid::create(GridGeometry{100});
  ASSERT_TRUE(g.has_value());
  g->set_log_odds({1, 2}, 0.5);
  g->set_log_odds({3, 4}, 3.0);
  ASSERT_TRUE(g->merge(*g).is_ok());
  EXPECT_FLOAT_EQ(g->log_odds({1, 2}), 1.0f);
  EXPECT_FLOAT_EQ(g->log_odds({3, 4}), static_cast<float>(logit(g->options().max_probability)));
  EXPECT_FALSE(g->known({0, 0}));
}

// The sonar grid's probabilities follow the same rules under its own field names.
TEST(OccupancyGrid, ProbabilityRulesNameTheCallersFields) {
  EXPECT_EQ(validate(SonarOptions{.min_probability = 0.45}).message(),
            "sonar.min_probability = 0.45: must be in (0, empty_probability]");
  EXPECT_EQ(validate(SonarOptions{.occupied_probability = 0.5}).message(),
            "sonar.occupied_probability = 0.5: must be in (0.5, 1)");
  EXPECT_EQ(validate(SonarOptions{.empty_probability = 0.0}).message(),
            "sonar.empty_probability = 0: must be in (0, 0.5)");
  EXPECT_TRUE(validate_probabilities("x", "a", 0.7, "b", 0.4, 0.1, 0.9).is_ok());
}

Plane plane(int level, int min_x, int max_x) {
  Plane p;
  p.level = level;
  p.disparity_px = level;
  p.min_x = min_x;
  p.max_x = max_x;
  p.min_y = 100;
  p.max_y = 139;
  return p;
}

// Runs `frames` frames of `planes` from one pose through projection, rasterisation and the grid.
void map_frames(OccupancyGrid& grid, const std::vector<Plane>& planes, const Pose2D& robot,
                int frames, ProjectionOptions po = {}) {
  DistanceModelOptions d;
  d.focal_baseline_px_mm = 30000;  // level 20 at 1500 mm, level 10 at 3000 mm
  const DistanceModel dist = *DistanceModel::create(d);
  Projector proj = *Projector::create(po, kThesisRig, Mount{});
  FrameRasterizer r = rasterizer();
  ProjectedFrame pf;
  FrameCells cells;
  for (int i = 0; i < frames; ++i) {
    ASSERT_TRUE(proj.project(planes, dist, robot, pf).is_ok());
    r.rasterize(pf, cells);
    grid.update(cells);
  }
}

TEST(OccupancyGrid, RaysThroughADoorwayLeaveItFree) {
  // Camera at (50, 50) looking along +y. A wall at 1.5 m with a doorway in columns 110..209
  // (world x from -250 to 350 mm), and through it the far wall at 3 m.
  const Pose2D robot{50, 50, deg_to_rad(90)};
  const std::vector<Plane> seen{plane(20, 0, 109), plane(20, 210, 319), plane(10, 110, 209)};
  auto grid = OccupancyGrid::create(kCells100);
  map_frames(*grid, seen, robot, 5);
  // Row 15 holds the near wall: cells -10..-3 and 3..10, the doorway -2..2 free after 5 misses.
  EXPECT_EQ(draw(*grid, {-10, 15, 10, 15}), (std::vector<std::string>{"########.....########"}));
  // Behind the doorway, free up to the far wall; behind the wall, unknown.
  EXPECT_EQ(draw(*grid, {-10, 16, 10, 16}).front().substr(0, 4), "    ");
  for (int x = -1; x <= 1; ++x) EXPECT_LT(*grid->probability({x, 16}), 0.196);
  for (int x = -5; x <= 6; ++x) EXPECT_GT(*grid->probability({x, 30}), 0.65) << x;
  EXPECT_FALSE(grid->known({0, 31}));

  // The thesis's failure for contrast: one plane spanning wall and doorway closes it.
  auto closed = OccupancyGrid::create(kCells100);
  map_frames(*closed, {plane(20, 0, 319)}, robot, 5);
  EXPECT_EQ(draw(*closed, {-10, 15, 10, 15}), (std::vector<std::string>{"#####################"}));
}

TEST(OccupancyGrid, ColumnsWithNoPlaneCarveOnlyUpToTheFreeRange) {
  // A wall 2 m ahead mapped first; then frames in which it is not detected (low texture) must
  // not erase it, while the first metre in front of the camera becomes free.
  const Pose2D robot{50, 50, 0};
  auto grid = OccupancyGrid::create(kCells100);
  DistanceModelOptions d;
  d.focal_baseline_px_mm = 20000;  // level 10 at 2000 mm
  const DistanceModel dist = *DistanceModel::create(d);
  ProjectionOptions po;
  po.free_range_mm = 1000;
  Projector proj = *Projector::create(po, kThesisRig, Mount{});
  FrameRasterizer r = rasterizer();
  ProjectedFrame pf;
  FrameCells cells;
  const std::vector<Plane> wall{plane(10, 0, 319)};
  ASSERT_TRUE(proj.project(wall, dist, robot, pf).is_ok());
  r.rasterize(pf, cells);
  grid->update(cells);
  const double wall_p = *grid->probability({20, 0});
  EXPECT_NEAR(wall_p, 0.7, 1e-6);
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(proj.project({}, dist, robot, pf).is_ok());
    r.rasterize(pf, cells);
    grid->update(cells);
  }
  EXPECT_NEAR(*grid->probability({20, 0}), wall_p, 1e-9);  // untouched
  // Along the axis: cells 0..9 were missed on every frame (10 is the free rays' end, so not);
  // 10..19 only by the first frame's rays to the wall.
  EXPECT_EQ(draw(*grid, {0, 0, 20, 0}), (std::vector<std::string>{"..........??????????#"}));
}

TEST(OccupancyGrid, MergeAddsLogOddsAndClamps) {
  auto a = OccupancyGrid::create(kCells100);
  auto b = OccupancyGrid::create(kCells100);
  FrameCells hit, miss;
  hit.hits = {{1, 1}, {2, 2}};
  miss.misses = {{1, 1}, {3, 3}};
  for (int i = 0; i < 6; ++i) a->update(hit);  // both at the clamp
  b->update(miss);
  b->update(hit);
  ASSERT_TRUE(a->merge(*b).is_ok());
  EXPECT_NEAR(*a->probability({1, 1}), 0.97, 1e-6);  // clamp + (miss + hit) stays clamped
  EXPECT_NEAR(*a->probability({3, 3}), 0.4, 1e-6);   // only in b
  EXPECT_NEAR(*a->probability({2, 2}), 0.97, 1e-6);
  auto c = OccupancyGrid::create(kCells100);
  c->update(miss);
  auto d = OccupancyGrid::create(kCells100);
  d->update(hit);
  ASSERT_TRUE(c->merge(*d).is_ok());
  EXPECT_NEAR(*c->probability({1, 1}), 14.0 / 23, 1e-6);  // 2/3 · 7/3
  auto coarse = OccupancyGrid::create(GridGeometry{200});
  const Status st = c->merge(*coarse);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("200 mm"), std::string::npos);
}

TEST(DetectionGrid, CountsFramesOnceAndMergesByUnion) {
  auto g = DetectionGrid::create(kCells100);
  ASSERT_TRUE(g.has_value());
  FrameRasterizer r = rasterizer();
  FrameCells f;
  // Two segments over the same cells in one frame count once.
  const std::vector<WorldSegment> twice{segment({450, 50}, {450, 250}),
                                        segment({450, 250}, {450, 50})};
  r.rasterize({50, 50}, twice, {}, f);
  g->update(f);
  g->update(f);
  EXPECT_EQ(g->hits({4, 0}), 2u);
  EXPECT_EQ(g->hits({4, 2}), 2u);
  EXPECT_EQ(g->hits({2, 1}), 0u);  // a miss is no detection
  EXPECT_EQ(g->bounds(), (CellBox{4, 0, 4, 2}));
  auto other = DetectionGrid::create(kCells100);
  other->set_hits({-3, 7}, 1);
  other->set_hits({4, 0}, 5);
  ASSERT_TRUE(g->merge(*other).is_ok());
  EXPECT_EQ(g->hits({-3, 7}), 1u);
  EXPECT_EQ(g->hits({4, 0}), 7u);
  EXPECT_EQ(g->bounds(), (CellBox{-3, 0, 4, 7}));
}

TEST(OccupancyGrid, GrowsWithoutLimitAsTheRobotTravels) {
  // 2 km along a diagonal, a wall segment every metre: every cell lands where it should and
  // memory follows the path, not the 20000 × 20000 box around it.
  auto g = OccupancyGrid::create(kCells100);
  FrameRasterizer r = rasterizer();
  FrameCells f;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * 1000.0 / std::sqrt(2.0);
    const std::vector<WorldSegment> s{segment({t + 1000, t}, {t + 1000, t + 300})};
    r.rasterize({t, t}, s, {}, f);
    g->update(f);
  }
  const double t = 1999 * 1000.0 / std::sqrt(2.0);
  EXPECT_NEAR(*g->probability(kCells100.cell_of({t + 1000, t + 100})), 0.7, 1e-6);
  EXPECT_LT(g->memory_bytes(), 40u << 20);
  EXPECT_GT(g->bounds().width(), 14000);
}

}  // namespace
}  // namespace stereomap::mapping
