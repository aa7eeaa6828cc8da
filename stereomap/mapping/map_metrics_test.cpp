#include "stereomap/mapping/map_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace stereomap::mapping {
namespace {

// A map drawn as it is seen: the first string is the top row (largest y), one character per
// cell: '#' occupied, '.' free, '-' unknown. `origin` is the world cell of the bottom-left one.
CellMap draw(const std::vector<std::string>& rows, CellIndex origin = {0, 0},
             double resolution_mm = 100.0) {
  CellMap m;
  const int h = static_cast<int>(rows.size());
  const int w = h > 0 ? static_cast<int>(rows[0].size()) : 0;
  m.cells = Image<CellState>(w, h, CellState::kUnknown);
  for (int r = 0; r < h; ++r) {
    EXPECT_EQ(static_cast<int>(rows[static_cast<std::size_t>(r)].size()), w) << "row " << r;
    for (int x = 0; x < w; ++x) {
      const char c = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(x)];
      m.cells(x, h - 1 - r) = c == '#'   ? CellState::kOccupied
                              : c == '.' ? CellState::kFree
                                         : CellState::kUnknown;
    }
  }
  m.origin = origin;
  m.resolution_mm = resolution_mm;
  return m;
}

// A 5-cell wall along y = 3 with floor below; the camera saw its middle three cells.
GroundTruthMaps wall_truth() {
  GroundTruthMaps t;
  // clang-format off
  t.full = draw({"-------",
                 "-#####-",
                 "-.....-",
                 "-.....-",
                 "-------"});
  t.visible = draw({"-------",
                    "--###--",
                    "-------",
                    "-------",
                    "-------"});
  // clang-format on
  return t;
}

// Five detections: two on the wall (one of them seen), one a cell below it, one out on the
// floor, one outside the ground truth's free space (diagonally next to the wall's end).
CellMap wall_run() {
  // clang-format off
  return draw({"#------",
               "-##----",
               "---#---",
               "-----#-",
               "-------"});
  // clang-format on
}

TEST(MapMetrics, ExactAndWithinOneCellPrecisionRecallF1) {
  auto s = evaluate_map(wall_run(), wall_truth());
  ASSERT_TRUE(s) << s.status().message();
  EXPECT_EQ(s->detected_cells, 5);
  EXPECT_EQ(s->true_occupied_cells, 5);
  EXPECT_EQ(s->visible_occupied_cells, 3);
  // Exact: (1,3) and (2,3) lie on the wall.
  EXPECT_EQ(s->exact.correct_detections, 2);
  EXPECT_DOUBLE_EQ(s->exact.precision, 0.4);
  // Of the seen cells (2..4, 3) only (2,3) is detected itself.
  EXPECT_EQ(s->exact.recalled_truth, 1);
  EXPECT_DOUBLE_EQ(s->exact.recall, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(s->exact.f1, 2 * 0.4 / 3 / (0.4 + 1.0 / 3));
  // Within one cell: (0,4) touches (1,3) diagonally and (3,2) lies under (3,3); (5,1) is two
  // rows from the wall.
  EXPECT_EQ(s->within_one_cell.correct_detections, 4);
  EXPECT_DOUBLE_EQ(s->within_one_cell.precision, 0.8);
  // (3,3) has (2,3) and (3,2) next to it, (4,3) has (3,2) diagonally.
  EXPECT_EQ(s->within_one_cell.recalled_truth, 3);
  EXPECT_DOUBLE_EQ(s->within_one_cell.recall, 1.0);
  EXPECT_DOUBLE_EQ(s->within_one_cell.f1, 2 * 0.8 / 1.8);
}

TEST(MapMetrics, DistanceToTheNearestTrueObstacle) {
  auto s = evaluate_map(wall_run(), wall_truth());
  ASSERT_TRUE(s);
  // Per detection: √2 cells, 0, 0, 1 cell, 2 cells (to (5,3)).
  const double d[5] = {std::sqrt(2.0) * 100, 0, 0, 100, 200};
  EXPECT_NEAR(s->distance.mean_mm, (d[0] + d[1] + d[2] + d[3] + d[4]) / 5, 1e-9);
  EXPECT_DOUBLE_EQ(s->distance.p95_mm, 200);  // rank ⌈0.95·5⌉ = 5: the largest
  EXPECT_DOUBLE_EQ(s->distance.max_mm, 200);
}

TEST(MapMetrics, PercentileIsTheNearestRank) {
  // 19 detections on a 19-cell wall and one 5 cells below it: rank ⌈0.95·20⌉ = 19 is still 0.
  GroundTruthMaps t;
  t.full = draw({std::string(19, '#'), std::string(19, '.'), std::string(19, '.'),
                 std::string(19, '.'), std::string(19, '.'), std::string(19, '.')});
  t.visible = t.full;
  CellMap run = draw({std::string(19, '#'), std::string(19, '-'), std::string(19, '-'),
                      std::string(19, '-'), std::string(19, '-'), "#" + std::string(18, '-')});
  auto s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->detected_cells, 20);
  EXPECT_DOUBLE_EQ(s->distance.p95_mm, 0);
  EXPECT_DOUBLE_EQ(s->distance.max_mm, 500);
  EXPECT_DOUBLE_EQ(s->distance.mean_mm, 25);
  // A 21st detection, 4 cells out: rank ⌈19.95⌉ = 20 is the 400 mm one.
  run.cells(1, 1) = CellState::kOccupied;
  s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_DOUBLE_EQ(s->distance.p95_mm, 400);
}

