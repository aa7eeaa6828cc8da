#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/renderer.h"
#include "stereomap/sim/test_scenes.h"
#include "stereomap/sim/trajectory.h"

namespace stereomap::sim {
namespace {

// A camera at the origin facing +x (mount offset 0), lit from above, in front of one long wall
// at x = distance_mm.
Scene wall_scene(double distance_mm, MaterialKind kind, double scale = 0) {
  Scene s;
  s.materials = {{"wall", kind, 0.5, 0, scale}, {"floor", MaterialKind::kCarpet, 0.3}};
  Wall w;
  w.points = {{distance_mm, -30000}, {distance_mm, 30000}};
  w.height_mm = 6000;
  w.material = "wall";
  s.walls = {w};
  s.floor.material = "floor";
  s.ceiling.present = false;
  s.lighting.ambient_lux = 200;
  Fixture f;
  f.center_mm = {distance_mm / 2, 0};
  f.height_mm = 3000;
  f.intensity_cd = 2000;
  s.lighting.fixtures = {f};
  s.path.waypoints_mm = {{0, 0}, {-100, 0}};
  s.path.robot_radius_mm = 0;
  s.camera.mount_offset_x_mm = 0;
  s.camera.sensor.noise = NoiseMode::kOff;
  return s;
}

Renderer make_renderer(const Scene& s, RenderOptions opt = {}) {
  auto world = World::build(s);
  EXPECT_TRUE(world.has_value()) << world.status().message();
  auto r = Renderer::create(*world, s.camera, opt);
  EXPECT_TRUE(r.has_value()) << r.status().message();
  return std::move(*r);
}

// The shift (px, sub-pixel) that best aligns right with left over the rows [y0, y1), by the
// minimum of the sum of squared differences and a parabola through its neighbours.
double measured_shift(const StereoRender& f, int y0, int y1, int max_shift) {
  std::vector<double> ssd(static_cast<std::size_t>(max_shift) + 1, 0.0);
  const int W = f.left.width();
  for (int d = 0; d <= max_shift; ++d) {
    double sum = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = max_shift; x < W; ++x) {
        const double e = double(f.left(x, y)) - double(f.right(x - d, y));
        sum += e * e;
      }
    ssd[static_cast<std::size_t>(d)] = sum;
  }
  int best = 1;
  for (int d = 1; d < max_shift; ++d)
    if (ssd[static_cast<std::size_t>(d)] < ssd[static_cast<std::size_t>(best)]) best = d;
  const double a = ssd[static_cast<std::size_t>(best - 1)], b = ssd[static_cast<std::size_t>(best)],
               c = ssd[static_cast<std::size_t>(best + 1)];
  return best + 0.5 * (a - c) / (a - 2 * b + c);
}

TEST(Renderer, FrontoParallelWallHasDisparityFBOverZ) {
  for (double Z : {1500.0, 3000.0}) {
    Scene s = wall_scene(Z, MaterialKind::kPoster, 40);
    Renderer r = make_renderer(s);
    StereoRender f;
    r.render({0, 0, 0}, 1, 0, f);
    const double expected = r.rig().intrinsics.fx * r.rig().baseline_mm / Z;
    int wall_pixels = 0;
    for (int y = 0; y < f.disparity.height(); ++y)
      for (int x = 0; x < f.disparity.width(); ++x) {
        if (f.left_hits[static_cast<std::size_t>(y * f.disparity.width() + x)].kind != HitKind::kSide) continue;
        ++wall_pixels;
        ASSERT_NEAR(f.disparity(x, y), expected, 1e-4) << x << "," << y;
        ASSERT_NEAR(f.depth_mm(x, y), Z, 1e-2);
      }
    EXPECT_GT(wall_pixels, 320 * 240 / 2);
    // The images really are shifted by that disparity: rows 20..100 are all wall.
    const double shift = measured_shift(f, 20, 100, 40);
    std::printf("wall at %.0f mm: fx·B/Z %.4f px, image shift %.4f px\n", Z, expected, shift);
    EXPECT_NEAR(shift, expected, 0.1) << "Z = " << Z;
  }
}

// Autocorrelation peak of the rows [y0, y1) over lags [lo, hi]: the pattern's period in pixels.
double row_period(const Image<float>& img, int y0, int y1, int lo, int hi) {
  double best = -1e300;
  int best_lag = lo;
  std::vector<double> score(static_cast<std::size_t>(hi) + 2, 0.0);
  for (int lag = lo - 1; lag <= hi + 1; ++lag) {
    double sum = 0;
    for (int y = y0; y < y1; ++y) {
      double mean = 0;
      for (int x = 0; x < img.width(); ++x) mean += img(x, y);
      mean /= img.width();
      for (int x = 0; x + lag < img.width(); ++x) sum += (img(x, y) - mean) * (img(x + lag, y) - mean);
    }
    score[static_cast<std::size_t>(lag)] = sum;
  }
  for (int lag = lo; lag <= hi; ++lag) {
    if (score[static_cast<std::size_t>(lag)] > best) {
      best = score[static_cast<std::size_t>(lag)];
      best_lag = lag;
    }
  }
  const double a = score[static_cast<std::size_t>(best_lag - 1)], b = best,
               c = score[static_cast<std::size_t>(best_lag + 1)];
  return best_lag + 0.5 * (a - c) / (a - 2 * b + c);
}

TEST(Renderer, TexturesKeepTheirWorldSizeWithDistance) {
  // Bricks repeat every 215 mm along a course: f·215/Z pixels in the image.
  double periods[2];
  const double Zs[2] = {1000.0, 2000.0};
  for (int k = 0; k < 2; ++k) {
    Scene s = wall_scene(Zs[k], MaterialKind::kBrick, 215);
    Renderer r = make_renderer(s);
    StereoRender f;
    r.render({0, 0, 0}, 1, 0, f);
    const double expected = r.rig().intrinsics.fx * 215.0 / Zs[k];
    periods[k] = row_period(f.left_radiance, 40, 80, static_cast<int>(expected * 0.7),
                            static_cast<int>(expected * 1.3));
    std::printf("bricks at %.0f mm: period %.2f px, f·215/Z %.2f px\n", Zs[k], periods[k], expected);
    EXPECT_NEAR(periods[k], expected, 0.03 * expected) << "Z = " << Zs[k];
  }
  EXPECT_NEAR(periods[0] / periods[1], 2.0, 0.06);
}

TEST(Renderer, SameSeedSameBytesOtherSeedOtherNoise) {
  auto scene = testing::corridor_looking_ahead();
  ASSERT_TRUE(scene.has_value());
  scene->camera.width = 96;
  scene->camera.height = 72;
  Renderer r1 = make_renderer(*scene), r2 = make_renderer(*scene);
  StereoRender a, b, c;
  const Pose2D pose{0, 2000, kPi / 2};
  r1.render(pose, 7, 3, a);
  r2.render(pose, 7, 3, b);
  r2.render(pose, 8, 3, c);
  EXPECT_TRUE(a.left == b.left);
  EXPECT_TRUE(a.right == b.right);
  EXPECT_FALSE(a.left == c.left);
  EXPECT_TRUE(a.left_radiance == c.left_radiance);  // the scene is the same, only the noise differs
}

// Random walls and boxes around a camera at the origin (none closer than 600 mm).
Scene random_scene(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Scene s;
  s.materials = {{"a", MaterialKind::kBrick, 0.4}, {"b", MaterialKind::kPoster, 0.5},
                 {"c", MaterialKind::kCarpet, 0.3}, {"d", MaterialKind::kTile, 0.5}};
  for (int i = 0; i < 6; ++i) {
    Wall w;
    const double a = kPi * U(rng), r = 2500 + 1500 * U(rng);
    const Point2 c{r * std::cos(a), r * std::sin(a)};
    const Point2 t{-std::sin(a + 0.5 * U(rng)), std::cos(a + 0.5 * U(rng))};
    w.points = {c - (1500.0 + 800 * U(rng)) * t, c + (1500.0 + 800 * U(rng)) * t};
    w.height_mm = 1500 + 1000 * U(rng);
    w.material = s.materials[static_cast<std::size_t>(i % 2)].name;
    w.baseboard_height_mm = 120;
    w.baseboard_material = s.materials[3].name;
    s.walls.push_back(w);
  }
  for (int i = 0; i < 6; ++i) {
    Box b;
    const double a = kPi * U(rng), r = 1400 + 500 * U(rng);
    const Point2 c{r * std::cos(a), r * std::sin(a)};
    const double h = 150 + 100 * U(rng);
    b.footprint = {{c.x - h, c.y - h}, {c.x + h, c.y - h}, {c.x + h, c.y + h}, {c.x - h, c.y + h}};
    b.bottom_mm = i % 3 == 0 ? 500 : 0;
    b.top_mm = 300 + 900 * (0.5 + 0.5 * U(rng)) + b.bottom_mm;
    b.material = s.materials[static_cast<std::size_t>(2 + i % 2)].name;
    b.top_material = s.materials[1].name;
    s.boxes.push_back(b);
  }
  s.floor.material = "c";
  s.ceiling = {true, 2600, s.materials[3].name};
  Fixture f;
  f.center_mm = {0, 0};
  s.lighting.fixtures = {f};
  s.path.waypoints_mm = {{0, 0}, {-10, 0}};
  s.path.robot_radius_mm = 0;
  s.camera.mount_offset_x_mm = 0;
  s.camera.width = 37;   // odd sizes on purpose
  s.camera.height = 29;
  s.camera.sensor.noise = NoiseMode::kOn;
  return s;
}

void expect_same(const StereoRender& a, const StereoRender& b) {
  EXPECT_TRUE(a.left_radiance == b.left_radiance);
  EXPECT_TRUE(a.right_radiance == b.right_radiance);
  EXPECT_TRUE(a.left == b.left);
  EXPECT_TRUE(a.right == b.right);
  EXPECT_TRUE(a.disparity == b.disparity);
  EXPECT_TRUE(a.depth_mm == b.depth_mm);
  EXPECT_TRUE(a.right_disparity == b.right_disparity);
  ASSERT_EQ(a.left_hits.size(), b.left_hits.size());
  for (std::size_t i = 0; i < a.left_hits.size(); ++i) {
    ASSERT_EQ(a.left_hits[i].kind, b.left_hits[i].kind) << i;
    ASSERT_EQ(a.left_hits[i].x_mm, b.left_hits[i].x_mm) << i;
    ASSERT_EQ(a.left_hits[i].y_mm, b.left_hits[i].y_mm) << i;
    ASSERT_EQ(a.left_hits[i].in_map, b.left_hits[i].in_map) << i;
  }
}

TEST(Renderer, FastPathsMatchTheBruteForceReferenceExactly) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    for (double tilt : {0.0, 13.0, -7.0}) {
      Scene s = random_scene(seed);
      s.camera.tilt_deg = tilt;
      auto world = World::build(s);
      ASSERT_TRUE(world.has_value()) << world.status().message();
      std::vector<RenderPath> paths = {RenderPath::kBruteForce, RenderPath::kPerSample};
      if (tilt == 0.0) paths.push_back(RenderPath::kColumns);
      std::vector<StereoRender> out(paths.size());
      for (std::size_t k = 0; k < paths.size(); ++k) {
        auto r = Renderer::create(*world, s.camera, {paths[k], RightTruth::kOn});
        ASSERT_TRUE(r.has_value());
        for (double yaw : {0.3 * seed, 0.3 * seed + 2.0}) r->render({0, 0, yaw}, 5, 1, out[k]);
      }
      for (std::size_t k = 1; k < paths.size(); ++k) {
        char what[96];
        std::snprintf(what, sizeof what, "seed %u tilt %.0f path %zu", seed, tilt, k);
        SCOPED_TRACE(what);
        expect_same(out[0], out[k]);
      }
    }
  }
}

