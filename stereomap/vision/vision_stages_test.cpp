#include "stereomap/vision/vision_stages.h"

#include <gtest/gtest.h>

#include <set>
#include <tuple>

#include "stereomap/core/test_status.h"
#include "stereomap/vision/test_images.h"

namespace stereomap::vision {
namespace {

using testing::parse_levels;

TEST(VisionPresets, ThesisPresetsCarryTheExperimentsSettingsWithFloorRemovalOff) {
  struct Expect {
    const char* name;
    int s, m, p, v;
  };
  for (const Expect& e : {Expect{"corridor", 10, 17, 5, 1}, Expect{"lowlight", 5, 10, 5, 1},
                          Expect{"open-area", 10, 9, 5, 1}}) {
    auto o = vision_preset(e.name);
    ASSERT_TRUE(o.has_value()) << e.name;
    EXPECT_EQ(o->floor.mode, FloorMode::kOff) << e.name;
    EXPECT_EQ(o->spikes.max_run, e.s) << e.name;
    EXPECT_EQ(o->meld.mask_level, e.m) << e.name;
    EXPECT_EQ(o->meld.proximity_px, e.p) << e.name;
    EXPECT_EQ(o->meld.variance_levels, e.v) << e.name;
    EXPECT_EQ(o->labels.min_level, e.m) << e.name;
    EXPECT_TRUE(validate(*o).is_ok());
  }
  auto d = vision_preset("default");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->floor.mode, FloorMode::kFloor);
  EXPECT_EQ(d->spikes.max_run, 10);
  EXPECT_EQ(d->meld.mask_level, 17);
  EXPECT_EQ(d->labels.min_level, 17);
  EXPECT_EQ(vision_preset_names().size(), 4u);
  for (std::string_view n : vision_preset_names()) EXPECT_TRUE(vision_preset(n).has_value()) << n;
}

TEST(VisionPresets, UnknownNamesListTheKnownOnes) {
  EXPECT_EQ(error_message(vision_preset("hallway")),
            "preset = 'hallway': unknown; known presets: corridor, default, lowlight, open-area");
}

TEST(VisionStages, ValidateReportsTheFirstBadStageOption) {
  VisionOptions o;
  o.spikes.max_run = -2;
  EXPECT_EQ(validate(o).message(), "spikes.max_run = -2: must be in [0, 254]");
  EXPECT_EQ(error_message(VisionStages::create(o)), "spikes.max_run = -2: must be in [0, 254]");
}

// A 40×40 scene at D = 20: a near box (level 19) cut in two by a 2-row gap (halves of 14 and
// 16 rows, taller than s = 10), a far box (level 12, masked away at m = 17), and a 1-row streak
// of level 18 (a spike).
Disparity scene() {
  Disparity img(40, 40, 0);
  for (int y = 4; y < 36; ++y) {
    if (y == 18 || y == 19) continue;
    for (int x = 4; x < 14; ++x) img(x, y) = 19;
  }
  for (int y = 8; y < 31; ++y) {
    for (int x = 20; x < 30; ++x) img(x, y) = 12;
  }
  for (int x = 15; x < 38; ++x) img(x, 37) = 18;
  return img;
}

TEST(VisionStages, TheThesisChainFindsTheNearBoxAsOnePlane) {
  auto options = vision_preset("corridor");
  ASSERT_TRUE(options.has_value());
  const Disparity img = scene();
  auto result = run_vision_stages(*options, img.view());
  ASSERT_TRUE(result.has_value()) << result.status().message();
  ASSERT_EQ(result->planes.size(), 1u);
  const Plane& p = result->planes[0];
  EXPECT_EQ(p.level, 19);
  EXPECT_EQ((std::array{p.min_x, p.max_x, p.min_y, p.max_y}), (std::array{4, 13, 4, 35}));
  EXPECT_EQ(p.pixel_count, 320);  // melding filled the 2-row gap
  const VisionStats& s = result->stats;
  EXPECT_FALSE(s.floor.has_value());
  EXPECT_EQ(s.spikes.pixels_erased, 23);   // the streak
  EXPECT_EQ(s.meld.pixels_melded, 20);     // 2 rows × 10 columns
  EXPECT_EQ(s.meld.pixels_masked, 230);    // the far box
  EXPECT_EQ(s.labels.objects, 1);
  EXPECT_EQ(s.planes.planes, 1);
  EXPECT_EQ(s.width, 40);
  EXPECT_FALSE(result->intermediates.has_value());
}

TEST(VisionStages, RunsStagesInOrderAndKeepsEachIntermediate) {
  VisionOptions o = *vision_preset("corridor");
  o.planes.shape = PlaneShape::kRectangleAndHull;
  Disparity img = testing::random_levels(61, 47, 20, 3, 14, 0.2);
  auto stages = VisionStages::create(o);
  ASSERT_TRUE(stages.has_value());
  EXPECT_FALSE(stages->removes_floor());
  std::vector<std::pair<VisionStage, StageEvent>> events;
  VisionResult result;
  ASSERT_TRUE(stages->run(img.view(), result, KeepIntermediates::kYes,
                          [&](VisionStage s, StageEvent e) { events.emplace_back(s, e); })
                  .is_ok());
  // Floor removal has no camera here, so it does not run and is not reported.
  std::vector<std::pair<VisionStage, StageEvent>> expected;
  for (VisionStage s : {VisionStage::kSpikes, VisionStage::kMeld, VisionStage::kLabels,
                        VisionStage::kPlanes}) {
    expected.emplace_back(s, StageEvent::kBegin);
    expected.emplace_back(s, StageEvent::kEnd);
  }
  EXPECT_EQ(events, expected);

  // The same, stage by stage.
  ASSERT_TRUE(result.intermediates.has_value());
  const VisionIntermediates& im = *result.intermediates;
  EXPECT_EQ(im.input, img);
  EXPECT_EQ(im.after_floor, img);
  Disparity work = img;
  const auto spikes = smooth_spikes(o.spikes, work.view());
  EXPECT_EQ(im.after_spikes, work);
  EXPECT_EQ(result.stats.spikes.pixels_erased, spikes.pixels_erased);
  const auto meld = meld_and_mask(o.meld, work.view());
  EXPECT_EQ(im.after_meld, work);
  EXPECT_EQ(result.stats.meld.pixels_changed(), meld.pixels_changed());
  Labelling l;
  label_objects(o.labels, work.view(), l);
  EXPECT_EQ(result.labelling.labels, l.labels);
  std::vector<Plane> planes;
  fit_planes(o.planes, l, planes);
  ASSERT_EQ(result.planes.size(), planes.size());
  for (std::size_t i = 0; i < planes.size(); ++i) {
    EXPECT_EQ(result.planes[i].level, planes[i].level);
    EXPECT_EQ(result.planes[i].pixel_count, planes[i].pixel_count);
    EXPECT_EQ(result.planes[i].hull, planes[i].hull);
  }

  // A second frame through the same object reuses the buffers and drops the intermediates
  // when they are not asked for.
  ASSERT_TRUE(stages->run(img.view(), result).is_ok());
  EXPECT_FALSE(result.intermediates.has_value());
  EXPECT_EQ(result.planes.size(), planes.size());
}

TEST(VisionStages, NoStageCreatesAValueThatWasNotInItsInput) {
  for (std::uint32_t seed = 900; seed < 915; ++seed) {
    VisionOptions o = *vision_preset("open-area");
    Disparity img = testing::random_levels(73, 51, 20, seed, 12, 0.25);
    auto result = run_vision_stages(o, img.view(), {}, KeepIntermediates::kYes);
    ASSERT_TRUE(result.has_value());
    const auto& im = *result->intermediates;
    const ConstDisparityView chain[] = {im.input.view(), im.after_floor.view(),
                                        im.after_spikes.view(), im.after_meld.view()};
    for (int k = 1; k < 4; ++k) {
      std::set<int> before;
      for (int y = 0; y < img.height(); ++y) {
        for (int x = 0; x < img.width(); ++x) before.insert(chain[k - 1](x, y));
      }
      before.insert(0);
      for (int y = 0; y < img.height(); ++y) {
        for (int x = 0; x < img.width(); ++x) ASSERT_TRUE(before.count(chain[k](x, y)));
      }
    }
    for (const Plane& p : result->planes) EXPECT_GE(p.level, o.meld.mask_level);
  }
}

TEST(VisionStages, FloorRemovalRunsWithACameraAndChecksTheImageHeight) {
  FloorGeometry g;
  g.rig.intrinsics = {.fx = 40, .fy = 40, .cx = 19.5, .cy = 19.5, .width = 40, .height = 40};
  g.rig.baseline_mm = 90;
  g.mount.height_mm = 470;
  VisionOptions o;  // default: floor removal on
  auto stages = VisionStages::create(o, g);
  ASSERT_TRUE(stages.has_value()) << stages.status().message();
  EXPECT_TRUE(stages->removes_floor());
  VisionResult result;
  const Disparity img = scene();
  ASSERT_TRUE(stages->run(img.view(), result).is_ok());
  ASSERT_TRUE(result.stats.floor.has_value());
  Disparity wrong(40, 31, 0);
  const Status st = stages->run(wrong.view(), result);
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(), "disparity image has 31 rows, the camera (rig.intrinsics.height) 40");
  // With the floor mode off, the camera is not used.
  o.floor.mode = FloorMode::kOff;
  auto off = VisionStages::create(o, g);
  ASSERT_TRUE(off.has_value());
  EXPECT_FALSE(off->removes_floor());
  // A bad camera is reported by create().
  g.mount.height_mm = -1;
  o.floor.mode = FloorMode::kFloor;
  EXPECT_EQ(VisionStages::create(o, g).status().message(),
            "mount.height_mm = -1: must be > 0 for floor removal");
}

