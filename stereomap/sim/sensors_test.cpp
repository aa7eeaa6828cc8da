#include <gtest/gtest.h>

#include <cmath>

#include "stereomap/sim/sonar.h"
#include "stereomap/sim/trajectory.h"
#include "stereomap/sim/world.h"

namespace stereomap::sim {
namespace {

// One wall through (2000, 0) whose normal makes `incidence_deg` with the +x axis, and a ring of
// one transducer at the robot's centre facing forward.
Scene sonar_scene(double incidence_deg) {
  Scene s;
  Material m;
  m.name = "paint";
  s.materials = {m};
  const double a = deg_to_rad(incidence_deg);
  const Point2 c{2000, 0}, t{-std::sin(a), std::cos(a)};  // along the wall
  Wall w;
  w.points = {c - 8000.0 * t, c + 8000.0 * t};
  w.height_mm = 2500;
  w.material = "paint";
  s.walls = {w};
  s.floor.material = "paint";
  s.ceiling.present = false;
  s.path.waypoints_mm = {{0, 0}, {-100, 0}};
  s.sonar.transducers = {{0, 0, 0}};
  s.sonar.range_noise_mm = 0;
  return s;
}

double reading(const Scene& s) {
  auto world = World::build(s);
  EXPECT_TRUE(world.has_value()) << world.status().message();
  return sonar_readings(**world, s.sonar, {0, 0, 0}, 1, 0)[0];
}

TEST(Sonar, FacingAWallAtTwoMetresReadsTwoMetres) {
  EXPECT_NEAR(reading(sonar_scene(0)), 2000.0, 1e-6);
  // With range noise the mean stays at 2 m.
  Scene s = sonar_scene(0);
  s.sonar.range_noise_mm = 10;
  auto world = World::build(s);
  ASSERT_TRUE(world.has_value());
  double sum = 0;
  for (int f = 0; f < 400; ++f) sum += sonar_readings(**world, s.sonar, {0, 0, 0}, 9, f)[0];
  EXPECT_NEAR(sum / 400, 2000.0, 2.0);  // 10 mm / sqrt(400) = 0.5 mm standard error
}

TEST(Sonar, SeventyDegreeIncidenceGivesNoEchoWithSpecularLoss) {
  Scene s = sonar_scene(70);
  EXPECT_EQ(reading(s), kSonarNoEcho);
  s.sonar.specular = SpecularMode::kOff;
  // Without specular loss the nearest point of the wall within the cone answers: the ray at
  // +15° meets the wall at 2000·cos70 / cos(70 − 15) mm.
  EXPECT_NEAR(reading(s), 2000 * std::cos(deg_to_rad(70)) / std::cos(deg_to_rad(55)), 1.0);
  // At 20° incidence the echo comes back.
  EXPECT_NE(reading(sonar_scene(20)), kSonarNoEcho);
}

TEST(Sonar, RangeLimitsAndLowObstacles) {
  Scene s = sonar_scene(0);
  s.sonar.max_range_mm = 1500;
  EXPECT_EQ(reading(s), kSonarNoEcho);
  // A table top 1 m ahead, above the beam's spread there (250 ± 268 mm), does not answer; the
  // same slab lower does.
  Scene low = sonar_scene(0);
  Box b;
  b.footprint = {{1000, -200}, {1200, -200}, {1200, 200}, {1000, 200}};
  b.bottom_mm = 700;
  b.top_mm = 740;
  b.material = "paint";
  low.boxes = {b};
  EXPECT_NEAR(reading(low), 2000.0, 1e-6);
  low.boxes[0].bottom_mm = 400;
  low.boxes[0].top_mm = 440;
  EXPECT_NEAR(reading(low), 1000.0, 1e-6);
}

TEST(Sonar, PioneerRingHasSixteenTransducersAtTheThesisAngles) {
  const auto ring = SonarRing::pioneer_p2at8();
  ASSERT_EQ(ring.size(), 16u);
  std::vector<double> front;
  for (int i = 0; i < 8; ++i) front.push_back(ring[static_cast<std::size_t>(i)].yaw_deg);
  EXPECT_EQ(front, (std::vector<double>{90, 50, 30, 10, -10, -30, -50, -90}));
  for (int i = 8; i < 16; ++i) EXPECT_LT(ring[static_cast<std::size_t>(i)].x_mm, 0);
}

TEST(Trajectory, DrivesAtSpeedAndTurnsInPlace) {
  Path p;
  p.waypoints_mm = {{0, 0}, {3000, 0}, {3000, 1500}};
  p.speed_mm_s = 300;
  p.turn_rate_deg_s = 45;
  p.frame_rate_hz = 10;
  const auto t = sample_trajectory(p, {}, 1);
  // 10 s + 2 s turn + 5 s = 17 s: 171 frames at 10 Hz.
  ASSERT_EQ(t.size(), 171u);
  EXPECT_NEAR(t[1].truth.x_mm, 30.0, 1e-9);
  EXPECT_NEAR(t[100].truth.x_mm, 3000.0, 1e-9);
  EXPECT_NEAR(t[110].truth.theta_rad, kPi / 4, 1e-9);  // halfway through the turn
  EXPECT_NEAR(t[110].truth.x_mm, 3000.0, 1e-9);
  EXPECT_NEAR(t.back().truth.y_mm, 1500.0, 1e-9);
  EXPECT_NEAR(t.back().time_s, 17.0, 1e-9);
  for (const auto& s : t) {
    EXPECT_DOUBLE_EQ(s.odometry.x_mm, s.truth.x_mm);  // zero noise: perfect odometry
  }
  EXPECT_NEAR(path_duration_s(p), 17.0, 1e-9);
}

TEST(Trajectory, OdometryDriftsByTheConfiguredVariances) {
  Path p;
  p.waypoints_mm = {{0, 0}, {10000, 0}};
  OdometryNoise n;
  n.trans_var_mm2_per_m = 100;  // σ = 10 mm per sqrt(m)
  // Over many seeds the final x error has variance 100 mm²/m × 10 m = 1000 mm².
  double s2 = 0;
  const int runs = 300;
  for (int seed = 0; seed < runs; ++seed) {
    const auto t = sample_trajectory(p, n, static_cast<std::uint64_t>(seed));
    const double e = t.back().odometry.x_mm - t.back().truth.x_mm;
    s2 += e * e;
    EXPECT_NEAR(t.back().odometry.y_mm, 0.0, 1e-6);  // no heading noise configured
  }
  EXPECT_NEAR(s2 / runs, 1000.0, 250.0);  // the sample variance's sd is about 82 mm² here
  // Same seed, same drift.
  EXPECT_EQ(sample_trajectory(p, n, 4).back().odometry.x_mm,
            sample_trajectory(p, n, 4).back().odometry.x_mm);
}

}  // namespace
}  // namespace stereomap::sim