TEST(Renderer, ColumnsPathNeedsALevelCamera) {
  Scene s = wall_scene(2000, MaterialKind::kPaint);
  s.camera.tilt_deg = 5;
  auto world = World::build(s);
  ASSERT_TRUE(world.has_value());
  auto r = Renderer::create(*world, s.camera, {RenderPath::kColumns, RightTruth::kOff});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.status().message(), "render.path = columns: needs a level camera (camera.tilt_deg = 0)");
}

// Warps the right image to the left view by the left ground-truth disparity and compares, over
// pixels visible in both views away from depth edges. Returns the RMS difference in DN.
double warp_rms(const StereoRender& f, const Image<std::uint8_t>& left,
                const Image<std::uint8_t>& right, int* count) {
  const int W = f.disparity.width(), H = f.disparity.height();
  double sum = 0;
  int n = 0;
  for (int y = 2; y < H - 2; ++y) {
    for (int x = 2; x < W - 2; ++x) {
      const float d = f.disparity(x, y);
      if (!(d > 0)) continue;
      float lo = d, hi = d;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          lo = std::min(lo, f.disparity(x + dx, y + dy));
          hi = std::max(hi, f.disparity(x + dx, y + dy));
        }
      if (hi - lo > 1.0f) continue;  // a depth edge: pixels there mix two surfaces
      // Linear interpolation cannot reproduce a pixel-integrated step, and saturated pixels are
      // not linear: compare where the image is smooth at the pixel scale, on surfaces nearer
      // than 4.5 m (d >= 5 px) where a stereo matcher works.
      if (d < 5.0f || left(x, y) >= 250) continue;
      if (std::abs(int(left(x + 1, y)) - int(left(x - 1, y))) > 16) continue;
      const double xr = static_cast<double>(x) - static_cast<double>(d);
      if (xr < 2 || xr > W - 3) continue;
      const int x0 = static_cast<int>(std::floor(xr));
      // Occluded in the right view: its own ground truth disagrees.
      if (std::abs(f.right_disparity(x0, y) - d) > 0.5 && std::abs(f.right_disparity(x0 + 1, y) - d) > 0.5) continue;
      const double a = xr - x0;
      const double r = (1 - a) * right(x0, y) + a * right(x0 + 1, y);
      const double e = left(x, y) - r;
      sum += e * e;
      ++n;
    }
  }
  *count = n;
  return std::sqrt(sum / std::max(n, 1));
}