TEST(VisionStages, EmptyAndAllZeroImagesGiveNoPlanes) {
  for (Disparity img : {Disparity(), Disparity(13, 0), Disparity(17, 9, 0)}) {
    auto result = run_vision_stages(VisionOptions{}, img.view(), {}, KeepIntermediates::kYes);
    ASSERT_TRUE(result.has_value());
    EXPECT_TRUE(result->planes.empty());
    EXPECT_EQ(result->stats.spikes.pixels_erased, 0);
    EXPECT_EQ(result->stats.meld.pixels_changed(), 0);
    EXPECT_EQ(result->stats.labels.objects, 0);
    EXPECT_EQ(result->labelling.labels.width(), img.width());
  }
}

TEST(VisionStages, StageNames) {
  std::set<std::string_view> names;
  for (VisionStage s : kVisionStages) names.insert(stage_name(s));
  EXPECT_EQ(names, (std::set<std::string_view>{"floor", "hss", "meld", "labels", "planes"}));
  EXPECT_EQ(floor_mode_name(FloorMode::kOff), "off");
  EXPECT_EQ(floor_mode_name(FloorMode::kFloor), "floor");
  EXPECT_EQ(floor_mode_name(FloorMode::kFloorAndCeiling), "floor+ceiling");
  EXPECT_EQ(plane_shape_name(PlaneShape::kRectangle), "rectangle");
  EXPECT_EQ(plane_shape_name(PlaneShape::kRectangleAndHull), "hull");
}

}  // namespace
}  // namespace stereomap::vision

