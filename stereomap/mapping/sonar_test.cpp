#include "stereomap/mapping/sonar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace stereomap::mapping {
namespace {

const GridGeometry kCells100{100};

SonarGrid single_forward_sonar(SonarOptions o = {}) {
  auto g = SonarGrid::create(kCells100, o, {SonarSensor{0, 0, 0}});
  EXPECT_TRUE(g.has_value()) << g.status().message();
  return *g;
}

TEST(SonarRing, P2at8HasSixteenSonarsFrontAndRearMirrored) {
  const auto ring = p2at8_sonar_ring();
  ASSERT_EQ(ring.size(), 16u);
  const double front_deg[8] = {90, 50, 30, 10, -10, -30, -50, -90};
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(rad_to_deg(ring[static_cast<std::size_t>(i)].yaw_rad), front_deg[i], 1e-9);
    EXPECT_GT(ring[static_cast<std::size_t>(i)].x_mm, 0);  // front half
    // Rear sonar 8 + i mirrors front sonar 7 - i through the robot's y axis.
    const SonarSensor& rear = ring[static_cast<std::size_t>(8 + i)];
    const SonarSensor& front = ring[static_cast<std::size_t>(7 - i)];
    EXPECT_LT(rear.x_mm, 0);
    EXPECT_NEAR(rear.y_mm, front.y_mm, 1e-9);
    EXPECT_NEAR(std::cos(rear.yaw_rad), -std::cos(front.yaw_rad), 1e-9);
    EXPECT_NEAR(std::sin(rear.yaw_rad), std::sin(front.yaw_rad), 1e-9);
  }
}

TEST(SonarGrid, ModelIsOccupiedOnTheArcEmptyInsideNeutralOutside) {
  const SonarGrid g = single_forward_sonar();
  const SonarOptions& o = g.options();
  const double half = deg_to_rad(15);
  EXPECT_NEAR(g.model_probability(2000, 2000, 0), o.occupied_probability, 1e-12);
  EXPECT_NEAR(g.model_probability(2000, 2000 + o.range_tolerance_mm, 0), 0.5, 1e-12);
  EXPECT_NEAR(g.model_probability(2000, 2000 - o.range_tolerance_mm, 0), 0.5, 1e-12);
  EXPECT_EQ(g.model_probability(2000, 2300, 0), 0.5);       // beyond the arc
  EXPECT_EQ(g.model_probability(2000, 1000, half * 1.01), 0.5);  // outside the cone
  EXPECT_NEAR(g.model_probability(2000, 100, 0), o.empty_probability, 1e-12);  // < min range
  // Halfway to the cone's edge the angular weight is 1 − 0.5² = 0.75.
  EXPECT_NEAR(g.model_probability(2000, 2000, half / 2),
              0.5 + 0.75 * (o.occupied_probability - 0.5), 1e-12);
  // Empty evidence fades towards the arc: weaker at 1.5 m than at 0.5 m.
  EXPECT_LT(g.model_probability(2000, 500, 0), g.model_probability(2000, 1500, 0));
  EXPECT_LT(g.model_probability(2000, 1500, 0), 0.5);
}

TEST(SonarGrid, AWallAheadIsOccupiedAtItsRangeAndFreeBeforeIt) {
  SonarGrid g = single_forward_sonar();
  const std::vector<double> reading{2000};
  for (int i = 0; i < 5; ++i) {
    auto st = g.update({50, 50, 0}, reading);
    ASSERT_TRUE(st.has_value());
    EXPECT_EQ(st->readings, 1);
  }
  // The sonar sits at (50, 50): the arc at x = 2050 is cell 20, the empty cone before it.
  EXPECT_GT(*g.probability({20, 0}), 0.9);
  for (int x = 1; x <= 15; ++x) EXPECT_LT(*g.probability({x, 0}), 0.196) << x;
  EXPECT_FALSE(g.known({23, 0}));   // beyond the arc
  EXPECT_FALSE(g.known({10, 5}));   // outside the 15° half-cone (26.6° off the axis)
  EXPECT_FALSE(g.known({-3, 0}));   // behind the sensor
}