TEST(Renderer, WarpingRightByTruthReproducesLeftWithinTheNoise) {
  auto scene = testing::corridor_looking_ahead();
  ASSERT_TRUE(scene.has_value());
  const Pose2D pose{0, 4000, kPi / 2};
  Scene clean = *scene;
  clean.camera.sensor.noise = NoiseMode::kOff;
  auto world = World::build(*scene);
  ASSERT_TRUE(world.has_value());
  auto noisy_r = Renderer::create(*world, scene->camera, {RenderPath::kAuto, RightTruth::kOn});
  auto clean_r = Renderer::create(*world, clean.camera, {RenderPath::kAuto, RightTruth::kOn});
  ASSERT_TRUE(noisy_r.has_value() && clean_r.has_value());
  StereoRender noisy, ref;
  noisy_r->render(pose, 3, 0, noisy);
  clean_r->render(pose, 3, 0, ref);
  // The noise level: noisy minus clean, same exposure.
  ASSERT_EQ(noisy.exposure_ms, ref.exposure_ms);
  double s2 = 0;
  for (int y = 0; y < noisy.left.height(); ++y)
    for (int x = 0; x < noisy.left.width(); ++x) {
      const double e = double(noisy.left(x, y)) - double(ref.left(x, y));
      s2 += e * e;
    }
  const double sigma = std::sqrt(s2 / (noisy.left.width() * noisy.left.height()));
  int n_clean = 0, n_noisy = 0;
  const double rms_clean = warp_rms(ref, ref.left, ref.right, &n_clean);
  const double rms_noisy = warp_rms(noisy, noisy.left, noisy.right, &n_noisy);
  EXPECT_GT(n_noisy, 320 * 240 / 2);
  // Measured (docs/simulator.md#accuracy): sigma 0.87 DN, clean residual 0.40 DN, noisy
  // residual 1.28 DN = sqrt(2 sigma² + clean²) within rounding.
  EXPECT_GT(sigma, 0.3);
  EXPECT_LT(rms_clean, 0.6);
  EXPECT_LT(rms_noisy, std::sqrt(2 * sigma * sigma + rms_clean * rms_clean) + 0.15);
  RecordProperty("sigma_dn", std::to_string(sigma));
  RecordProperty("warp_rms_clean_dn", std::to_string(rms_clean));
  RecordProperty("warp_rms_noisy_dn", std::to_string(rms_noisy));
  std::printf("warp: sigma %.3f DN, clean residual %.3f DN, noisy %.3f DN over %d px\n", sigma,
              rms_clean, rms_noisy, n_noisy);
}