namespace stereomap::vision {
namespace {

Image<std::uint16_t> times16(ConstDisparityView levels, int offset = 0) {
  Image<std::uint16_t> out(levels.width(), levels.height());
  for (int y = 0; y < levels.height(); ++y) {
    for (int x = 0; x < levels.width(); ++x) {
      const int v = levels(x, y);
      // A fraction that still rounds to the level, varying over the image.
      const int frac = offset == 0 ? 0 : ((x * 7 + y * 3) % (2 * offset + 1)) - offset;
      out(x, y) = static_cast<std::uint16_t>(v == 0 ? 0 : 16 * v + frac);
    }
  }
  return out;
}

TEST(VisionStages, LevelBinsOnSixteenthsGiveTheLevelRunsPlanes) {
  FloorGeometry g;
  g.rig.intrinsics = {.fx = 40, .fy = 40, .cx = 36, .cy = 10, .width = 73, .height = 51};
  g.rig.baseline_mm = 90;
  g.mount.height_mm = 470;
  for (std::uint32_t seed = 40; seed < 52; ++seed) {
    VisionOptions o = *vision_preset(seed % 2 ? "open-area" : "default");
    o.bins.mode = BinMode::kLevels;
    auto stages = VisionStages::create(o, g, {.max_disparity = 20, .camera = {}});
    ASSERT_TRUE(stages.has_value());
    const Disparity img = testing::random_levels(73, 51, 20, seed, 12, 0.25);
    VisionResult by_levels, by_bins;
    ASSERT_TRUE(stages->run(img.view(), by_levels).is_ok());
    // Fractions of up to ±7/16 round to the same levels: the same objects.
    const Image<std::uint16_t> fine = times16(img.view(), seed % 3 == 0 ? 0 : 7);
    ASSERT_TRUE(stages->run_subpixel(fine.view(), by_bins).is_ok());
    EXPECT_EQ(by_bins.labelling.labels, by_levels.labelling.labels) << seed;
    ASSERT_EQ(by_bins.planes.size(), by_levels.planes.size()) << seed;
    EXPECT_EQ(by_bins.stats.meld.pixels_changed(), by_levels.stats.meld.pixels_changed());
    EXPECT_EQ(by_bins.stats.floor.has_value(), by_levels.stats.floor.has_value());
    for (std::size_t i = 0; i < by_bins.planes.size(); ++i) {
      const Plane& a = by_bins.planes[i];
      const Plane& b = by_levels.planes[i];
      EXPECT_EQ(a.level, b.level);
      EXPECT_EQ(std::tie(a.min_x, a.max_x, a.min_y, a.max_y, a.pixel_count),
                std::tie(b.min_x, b.max_x, b.min_y, b.max_y, b.pixel_count));
      EXPECT_EQ(b.disparity_px, b.level);
      EXPECT_NEAR(a.disparity_px, a.level, 7.0 / 16 + 1e-12);
      if (seed % 3 == 0) {
        EXPECT_EQ(a.disparity_px, a.level);
      }
    }
  }
}

TEST(VisionStages, SubpixelPlanesCarryTheMeanAndSpreadOfTheirPixels) {
  VisionOptions o;
  o.floor.mode = FloorMode::kOff;
  o.spikes.max_run = 0;
  o.meld.mask_level = 1;
  o.labels.min_level = 1;
  o.bins = {.mode = BinMode::kFixed, .step_px = 0.5};
  auto stages = VisionStages::create(o, {}, {.max_disparity = 20, .camera = {}});
  ASSERT_TRUE(stages.has_value());
  // A 20×10 block of 10 px and 10.125 px in a checkerboard: one bin (20), one plane.
  Image<std::uint16_t> img(30, 14, 0);
  for (int y = 2; y < 12; ++y) {
    for (int x = 5; x < 25; ++x) img(x, y) = (x + y) % 2 ? 160 : 162;
  }
  VisionResult r;
  ASSERT_TRUE(stages->run_subpixel(img.view(), r).is_ok());
  ASSERT_EQ(r.planes.size(), 1u);
  EXPECT_EQ(r.planes[0].level, 20);
  EXPECT_DOUBLE_EQ(r.planes[0].disparity_px, 10.0625);
  EXPECT_DOUBLE_EQ(r.planes[0].disparity_spread_px, 0.0625);
  EXPECT_EQ(r.planes[0].pixel_count, 200);
}

TEST(VisionStages, TheRangeMaskKeepsOnlyWhatLiesInTheRange) {
  VisionOptions o;
  o.floor.mode = FloorMode::kOff;
  o.spikes.max_run = 0;
  o.meld.proximity_px = 0;
  o.range = {.min_range_mm = 100, .max_range_mm = 200};  // f·B = 1000: d in [5, 10]
  o.bins = {.mode = BinMode::kFixed, .step_px = 0.25};
  auto stages = VisionStages::create(o, {}, {.max_disparity = 20, .camera = {1000.0, 0.0}});
  ASSERT_TRUE(stages.has_value());
  Disparity levels(40, 10, 0);
  for (int y = 1; y < 9; ++y) {
    for (int x = 1; x < 39; ++x) levels(x, y) = static_cast<std::uint8_t>(x < 13 ? 4 : x < 26 ? 7 : 12);
  }
  const Image<std::uint16_t> fine = times16(levels.view());
  VisionResult r;
  ASSERT_TRUE(stages->run_subpixel(fine.view(), r).is_ok());
  ASSERT_EQ(r.planes.size(), 1u);
  EXPECT_EQ(r.planes[0].disparity_px, 7.0);
  EXPECT_EQ(r.stats.meld.pixels_masked, (12 + 13) * 8);  // the 4 px and 12 px blocks
  // The level run converts the same range into levels.
  VisionResult l;
  ASSERT_TRUE(stages->run(levels.view(), l).is_ok());
  ASSERT_EQ(l.planes.size(), 1u);
  EXPECT_EQ(l.planes[0].level, 7);
  // Edges: 5 and 10 px are kept, 4.75 and 10.25 are not.
  o.bins.mode = BinMode::kFixed;
  Image<std::uint16_t> edges(4, 1);
  edges(0, 0) = 76;
  edges(1, 0) = 80;
  edges(2, 0) = 160;
  edges(3, 0) = 164;
  auto s2 = VisionStages::create(o, {}, {.max_disparity = 20, .camera = {1000.0, 0.0}});
  VisionResult e;
  ASSERT_TRUE(s2->run_subpixel(edges.view(), e, KeepIntermediates::kYes).is_ok());
  const Disparity& after = e.intermediates->after_meld;
  EXPECT_EQ(after(0, 0), 0);
  EXPECT_EQ(after(1, 0), 5);
  EXPECT_EQ(after(2, 0), 10);
  EXPECT_EQ(after(3, 0), 0);
}

TEST(VisionStages, RangeMaskErrorsNameTheKeys) {
  VisionOptions o;
  o.range = {.min_range_mm = 3000, .max_range_mm = 3000};
  EXPECT_EQ(validate(o).message(),
            "meld.min_range_mm = 3000 and meld.max_range_mm = 3000: the minimum must be below "
            "the maximum");
  o.range = {.min_range_mm = 0, .max_range_mm = 3000};
  EXPECT_EQ(error_message(VisionStages::create(o, {}, {.max_disparity = 20, .camera = {}})),
            "meld.min_range_mm/max_range_mm: masking by range needs the camera's fx and baseline");
}

}  // namespace
}  // namespace stereomap::vision