TEST(SonarGrid, CorridorWallsFromTheWholeRing) {
  // A 1.5 m wide corridor along x (walls at y = ±750 mm); the robot drives 3 m down its middle
  // and each sonar reads the distance to the wall along its axis (no echo past 5 m).
  auto grid = SonarGrid::create(kCells100);
  ASSERT_TRUE(grid.has_value());
  const auto ring = grid->ring();
  for (int step = 0; step <= 30; ++step) {
    const Pose2D robot{step * 100.0, 0, 0};
    std::vector<double> ranges;
    for (const SonarSensor& s : ring) {
      const Pose2D p = robot.compose({s.x_mm, s.y_mm, s.yaw_rad});
      const double sn = std::sin(p.theta_rad);
      const double r = std::abs(sn) < 1e-9 ? INFINITY : ((sn > 0 ? 750 : -750) - p.y_mm) / sn;
      ranges.push_back(r < 5000 ? r : 0.0);
    }
    auto st = grid->update(robot, ranges);
    ASSERT_TRUE(st.has_value()) << st.status().message();
    EXPECT_EQ(st->readings + st->no_echo, 16);
  }
  // Wall rows are y = 7 (700..800) and y = -8 (-800..-700); the corridor's middle rows 0, -1.
  int wall = 0, wall_occupied = 0, middle = 0, middle_free = 0;
  for (int x = 0; x <= 30; ++x) {
    for (int y : {7, -8}) {
      ++wall;
      if (grid->probability({x, y}).value_or(0.5) > 0.65) ++wall_occupied;
    }
    for (int y : {0, -1}) {
      ++middle;
      if (grid->probability({x, y}).value_or(0.5) < 0.196) ++middle_free;
    }
  }
  // Measured with this set-up: every middle cell free; wall cells occupied from x = 3 on (56 of
  // 62): the first three columns are seen only by the rear and side sonars and stay uncertain.
  EXPECT_EQ(middle_free, middle);
  EXPECT_EQ(wall_occupied, 56);
  for (int x = 3; x <= 30; ++x) {
    EXPECT_GT(*grid->probability({x, 7}), 0.65) << x;
    EXPECT_GT(*grid->probability({x, -8}), 0.65) << x;
  }
}

TEST(SonarGrid, NoEchoIsIgnoredOrCarvesFreeSpaceAsConfigured) {
  SonarGrid ignore = single_forward_sonar();
  auto st = ignore.update({}, std::vector<double>{0});
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->no_echo, 1);
  EXPECT_EQ(st->cells, 0);
  EXPECT_TRUE(ignore.bounds().empty());
  SonarOptions o;
  o.no_echo = NoEchoMode::kFree;
  SonarGrid free_space = single_forward_sonar(o);
  ASSERT_TRUE(free_space.update({}, std::vector<double>{6000}).has_value());
  EXPECT_LT(*free_space.probability({10, 0}), 0.5);
  EXPECT_LT(*free_space.probability({45, 0}), 0.5);
  EXPECT_FALSE(free_space.known({52, 0}));
}

TEST(SonarGrid, BadReadingsAreCountedAndBadFramesRejected) {
  SonarGrid g = single_forward_sonar();
  auto st = g.update({}, std::vector<double>{100});  // below the 150 mm minimum
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->invalid, 1);
  EXPECT_EQ(g.update({}, std::vector<double>{std::nan("")})->invalid, 1);
  const auto wrong = g.update({}, std::vector<double>{1000, 2000});
  ASSERT_FALSE(wrong.has_value());
  EXPECT_NE(wrong.status().message().find("2 readings"), std::string::npos);
  EXPECT_FALSE(g.update({INFINITY, 0, 0}, std::vector<double>{1000}).has_value());
  SonarOptions o;
  o.cone_deg = 0;
  EXPECT_NE(validate(o).message().find("sonar.cone_deg = 0"), std::string::npos);
  EXPECT_FALSE(SonarGrid::create(kCells100, {}, {}).has_value());
}

TEST(SonarGrid, MergeAddsEvidence) {
  SonarGrid a = single_forward_sonar(), b = single_forward_sonar();
  ASSERT_TRUE(a.update({50, 50, 0}, std::vector<double>{2000}).has_value());
  ASSERT_TRUE(b.update({50, 50, 0}, std::vector<double>{2000}).has_value());
  const double once = *a.probability({20, 0});
  ASSERT_TRUE(a.merge(b).is_ok());
  const double odds = once / (1 - once);
  EXPECT_NEAR(*a.probability({20, 0}), odds * odds / (1 + odds * odds), 1e-5);
}

}  // namespace
}  // namespace stereomap::mapping