TEST(MapMetrics, FalsePositivesSplitByWhereTheyLie) {
  auto s = evaluate_map(wall_run(), wall_truth());
  ASSERT_TRUE(s);
  EXPECT_EQ(s->false_positives.total, 3);
  EXPECT_EQ(s->false_positives.free_near_obstacle, 1);     // (3,2), under the wall
  EXPECT_EQ(s->false_positives.free_floor_band, 1);        // (5,1), open floor
  EXPECT_EQ(s->false_positives.outside_near_obstacle, 1);  // (0,4): beyond the wall's end
  EXPECT_EQ(s->false_positives.outside_far, 0);
  EXPECT_EQ(s->false_positives.total, s->detected_cells - s->exact.correct_detections);
}

TEST(MapMetrics, FreeSpaceIouAgainstTheTrueFloor) {
  GroundTruthMaps t;
  // clang-format off
  t.full = draw({"#####",
                 "#...#",
                 "#...#",
                 "#####"});
  // clang-format on
  t.visible = draw({"-----", "-----", "-----", "-----"});
  // Three of the six floor cells free, one free cell on the wall, one free cell outside.
  // clang-format off
  const CellMap run = draw({"-----.",
                            "-..---",
                            "--.---",
                            "---.--"});
  // clang-format on
  auto s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->free_space.run_free, 5);
  EXPECT_EQ(s->free_space.true_free, 6);
  EXPECT_EQ(s->free_space.both, 3);
  EXPECT_EQ(s->free_space.on_obstacles, 1);
  EXPECT_DOUBLE_EQ(s->free_space.iou, 3.0 / (5 + 6 - 3));
  EXPECT_DOUBLE_EQ(s->free_space.precision, 3.0 / 5);
  // Nothing seen: recall has no denominator.
  EXPECT_TRUE(std::isnan(s->exact.recall));
  EXPECT_TRUE(std::isnan(s->exact.f1));
}

TEST(MapMetrics, MapsAreAlignedByWorldCellNotByPixel) {
  // The same truth and detections as wall_run(), but each map with its own origin and extent:
  // the truth moved to world cell (-10, 4), the visible map cropped to its seen cells, the run
  // padded with unknown cells on the left and below.
  GroundTruthMaps t = wall_truth();
  t.full.origin = {-10, 4};
  t.visible = draw({"###"}, {-10 + 2, 4 + 3});
  // clang-format off
  const CellMap run = draw({"---#------",
                            "----##----",
                            "------#---",
                            "--------#-",
                            "----------",
                            "----------"},
                           {-10 - 3, 4 - 1});
  // clang-format on
  auto moved = evaluate_map(run, t);
  auto plain = evaluate_map(wall_run(), wall_truth());
  ASSERT_TRUE(moved) << moved.status().message();
  ASSERT_TRUE(plain);
  EXPECT_EQ(moved->exact.correct_detections, plain->exact.correct_detections);
  EXPECT_EQ(moved->exact.recalled_truth, plain->exact.recalled_truth);
  EXPECT_EQ(moved->within_one_cell.correct_detections, 4);
  EXPECT_EQ(moved->within_one_cell.recalled_truth, 3);
  EXPECT_DOUBLE_EQ(moved->distance.mean_mm, plain->distance.mean_mm);
  EXPECT_EQ(moved->false_positives.free_floor_band, 1);
  EXPECT_EQ(moved->false_positives.free_near_obstacle, 1);
  EXPECT_EQ(moved->false_positives.outside_near_obstacle, 1);
  // Moving the run's origin one cell down moves every detection off the wall.
  CellMap shifted = run;
  shifted.origin.y -= 1;
  auto off = evaluate_map(shifted, t);
  ASSERT_TRUE(off);
  EXPECT_EQ(off->exact.correct_detections, 0);
}

