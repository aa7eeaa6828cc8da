#include "stereomap/vision/floor_removal.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "stereomap/vision/reference_stages.h"

namespace stereomap::vision {
namespace {

// The thesis's camera: 320×240, 90 mm baseline, optical centre 18.5" = 470 mm above the floor.
FloorGeometry thesis_camera(double tilt_deg) {
  FloorGeometry g;
  g.rig.intrinsics = {.fx = 400, .fy = 400, .cx = 159.5, .cy = 119.5, .width = 320, .height = 240};
  g.rig.baseline_mm = 90;
  g.mount.height_mm = 470;
  g.mount.tilt_rad = deg_to_rad(tilt_deg);
  return g;
}

// A scene rendered by casting a ray through every pixel, independently of the model under test:
// a flat floor, optionally a ceiling, and a box standing on the floor straight ahead.
enum class Surface { kNone, kFloor, kCeiling, kBox };
struct Rendered {
  Disparity disparity;
  Image<std::uint8_t> surface;  // Surface per pixel
  Image<float> height_mm;       // height above the floor of the point seen
};

struct Box {
  double distance_mm = 1500;  // front face, horizontally ahead of the camera
  double half_width_mm = 300;
  double height_mm = 400;
};

Rendered render(const FloorGeometry& g, const Box& box, double ceiling_mm) {
  const Intrinsics& in = g.rig.intrinsics;
  const double c = std::cos(g.mount.tilt_rad), s = std::sin(g.mount.tilt_rad);
  // World frame for the test: X right, Y ahead (horizontal), Z up; camera centre at Z = h.
  // Camera axes in it: x = (1, 0, 0); y (down) = (0, sin t, −cos t); z (optical) = (0, cos t, sin t).
  Rendered r{Disparity(in.width, in.height, 0), Image<std::uint8_t>(in.width, in.height, 0),
             Image<float>(in.width, in.height, 0.0f)};
  for (int v = 0; v < in.height; ++v) {
    for (int u = 0; u < in.width; ++u) {
      const double a = (u - in.cx) / in.fx, b = (v - in.cy) / in.fy;  // camera ray (a, b, 1)
      const double dx = a, dy = b * s + c, dz = -b * c + s;            // in the world
      double best = INFINITY;  // ray parameter = depth along the optical axis
      Surface hit = Surface::kNone;
      if (dz < 0) {
        best = g.mount.height_mm / -dz;
        hit = Surface::kFloor;
      }
      if (ceiling_mm > 0 && dz > 0) {
        const double t = (ceiling_mm - g.mount.height_mm) / dz;
        if (t < best) best = t, hit = Surface::kCeiling;
      }
      if (dy > 0) {
        const double t = box.distance_mm / dy;
        const double x = t * dx, z = g.mount.height_mm + t * dz;
        if (t < best && std::abs(x) <= box.half_width_mm && z >= 0 && z <= box.height_mm) {
          best = t, hit = Surface::kBox;
        }
      }
      if (hit == Surface::kNone) continue;
      const double d = in.fx * g.rig.baseline_mm / best;
      r.disparity(u, v) = static_cast<std::uint8_t>(std::min(255.0, std::round(d)));
      r.surface(u, v) = static_cast<std::uint8_t>(hit);
      r.height_mm(u, v) = static_cast<float>(g.mount.height_mm + best * dz);
    }
  }
  return r;
}

TEST(FloorRemoval, FloorDisparityOfALevelCameraFollowsTheFormula) {
  FloorGeometry g = thesis_camera(0);
  // Level camera: d = fx·B·(v − cy)/(fy·h) = 36000 · (v − 119.5) / (400 · 470).
  EXPECT_NEAR(floor_disparity_px(g, 219.5), 36000.0 * 100 / (400 * 470), 1e-9);
  EXPECT_NEAR(floor_disparity_px(g, 119.5), 0.0, 1e-12);  // the horizon through cy
  EXPECT_LT(floor_disparity_px(g, 50), 0.0);
  // Tilted up by t, the horizon moves down to cy + fy·tan t (row 190.03 for 10°).
  g.mount.tilt_rad = deg_to_rad(10);
  EXPECT_NEAR(floor_disparity_px(g, 119.5 + 400 * std::tan(deg_to_rad(10))), 0.0, 1e-9);
  auto model = FloorModel::create({}, g);
  ASSERT_TRUE(model.has_value()) << model.status().message();
  EXPECT_EQ(model->first_floor_row(), 191);
  EXPECT_EQ(model->max_removed_level(0), 0);
  EXPECT_EQ(model->max_removed_level(190), 0);
  // Row 239 at 10°: d_floor = 36000 · ((119.5/400)·cos 10° − sin 10°) / 470 = 9.23; with the
  // 50 mm obstacle height the threshold is 9.23 · 470/420 = 10.33, so levels 1..10 go.
  EXPECT_EQ(model->max_removed_level(239), 10);
  // Tilted up 20° (the thesis's open-area runs), the camera sees no floor at all.
  g.mount.tilt_rad = deg_to_rad(20);
  auto up = FloorModel::create({}, g);
  ASSERT_TRUE(up.has_value());
  EXPECT_EQ(up->first_floor_row(), 240);
  // The camera looking down 10°: the whole image below row cy − fy·tan 10° sees the floor.
  g.mount.tilt_rad = deg_to_rad(-10);
  EXPECT_NEAR(floor_disparity_px(g, 119.5 - 400 * std::tan(deg_to_rad(10))), 0.0, 1e-9);
}

TEST(FloorRemoval, ARenderedFloorIsRemovedCompletelyAndABoxOnItKept) {
  // Margin above min_obstacle_height within which a box pixel may go: the rendered disparity is
  // rounded to a level, i.e. up to 0.5 px off. Measured (the line printed below): the lowest box
  // pixel kept is 51.9 mm high at 0° and 58.1 mm at −10°; at 5° and 10° the box's foot is out of
  // view and its lowest visible pixel (161 / 296 mm) is kept. 30 mm of margin covers all four.
  constexpr double kMarginMm = 30;
  for (double tilt : {0.0, 5.0, 10.0, -10.0}) {
    const FloorGeometry g = thesis_camera(tilt);
    const FloorOptions options{.mode = FloorMode::kFloor, .tolerance_levels = 1.0,
                               .min_obstacle_height_mm = 50};
    Rendered scene = render(g, {}, 0);
    auto model = FloorModel::create(options, g);
    ASSERT_TRUE(model.has_value()) << model.status().message();
    Disparity out = scene.disparity;
    const FloorStats stats = remove_floor(*model, out.view());
    int floor_px = 0, floor_left = 0, box_px = 0, box_tall = 0, box_tall_kept = 0;
    double lowest_kept = INFINITY;
    for (int v = 0; v < out.height(); ++v) {
      for (int u = 0; u < out.width(); ++u) {
        const auto s = static_cast<Surface>(scene.surface(u, v));
        if (s == Surface::kFloor && scene.disparity(u, v) != 0) {
          ++floor_px;
          floor_left += out(u, v) != 0;
        }
        if (s == Surface::kBox) {
          ++box_px;
          if (out(u, v) != 0) lowest_kept = std::min<double>(lowest_kept, scene.height_mm(u, v));
          if (scene.height_mm(u, v) >= options.min_obstacle_height_mm + kMarginMm) {
            ++box_tall;
            box_tall_kept += out(u, v) != 0;
          }
        }
        if (out(u, v) != 0) {
          ASSERT_EQ(s, Surface::kBox) << u << "," << v << " tilt " << tilt;
        }
      }
    }
    SCOPED_TRACE(::testing::Message() << "tilt " << tilt << "°, lowest box pixel kept "
                                      << lowest_kept << " mm");
    EXPECT_GT(floor_px, 10000);
    EXPECT_EQ(floor_left, 0);
    EXPECT_GT(box_tall, 1000);
    EXPECT_EQ(box_tall_kept, box_tall);
    EXPECT_GE(lowest_kept, options.min_obstacle_height_mm);
    EXPECT_EQ(stats.ceiling_pixels_removed, 0);
    EXPECT_GE(stats.floor_pixels_removed, floor_px);
    std::printf("tilt %5.1f deg: lowest box pixel kept %.1f mm\n", tilt, lowest_kept);
  }
}

TEST(FloorRemoval, TheCeilingGoesOnlyInFloorAndCeilingMode) {
  const FloorGeometry g = thesis_camera(5);
  Rendered scene = render(g, {}, 2400);
  int ceiling_px = 0;
  for (int v = 0; v < scene.surface.height(); ++v) {
    for (int u = 0; u < scene.surface.width(); ++u) {
      ceiling_px += scene.surface(u, v) == static_cast<std::uint8_t>(Surface::kCeiling) &&
                    scene.disparity(u, v) != 0;
    }
  }
  ASSERT_GT(ceiling_px, 1000);
  for (FloorMode mode : {FloorMode::kFloor, FloorMode::kFloorAndCeiling}) {
    auto model = FloorModel::create({.mode = mode, .ceiling_height_mm = 2400}, g);
    ASSERT_TRUE(model.has_value()) << model.status().message();
    Disparity out = scene.disparity;
    const FloorStats stats = remove_floor(*model, out.view());
    int ceiling_left = 0, box_left = 0;
    for (int v = 0; v < out.height(); ++v) {
      for (int u = 0; u < out.width(); ++u) {
        const auto s = static_cast<Surface>(scene.surface(u, v));
        ceiling_left += s == Surface::kCeiling && out(u, v) != 0;
        box_left += s == Surface::kBox && out(u, v) != 0;
      }
    }
    EXPECT_GT(box_left, 1000);
    if (mode == FloorMode::kFloor) {
      EXPECT_EQ(ceiling_left, ceiling_px);
      EXPECT_EQ(stats.ceiling_pixels_removed, 0);
    } else {
      EXPECT_EQ(ceiling_left, 0);
      EXPECT_EQ(stats.ceiling_pixels_removed, ceiling_px);
    }
  }
}

TEST(FloorRemoval, OffModeRemovesNothing) {
  const FloorGeometry g = thesis_camera(0);
  Rendered scene = render(g, {}, 0);
  auto model = FloorModel::create({.mode = FloorMode::kOff}, g);
  ASSERT_TRUE(model.has_value());
  Disparity out = scene.disparity;
  EXPECT_EQ(remove_floor(*model, out.view()).pixels_removed(), 0);
  EXPECT_EQ(out, scene.disparity);
}

TEST(FloorRemoval, MatchesThePerPixelReferenceOnRandomCamerasAndImages) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> tilt(-30, 30), height(200, 1500), fx(150, 900),
      cy(0.3, 0.7), tol(0, 3), min_h(0, 150);
  std::uniform_int_distribution<int> level(0, 40);
  for (int trial = 0; trial < 200; ++trial) {
    FloorGeometry g;
    const int w = 17 + trial % 13, h = 31 + trial % 29;
    const double f = fx(rng);
    g.rig.intrinsics = {.fx = f, .fy = f * 1.01, .cx = w / 2.0, .cy = h * cy(rng), .width = w,
                        .height = h};
    g.rig.baseline_mm = 60 + trial;
    g.mount.height_mm = height(rng);
    g.mount.tilt_rad = deg_to_rad(tilt(rng));
    const FloorOptions o{.mode = trial % 2 ? FloorMode::kFloor : FloorMode::kFloorAndCeiling,
                         .tolerance_levels = tol(rng),
                         .min_obstacle_height_mm = min_h(rng),
                         .ceiling_height_mm = g.mount.height_mm + 1000};
    Disparity in(w, h, 0);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) in(x, y) = static_cast<std::uint8_t>(level(rng));
    }
    auto model = FloorModel::create(o, g);
    ASSERT_TRUE(model.has_value()) << model.status().message();
    Disparity got = in;
    const FloorStats stats = remove_floor(*model, got.view());
    const Disparity expected = reference::remove_floor(in.view(), o, g);
    ASSERT_EQ(got, expected) << "trial " << trial;
    int removed = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) removed += in(x, y) != got(x, y);
    }
    EXPECT_EQ(stats.pixels_removed(), removed);
  }
}