TEST(Renderer, LowLightMeansLowSignalToNoise) {
  // The same view at full and at 1/50 light: auto exposure brings the mean back up by
  // exposure and gain, but the relative noise grows.
  auto scene = testing::corridor_looking_ahead();
  ASSERT_TRUE(scene.has_value());
  double rel_noise[2];
  for (int k = 0; k < 2; ++k) {
    Scene s = *scene;
    s.lighting.level = k == 0 ? 1.0 : 0.02;
    Scene c = s;
    c.camera.sensor.noise = NoiseMode::kOff;
    auto world = World::build(s);
    ASSERT_TRUE(world.has_value());
    auto rn = Renderer::create(*world, s.camera);
    auto rc = Renderer::create(*world, c.camera);
    StereoRender a, b;
    rn->render({0, 3000, kPi / 2}, 1, 0, a);
    rc->render({0, 3000, kPi / 2}, 1, 0, b);
    double s2 = 0, mean = 0;
    for (int y = 0; y < a.left.height(); ++y)
      for (int x = 0; x < a.left.width(); ++x) {
        const double e = double(a.left(x, y)) - double(b.left(x, y));
        s2 += e * e;
        mean += b.left(x, y);
      }
    const double n = a.left.width() * a.left.height();
    rel_noise[k] = std::sqrt(s2 / n) / (mean / n);
    std::printf("light %.2f: exposure %.1f ms gain %.2f noise %.3f DN mean %.1f DN\n",
                s.lighting.level, a.exposure_ms, a.gain, std::sqrt(s2 / n), mean / n);
    if (k == 1) {
      EXPECT_GT(a.gain, 1.0);
    }
  }
  // Measured (docs/simulator.md#accuracy): 0.91 DN at full light, 1.83 DN at 1/50.
  EXPECT_GT(rel_noise[1], 1.6 * rel_noise[0]);
}

}  // namespace
}  // namespace stereomap::sim