TEST(MapMetrics, DetectionsOutsideEveryTruthRasterStillCount) {
  GroundTruthMaps t;
  t.full = draw({"###"}, {0, 0});
  t.visible = t.full;
  // Three cells far to the right of the truth's raster.
  const CellMap run = draw({"###"}, {10, 0});
  auto s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->false_positives.outside_far, 3);
  EXPECT_DOUBLE_EQ(s->exact.precision, 0);
  EXPECT_DOUBLE_EQ(s->exact.f1, 0);
  EXPECT_DOUBLE_EQ(s->distance.mean_mm, (800 + 900 + 1000) / 3.0);
}

TEST(MapMetrics, EmptyRunMap) {
  // What the exporter writes for a run that saw nothing: one unknown cell at the origin.
  const CellMap run = draw({"-"});
  GroundTruthMaps t = wall_truth();
  t.doorways = {{0, {150, 350}, {450, 350}}};
  auto s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->detected_cells, 0);
  EXPECT_TRUE(std::isnan(s->exact.precision));
  EXPECT_DOUBLE_EQ(s->exact.recall, 0);
  EXPECT_DOUBLE_EQ(s->exact.f1, 0);
  EXPECT_DOUBLE_EQ(s->within_one_cell.f1, 0);
  EXPECT_TRUE(std::isnan(s->distance.mean_mm));
  EXPECT_TRUE(std::isnan(s->distance.p95_mm));
  EXPECT_EQ(s->false_positives.total, 0);
  EXPECT_EQ(s->free_space.run_free, 0);
  EXPECT_DOUBLE_EQ(s->free_space.iou, 0);
  EXPECT_TRUE(std::isnan(s->free_space.precision));
  // The truth's "doorway" lies on its wall, so it has no cell of its own.
  ASSERT_EQ(s->doorways.size(), 1u);
  EXPECT_EQ(s->doorways[0].state, DoorwayState::kNotEvaluable);
  EXPECT_EQ(s->doorways_evaluated, 0);
}

TEST(MapMetrics, ResolutionMismatchIsAnError) {
  CellMap run = wall_run();
  run.resolution_mm = 50;
  run.name = "R/map.yaml";
  GroundTruthMaps t = wall_truth();
  t.full.name = "D/gt/map.yaml";
  auto s = evaluate_map(run, t);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.status().message(),
            "R/map.yaml: resolution 50 mm differs from 100 mm of D/gt/map.yaml: maps of "
            "different resolutions cannot be compared");
  t.visible.resolution_mm = 200;
  EXPECT_FALSE(evaluate_map(wall_run(), t));
  CellMap sonar = wall_run();
  sonar.resolution_mm = 100.0000001;  // YAML rounding is tolerated
  EXPECT_TRUE(detection_rate(wall_run(), sonar));
  sonar.resolution_mm = 101;
  EXPECT_FALSE(detection_rate(wall_run(), sonar));
}

TEST(MapMetrics, DoorwayCellsAreEveryCellTheOpeningTouches) {
  // Inside a row of cells: the closed squares of x 300..600 along y = 350.
  EXPECT_EQ(doorway_cells({0, {320, 350}, {580, 350}}, 100),
            (std::vector<CellIndex>{{3, 3}, {4, 3}, {5, 3}}));
  // On the cell boundary x = 0: both sides, and the rows whose edge the ends touch.
  std::vector<CellIndex> boundary;
  for (int j = 2; j <= 6; ++j) boundary.insert(boundary.end(), {{-1, j}, {0, j}});
  EXPECT_EQ(doorway_cells({0, {0, 600}, {0, 300}}, 100), boundary);
  // A diagonal one crosses y = 100 at x = 150.
  EXPECT_EQ(doorway_cells({0, {50, 50}, {250, 150}}, 100),
            (std::vector<CellIndex>{{0, 0}, {1, 0}, {1, 1}, {2, 1}}));
}