TEST(FloorRemoval, BadOptionsAndCamerasAreNamed) {
  EXPECT_TRUE(validate(FloorOptions{}).is_ok());
  EXPECT_EQ(validate(FloorOptions{.tolerance_levels = -1}).message(),
            "floor.tolerance_levels = -1: must be in [0, 255]");
  EXPECT_FALSE(validate(FloorOptions{.tolerance_levels = NAN}).is_ok());
  EXPECT_FALSE(validate(FloorOptions{.min_obstacle_height_mm = -5}).is_ok());

  auto message = [](const FloorOptions& o, const FloorGeometry& g) {
    auto m = FloorModel::create(o, g);
    return m.has_value() ? std::string("ok") : m.status().message();
  };
  FloorGeometry g = thesis_camera(0);
  EXPECT_EQ(message({}, g), "ok");
  FloorGeometry low = g;
  low.mount.height_mm = 0;
  EXPECT_EQ(message({}, low), "mount.height_mm = 0: must be > 0 for floor removal");
  EXPECT_EQ(message({.min_obstacle_height_mm = 470}, g),
            "floor.min_obstacle_height_mm = 470: must be below the camera (mount.height_mm = 470)");
  EXPECT_EQ(message({.mode = FloorMode::kFloorAndCeiling, .ceiling_height_mm = 300}, g),
            "floor.ceiling_height_mm = 300: must be above the camera (mount.height_mm = 470)");
  FloorGeometry steep = g;
  steep.mount.tilt_rad = deg_to_rad(90);
  EXPECT_EQ(message({}, steep), "mount.tilt_deg = 90: must be in (-90, 90)");
  FloorGeometry no_fy = g;
  no_fy.rig.intrinsics.fy = 0;
  EXPECT_EQ(message({}, no_fy), "rig.intrinsics.fy = 0: must be > 0");
  FloorGeometry no_rows = g;
  no_rows.rig.intrinsics.height = 0;
  EXPECT_EQ(message({}, no_rows), "rig.intrinsics.height = 0: must be in [1, 65535] (image rows)");
  // Off needs no camera beyond the number of rows.
  EXPECT_EQ(message({.mode = FloorMode::kOff}, low), "ok");
}

}  // namespace
}  // namespace stereomap::vision