TEST(MapMetrics, DoorwaysOpenClosedAndJambsOnly) {
  // A wall along y = 350 from x = 0 to 1000 with an opening from x = 320 to 580 (cell 4 is the
  // doorway's own; cells 3 and 5 are its jambs) and one from 720 to 780 (all jamb: cell 7).
  GroundTruthMaps t;
  // clang-format off
  t.full = draw({"----------",
                 "####.#####",
                 "..........",
                 "..........",
                 ".........."});
  // clang-format on
  // The camera saw the wall and, through the opening, the floor in it.
  t.visible = draw({"####.#####"}, {0, 3});
  t.doorways = {{0, {320, 350}, {580, 350}}, {0, {720, 350}, {780, 350}}};
  // The run draws the whole wall except the doorway: open.
  // clang-format off
  CellMap run = draw({"----------",
                      "####-#####",
                      "----------",
                      "----------",
                      "----------"});
  // clang-format on
  auto s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  ASSERT_EQ(s->doorways.size(), 2u);
  EXPECT_EQ(s->doorways[0].cells, 1);
  EXPECT_EQ(s->doorways[0].occupied_cells, 0);
  EXPECT_EQ(s->doorways[0].state, DoorwayState::kOpen);
  EXPECT_EQ(s->doorways[1].cells, 0);
  EXPECT_EQ(s->doorways[1].state, DoorwayState::kNotEvaluable);
  EXPECT_EQ(s->doorways_open, 1);
  EXPECT_EQ(s->doorways_evaluated, 1);
  EXPECT_EQ(s->doorways[0].free_cells, 0);
  // Free in the run is open too.
  run.cells(4, 3) = CellState::kFree;
  s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->doorways[0].state, DoorwayState::kOpen);
  EXPECT_EQ(s->doorways[0].free_cells, 1);
  // A detection across the opening closes it, as the thesis's maps did.
  run.cells(4, 3) = CellState::kOccupied;
  s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->doorways[0].occupied_cells, 1);
  EXPECT_EQ(s->doorways[0].state, DoorwayState::kClosed);
  EXPECT_EQ(s->doorways_open, 0);
  EXPECT_EQ(s->doorways[0].seen_cells, 1);
  // A doorway the camera never saw through is neither open nor closed.
  t.visible = draw({"####-#####"}, {0, 3});
  s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->doorways[0].state, DoorwayState::kUnseen);
  EXPECT_EQ(s->doorways_unseen, 1);
  EXPECT_EQ(s->doorways_evaluated, 0);
  EXPECT_EQ(s->doorways_open, 0);
}

TEST(MapMetrics, DoorwayOnACellBoundaryTakesBothSides) {
  // A wall on x = 0 (cells -1 and 0 marked, as gt/map does) with an opening for y 300..600.
  GroundTruthMaps t;
  // clang-format off
  t.full = draw({".##.",
                 "....",
                 "....",
                 "....",
                 ".##.",
                 ".##."},
                {-2, 1});
  // clang-format on
  t.visible = draw({".."}, {-1, 4});  // the camera saw the floor in the opening
  t.doorways = {{3, {0, 300}, {0, 600}}};
  CellMap run = draw({"-#"}, {-1, 4});  // (0,4): the middle row, right side of the wall
  auto s = evaluate_map(run, t);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->doorways[0].cells, 6);  // rows 3..5, both columns
  EXPECT_EQ(s->doorways[0].state, DoorwayState::kClosed);
}

TEST(MapMetrics, DetectionRateOfVisionAgainstSonar) {
  // Four sonar wall cells at world x 5..8, y 2; vision has its own origin.
  const CellMap sonar = draw({"....", "####", "...."}, {5, 1});
  // Vision: (5,2) exactly, (6,3) above (6,2) and diagonal to (7,2); nothing near (8,2).
  // clang-format off
  const CellMap vision = draw({"--#--",
                               "-#---"},
                              {4, 2});
  // clang-format on
  auto r = detection_rate(vision, sonar);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->sonar_cells, 4);
  EXPECT_EQ(r->marked_exact, 1);
  EXPECT_EQ(r->marked_within_one_cell, 3);
  EXPECT_DOUBLE_EQ(r->exact, 0.25);
  EXPECT_DOUBLE_EQ(r->within_one_cell, 0.75);
  // No sonar wall: nothing to rate.
  auto none = detection_rate(vision, draw({"...."}, {5, 1}));
  ASSERT_TRUE(none);
  EXPECT_EQ(none->sonar_cells, 0);
  EXPECT_TRUE(std::isnan(none->exact));
}

TEST(MapMetrics, TooLargeAnExtentIsAnError) {
  GroundTruthMaps t = wall_truth();
  CellMap far = draw({"#"}, {1 << 20, 1 << 20});
  auto s = evaluate_map(far, t);
  ASSERT_FALSE(s);
  EXPECT_NE(s.status().message().find("more than the"), std::string::npos);
  // Issue 16's probe: a visible map with origin y = -65536 m under a 106-cell-wide truth cost
  // 22 s and 3.2 GB. Now 106 x 655 k cells is refused at once: over the cells limit.
  GroundTruthMaps shifted = wall_truth();
  shifted.visible = draw({std::string(106, '.')}, {0, -655360});
  auto v = evaluate_map(draw({"#"}, {0, 0}), shifted);
  ASSERT_FALSE(v);
  EXPECT_NE(v.status().message().find("the maps together: the map would span"), std::string::npos)
      << v.status().message();
  // Within the cells but over 1 GiB at eval's 32 bytes a cell: 6000 x 6000.
  auto big = evaluate_map(draw({"#"}, {5999, 5999}), wall_truth());
  ASSERT_FALSE(big);
  EXPECT_NE(big.status().message().find("MiB at 32 bytes a cell"), std::string::npos)
      << big.status().message();
}

// fuzz/eval_fuzzer: two 4×3 maps 570 m apart, within the span limits, cost 13.5 s and 1.1 GB
// (release build) for nothing but empty cells. Past 2^20 cells the union must be mostly map.
TEST(MapMetrics, MapsFarApartAreAnErrorBeforeAnyWork) {
  for (const CellIndex at : {CellIndex{5700, 5700}, CellIndex{1100, 1100}, CellIndex{-1100, -1100}}) {
    CellMap far = draw({"#"}, at);
    far.name = "run/map.yaml";
    GroundTruthMaps t = wall_truth();
    t.full.name = "gt/map.yaml";
    auto s = evaluate_map(far, t);
    ASSERT_FALSE(s) << at.x;
    EXPECT_NE(s.status().message().find("run/map.yaml and gt/map.yaml: together they span "),
              std::string::npos)
        << s.status().message();
    EXPECT_NE(s.status().message().find("more than 16 times the maps' own cells"),
              std::string::npos)
        << s.status().message();
  }
  // Far apart but under 2^20 cells in all (1997 × 5): evaluated (every detection is false).
  auto near = evaluate_map(draw({"#"}, {1990, 0}), wall_truth());
  ASSERT_TRUE(near) << near.status().message();
  EXPECT_EQ(near->false_positives.total, 1);
}

// The plain definition: the smallest squared distance to any feature.
Image<double> brute_force_distance(const Image<std::uint8_t>& f) {
  Image<double> out(f.width(), f.height(), kNoFeatureSquared);
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x)
      for (int v = 0; v < f.height(); ++v)
        for (int u = 0; u < f.width(); ++u)
          if (f(u, v) != 0) {
            out(x, y) =
                std::min(out(x, y), static_cast<double>((x - u) * (x - u) + (y - v) * (y - v)));
          }
  return out;
}

TEST(MapMetrics, DistanceTransformMatchesBruteForceOnRandomRasters) {
  std::mt19937 rng(7);
  const int sizes[][2] = {{1, 1}, {1, 9}, {13, 1}, {7, 5}, {31, 17}, {17, 33}, {45, 29}};
  for (const auto& size : sizes) {
    for (double density : {0.0, 0.01, 0.1, 0.5}) {
      Image<std::uint8_t> f(size[0], size[1], 0);
      std::bernoulli_distribution feature(density);
      for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) f(x, y) = feature(rng) ? 1 : 0;
      Image<double> fast;
      squared_distance_transform(f.view(), fast);
      const Image<double> ref = brute_force_distance(f);
      for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x) {
          if (ref(x, y) >= kNoFeatureSquared) {
            EXPECT_GE(fast(x, y), kNoFeatureSquared);
          } else {
            ASSERT_EQ(fast(x, y), ref(x, y))
                << size[0] << "x" << size[1] << " at " << x << "," << y << " density " << density;
          }
        }
    }
  }
}

}  // namespace
}  // namespace stereomap::mapping
