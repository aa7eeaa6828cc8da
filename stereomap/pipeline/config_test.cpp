#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "stereomap/core/number_text.h"
#include "stereomap/pipeline/config.h"

namespace stereomap::pipeline {
namespace {

TEST(Config, PresetsMatchTheThesisTables) {
  auto corridor = preset("thesis-corridor");
  ASSERT_TRUE(corridor.has_value());
  // Table 4.1 (S_CONST) and Table 4.2.
  EXPECT_EQ(corridor->matcher.max_disparity, 20);
  EXPECT_EQ(corridor->matcher.bt.occlusion_penalty, 5);
  EXPECT_EQ(corridor->matcher.bt.match_reward, 12);
  EXPECT_EQ(corridor->vision.spikes.max_run, 10);
  EXPECT_EQ(corridor->vision.meld.mask_level, 17);
  EXPECT_EQ(corridor->vision.meld.proximity_px, 5);
  EXPECT_EQ(corridor->vision.meld.variance_levels, 1);
  EXPECT_EQ(corridor->vision.floor.mode, vision::FloorMode::kOff);
  EXPECT_EQ(corridor->distance, DistanceSource::kThesisTable);
  EXPECT_FALSE(corridor->overlay);
  auto low = preset("thesis-lowlight");
  EXPECT_EQ(low->vision.spikes.max_run, 5);   // Table 4.3
  EXPECT_EQ(low->vision.meld.mask_level, 10);
  auto open = preset("thesis-open-area");
  EXPECT_EQ(open->vision.meld.mask_level, 9);  // Table 4.4
  auto def = preset("default");
  EXPECT_NE(def->vision.floor.mode, vision::FloorMode::kOff);
  EXPECT_TRUE(def->overlay);
  EXPECT_EQ(def->distance, DistanceSource::kPinhole);
  for (const auto& name : preset_names()) EXPECT_TRUE(validate(*preset(name)).is_ok()) << name;
  auto unknown = preset("fast");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.status().message().find("thesis-corridor"), std::string::npos);
}

TEST(Config, YamlOverridesPresetFields) {
  auto c = parse_config(R"(
preset: thesis-open-area
matcher: {max_disparity: 32, occlusion_penalty: 7}
hss: 4
meld: {mask: 12}
floor: {mode: floor, min_obstacle_height_mm: 80}
distance: {model: pinhole, offset_px: 1.5}
grid: {resolution_mm: 50}
overlay: {enabled: true, hit_probability: 0.8}
mount: {yaw_deg: 90, tilt_deg: 20}
)",
                        "test.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  EXPECT_EQ(c->preset, "thesis-open-area");
  EXPECT_EQ(c->matcher.max_disparity, 32);
  EXPECT_EQ(c->matcher.bt.occlusion_penalty, 7);
  EXPECT_EQ(c->matcher.bt.match_reward, 12);  // from the preset
  EXPECT_EQ(c->vision.spikes.max_run, 4);
  EXPECT_EQ(c->vision.meld.mask_level, 12);
  EXPECT_EQ(c->vision.labels.min_level, 12);
  EXPECT_EQ(c->vision.floor.mode, vision::FloorMode::kFloor);
  EXPECT_DOUBLE_EQ(c->vision.floor.min_obstacle_height_mm, 80);
  EXPECT_EQ(c->distance, DistanceSource::kPinhole);
  EXPECT_DOUBLE_EQ(c->disparity_offset_px, 1.5);
  EXPECT_DOUBLE_EQ(c->grid.resolution_mm, 50);
  EXPECT_TRUE(c->overlay);
  EXPECT_DOUBLE_EQ(c->occupancy.hit_probability, 0.8);
  Mount m = effective_mount(*c, Mount{0, 216, 0, 470, 0});
  EXPECT_NEAR(m.yaw_rad, deg_to_rad(90), 1e-12);
  EXPECT_NEAR(m.tilt_rad, deg_to_rad(20), 1e-12);
  EXPECT_DOUBLE_EQ(m.height_mm, 470);  // not overridden
  EXPECT_TRUE(parse_config("", "empty.yaml").has_value());
}

void expect_error(const std::string& yaml, const std::string& needle) {
  auto c = parse_config(yaml, "bad.yaml");
  ASSERT_FALSE(c.has_value()) << yaml;
  EXPECT_NE(c.status().message().find(needle), std::string::npos) << c.status().message();
  EXPECT_EQ(c.status().message().rfind("bad.yaml", 0), 0u) << c.status().message();
}

TEST(Config, ErrorsNameTheFieldAndTheRule) {
  expect_error("matcher: {max_disparty: 20}\n", "matcher.max_disparty: unknown key");
  expect_error("hsss: 3\n", "hsss: unknown key");
  expect_error("preset: fastest\n", "preset: preset 'fastest': unknown");
  expect_error("matcher: {max_disparity: 0}\n", "matcher.max_disparity = 0");
  expect_error("matcher: {max_disparity: many}\n", "matcher.max_disparity: has the wrong type");
  expect_error("matcher: {kind: sad}\n", "matcher.kind");
  expect_error("matcher: {sgm: {paths: 6}}\n", "matcher.sgm.paths = 6: must be 4 or 8");
  expect_error("matcher: {sgm: {p1: 50, p2: 40}}\n",
               "matcher.sgm.p2 = 40: must be greater than matcher.sgm.p1 = 50");
  expect_error("matcher: {sgm: {census: 11x11}}\n",
               "matcher.sgm.census: '11x11': must be one of 5x5, 7x7, 9x7");
  expect_error("matcher: {sgm: {fill: always}}\n",
               "matcher.sgm.fill: 'always': must be one of none, background");
  expect_error("matcher: {sgm: {pathz: 4}}\n", "matcher.sgm.pathz: unknown key");
  expect_error("hss: -1\n", "hss = -1: must be in [0, 254]");
  expect_error("floor: {mode: sometimes}\n", "floor.mode");
  expect_error("distance: {model: table}\n", "distance.table_mm: needed");
  expect_error("distance: {offset_px: .nan}\n", "distance.offset_px: must be a finite number");
  expect_error("grid: {resolution_mm: 0}\n", "resolution_mm");
  expect_error("overlay: {hit_probability: 1.5}\n", "hit_probability");
  expect_error("camera: {fx: 250}\n", "camera.cx: missing");
  expect_error("checkpoint_every_frames: 0\n", "checkpoint_every_frames = 0");
  expect_error("cd_sync_every_frames: -2\n", "cd_sync_every_frames = -2: must be in [-1, 100000]");
  expect_error("thumbnails_every_frames: -1\n", "thumbnails_every_frames = -1: must be in [0, 100000]");
  expect_error("matcher: [1, 2]\n", "matcher: must be a mapping");
  expect_error("matcher: {max_disparity: 20\n", "not valid YAML");
  EXPECT_FALSE(load_config("/nonexistent/config.yaml").has_value());
}

TEST(Config, AFileOverTheSettingsLimitIsRefusedUnread) {
  const auto path = std::filesystem::temp_directory_path() / "stereomap_config_huge.yaml";
  {
    std::ofstream out(path, std::ios::trunc);
    out << "preset: default\n";
    const std::string comment = "#" + std::string(1022, 'x') + "\n";
    for (int k = 0; k < 16 * 1024; ++k) out << comment;  // 16 MiB + 16 bytes
  }
  auto c = load_config(path);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.status().message(), path.string() +
                                      ": 16777232 bytes, more than the 16777216 bytes a "
                                      "configuration may have");
  std::filesystem::remove(path);
}

TEST(Config, SemiGlobalKeysAreReadAndRecorded) {
  auto c = parse_config(
      "matcher:\n  kind: sgm\n  sgm: {census: 5x5, paths: 4, p1: 9, p2: 150, p2_adaptation: "
      "constant, uniqueness_ratio: 12, subpixel: none, lr_max_diff: -1, median: off, "
      "speckle_window_size: 0, speckle_range_px: 3, fill: none, fill_max_width_px: 40, "
      "threads: 2, memory_mib: 32, band_overlap_rows: 16}\n",
      "sgm.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  const auto& g = c->matcher.sgm;
  EXPECT_EQ(c->matcher.kind, stereo::MatcherKind::kSemiGlobal);
  EXPECT_EQ(g.census, stereo::CensusWindow::k5x5);
  EXPECT_EQ(g.paths, 4);
  EXPECT_EQ(g.p1, 9);
  EXPECT_EQ(g.p2, 150);
  EXPECT_EQ(g.p2_adaptation, stereo::P2Adaptation::kConstant);
  EXPECT_EQ(g.uniqueness_ratio, 12);
  EXPECT_EQ(g.subpixel, stereo::SubpixelMode::kNone);
  EXPECT_EQ(g.lr_max_diff, -1);
  EXPECT_EQ(g.median, stereo::MedianMode::kOff);
  EXPECT_EQ(g.speckle_window_size, 0);
  EXPECT_EQ(g.speckle_range_px, 3);
  EXPECT_EQ(g.fill, stereo::FillMode::kNone);
  EXPECT_EQ(g.fill_max_width_px, 40);
  EXPECT_EQ(g.threads, 2);
  EXPECT_EQ(g.memory_mib, 32);
  EXPECT_EQ(g.band_overlap_rows, 16);
  // summary.json records them under the same names, and they read back.
  const auto j = to_json(*c, Mount{});
  EXPECT_EQ(j["matcher"]["kind"], "sgm");
  EXPECT_EQ(j["matcher"]["sgm"]["census"], "5x5");
  EXPECT_EQ(j["matcher"]["sgm"]["p2_adaptation"], "constant");
  auto again = parse_config("matcher:\n  kind: sgm\n  sgm: " + j["matcher"]["sgm"].dump() + "\n",
                            "again.yaml");
  ASSERT_TRUE(again.has_value()) << again.status().message();
  EXPECT_EQ(again->matcher.sgm.fill_max_width_px, 40);
  EXPECT_EQ(again->matcher.sgm.median, stereo::MedianMode::kOff);
}

TEST(Config, SettingsJsonCarriesWhatTheViewerReads) {
  auto c = preset("default");
  StereoRig rig{{250, 250, 159.5, 119.5, 320, 240}, 90};
  const Mount mount{deg_to_rad(90), 216, 0, 470, 0};
  auto j = to_json(*c, mount);
  EXPECT_NEAR(j["mount"]["yaw_deg"].get<double>(), 90, 1e-9);
  EXPECT_EQ(j["preset"], "default");
  EXPECT_FALSE(j.contains("camera"));  // the calibration's: in summary.json's `rig`
  EXPECT_EQ(rig_json(rig)["width"].get<int>(), 320);
  const CameraFov fov = field_of_view(*c, rig, mount);
  EXPECT_NEAR(fov.hfov_deg, 65.24, 0.01);
  EXPECT_NEAR(fov.mount_yaw_deg, 90, 1e-9);
  EXPECT_EQ(fov.range_mm, 5000);
  EXPECT_NEAR(to_json(fov)["hfov_deg"].get<double>(), 65.24, 0.01);
}

// summary.json's `settings` is a configuration file: every key it writes is one the reader
// takes, and reading it gives the same settings (written again, the same JSON), for every
// preset, after the rig's values were derived, and with every optional part given (a camera,
// a distance table, mount overrides).
TEST(Config, RecordedSettingsReadBackForEveryPreset) {
  const StereoRig kitti{{718.856, 718.856, 607.19, 185.22, 1226, 370}, 537.2};
  for (const std::string& name : preset_names()) {
    SCOPED_TRACE(name);
    auto c = preset(name);
    ASSERT_TRUE(c.has_value());
    ASSERT_TRUE(derive_for_rig(*c, kitti));
    const Mount mount{deg_to_rad(270), 216, -5, 470, -2};
    const nlohmann::json j = to_json(*c, mount);
    EXPECT_FALSE(j["window"].contains("derived"));
    auto again = parse_config(j.dump(), "settings.json");
    ASSERT_TRUE(again.has_value()) << again.status().message();
    EXPECT_EQ(to_json(*again, effective_mount(*again, Mount{})), j);
    EXPECT_EQ(again->matcher.max_disparity, c->matcher.max_disparity);
    EXPECT_EQ(again->projection.max_range_mm, c->projection.max_range_mm);
    EXPECT_EQ(again->vision.labels.min_level, c->vision.labels.min_level);
  }
  auto odd = parse_config("distance: {model: table, table_mm: [2700, 1800.5, 900]}\n"
                          "camera: {fx: 400, fy: 401, cx: 300, cy: 200, baseline_mm: 120}\n"
                          "matcher: {kind: bt, dissimilarity: symmetric, sgbm: {mode: hh}}\n"
                          "floor: {mode: floor}\nprojection: {scaling: thesis}\n",
                          "odd.yaml");
  ASSERT_TRUE(odd.has_value()) << odd.status().message();
  const nlohmann::json j = to_json(*odd, Mount{});
  EXPECT_EQ(j["camera"]["fy"], 401.0);
  EXPECT_EQ(j["distance"]["table_mm"].size(), 3u);
  EXPECT_EQ(j["matcher"]["dissimilarity"], "symmetric");
  EXPECT_EQ(j["matcher"]["sgbm"]["mode"], "hh");
  auto again = parse_config(j.dump(), "settings.json");
  ASSERT_TRUE(again.has_value()) << again.status().message();
  EXPECT_EQ(to_json(*again, Mount{}), j);
}

}  // namespace
}  // namespace stereomap::pipeline

namespace stereomap::pipeline {
namespace {

// docs/configuration.md's table of keys is the declarations' own (key_table_markdown, printed
// by `stereomap config --keys`), between its two marker lines; and it names every key the
// settings write (with every optional part given).
TEST(Config, TheDocsTableOfKeysIsMadeFromTheDeclarations) {
  std::ifstream in(std::string(STEREOMAP_SOURCE_DIR) + "/docs/configuration.md");
  ASSERT_TRUE(in.good());
  const std::string begin = "<!-- keys: `stereomap config --keys` writes this table -->";
  const std::string end = "<!-- end of keys -->";
  std::string table, line;
  bool inside = false, ended = false;
  while (std::getline(in, line)) {
    if (line == begin) inside = true;
    else if (line == end && inside) ended = true, inside = false;
    else if (inside) table += line + "\n";
  }
  ASSERT_TRUE(ended) << "docs/configuration.md has no " << begin << " ... " << end;
  EXPECT_EQ(table, key_table_markdown())
      << "regenerate it: build/bin/stereomap config --keys";

  auto c = parse_config("camera: {fx: 400, cx: 300, cy: 200, baseline_mm: 120}\n"
                        "distance: {model: table, table_mm: [2000, 1000]}\n",
                        "all.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  std::vector<std::string> written;
  std::function<void(const nlohmann::json&, const std::string&)> walk =
      [&](const nlohmann::json& o, const std::string& path) {
        for (const auto& [k, v] : o.items()) {
          const std::string p = path.empty() ? k : path + "." + k;
          if (v.is_object()) {
            walk(v, p);
          } else {
            written.push_back(p);
          }
        }
      };
  walk(to_json(*c, Mount{}), "");
  std::vector<std::string> declared;
  for (const KeyDoc& k : key_docs()) {
    declared.push_back(k.key);
    EXPECT_FALSE(k.meaning.empty()) << k.key;
    EXPECT_FALSE(k.type.empty()) << k.key;
  }
  ASSERT_GT(written.size(), 80u);
  for (const std::string& key : written) {
    EXPECT_NE(std::find(declared.begin(), declared.end(), key), declared.end()) << key;
  }
  // Written and declared differ only by matcher.preset, which is read and not a setting.
  EXPECT_EQ(declared.size(), written.size() + 1);
}

// Each declared bound of a number is the truth of both the reader and the stages' validate():
// a value at a closed end (or just inside an open one) reads into a valid configuration, and one
// just outside is refused with a message naming the key (`matcher.sgm.p1 = 256: ...`). Some ends
// are reachable only with other keys moved out of the way (p2 > p1, min < max); those are the
// companions.
TEST(Config, EveryDeclaredRangeIsWhatTheReaderAndTheStagesTake) {
  const std::vector<KeySetting> camera = {
      {"camera.fx", "400"}, {"camera.cx", "300"}, {"camera.cy", "200"},
      {"camera.baseline_mm", "120"}};
  auto companions = [&](const std::string& key, double value) {
    std::vector<KeySetting> s;
    if (key.rfind("camera.", 0) == 0) s = camera;
    if (key == "matcher.sgm.p2") s.push_back({"matcher.sgm.p1", "1"});
    if (key == "matcher.sgbm.p1") s.push_back({"matcher.sgbm.p2", "100000"});
    if (key == "matcher.sgbm.p2") s.push_back({"matcher.sgbm.p1", "0"});
    if (key == "meld.min_range_mm") s.push_back({"meld.max_range_mm", "0"});
    if (key == "projection.min_range_mm" || key == "projection.free_range_mm") {
      s.push_back({"projection.max_range_mm", "1000000"});
    }
    if (key == "projection.max_range_mm") s.push_back({"projection.free_range_mm", "0"});
    if (key == "sonar.min_range_mm") s.push_back({"sonar.max_range_mm", "20000"});
    if (key == "sonar.max_range_mm") s.push_back({"sonar.min_range_mm", "0"});
    if (key == "overlay.hit_probability") {
      s.push_back({"overlay.max_probability", exact_number_text(std::max(value, 0.97))});
    }
    if (key == "overlay.max_probability") {
      s.push_back({"overlay.hit_probability", exact_number_text(value > 0.5 ? std::min(value, 0.7) : 0.7)});
    }
    if (key == "overlay.miss_probability") {
      s.push_back({"overlay.min_probability", exact_number_text(std::min(value, 0.12))});
    }
    if (key == "overlay.min_probability") {
      s.push_back({"overlay.miss_probability", exact_number_text(value < 0.5 ? std::max(value, 0.4) : 0.4)});
    }
    return s;
  };
  auto text = [](const KeyDoc& k, double value) {
    return k.integer ? std::to_string(static_cast<long long>(value)) : exact_number_text(value);
  };
  auto read = [&](const KeyDoc& k, double value) {
    std::vector<KeySetting> s = companions(k.key, value);
    s.push_back({k.key, text(k, value)});
    return parse_config("", "range.yaml", s);
  };
  int ends = 0;
  for (const KeyDoc& k : key_docs()) {
    const Range& r = k.numeric_range;
    for (const bool low : {true, false}) {
      const double bound = low ? r.lo : r.hi;
      if (!std::isfinite(bound)) continue;
      const bool open_end = low ? r.lo_open : r.hi_open;
      const double step = k.integer ? 1.0 : 1e-6 * std::max(1.0, std::abs(bound));
      const double inward = low ? step : -step;
      const double in = open_end ? bound + inward : bound;
      const double out = open_end ? bound : bound - inward;
      SCOPED_TRACE(k.key + (low ? " low end " : " high end ") + exact_number_text(bound));
      auto ok = read(k, in);
      EXPECT_TRUE(ok.has_value()) << ok.status().message();
      auto bad = read(k, out);
      ASSERT_FALSE(bad.has_value());
      EXPECT_NE(bad.status().message().find(k.key + " = " + text(k, out) + ": must be"),
                std::string::npos)
          << bad.status().message();
      ++ends;
    }
  }
  EXPECT_GT(ends, 120);
}

// --set KEY=VALUE: read as a file holding that key would be, over the file or preset.
TEST(Config, SettingsFromTheCommandLineAreKeysOfTheFile) {
  auto one = [](std::string_view text) { return parse_key_setting(text); };
  ASSERT_TRUE(one("matcher.sgm.p2=900").has_value());
  EXPECT_EQ(one("matcher.sgm.p2=900")->value, "900");
  EXPECT_EQ(one("matcher.sgm.p2").status().message(), "--set matcher.sgm.p2: must be KEY=VALUE");
  EXPECT_EQ(one("=3").status().message(), "--set =3: must be KEY=VALUE");
  EXPECT_EQ(one("matcher.sgm.p3=1").status().message(),
            "--set matcher.sgm.p3=1: matcher.sgm.p3: unknown key (docs/configuration.md; "
            "`stereomap config --keys` lists them)");
  EXPECT_EQ(one("matcher.sgm=1").status().message().rfind(
                "--set matcher.sgm=1: matcher.sgm is a section: set its keys one by one "
                "(matcher.sgm.census, ",
                0),
            0u)
      << one("matcher.sgm=1").status().message();
  EXPECT_EQ(one("matcher.sgm.p1=300").status().message(),
            "--set matcher.sgm.p1=300: matcher.sgm.p1 = 300: must be in [1, 255]");
  EXPECT_EQ(one("hss=-1").status().message(), "--set hss=-1: hss = -1: must be in [0, 254]");
  EXPECT_EQ(one("matcher.sgm.p1=many").status().message(),
            "--set matcher.sgm.p1=many: matcher.sgm.p1: has the wrong type (an integer expected)");
  EXPECT_EQ(one("floor.mode=sometimes").status().message(),
            "--set floor.mode=sometimes: floor.mode: 'sometimes': must be one of off, floor, "
            "floor-and-ceiling");
  EXPECT_EQ(one("grid.resolution_mm=").status().message(),
            "--set grid.resolution_mm=: needs a value");

  // Over a file: the setting replaces the file's key, its section's other keys stay, and the
  // reader's rules apply as if the file said it (a D given is not derived; meld sets labels).
  const std::string file = "preset: thesis-corridor\nmatcher: {max_disparity: 32, match_reward: 9}\n";
  auto c = parse_config(file, "f.yaml",
                        {{"matcher.max_disparity", "40"}, {"meld.mask", "7"},
                         {"distance.table_mm", "[3000, 2000, 1000]"}, {"distance.model", "table"}});
  ASSERT_TRUE(c.has_value()) << c.status().message();
  auto same = parse_config("preset: thesis-corridor\n"
                           "matcher: {max_disparity: 40, match_reward: 9}\nmeld: {mask: 7}\n"
                           "distance: {model: table, table_mm: [3000, 2000, 1000]}\n",
                           "same.yaml");
  ASSERT_TRUE(same.has_value()) << same.status().message();
  EXPECT_EQ(to_json(*c, Mount{}), to_json(*same, Mount{}));
  EXPECT_EQ(c->vision.labels.min_level, 7);
  EXPECT_EQ(c->matcher.bt.match_reward, 9);
  EXPECT_FALSE(c->window.derive_max_disparity);
  // A later setting wins; rules between keys are checked on the whole.
  auto later = parse_config("", "--preset default", {{"grid.resolution_mm", "50"},
                                                     {"grid.resolution_mm", "200"}});
  ASSERT_TRUE(later.has_value());
  EXPECT_DOUBLE_EQ(later->grid.resolution_mm, 200);
  auto clash = parse_config("matcher: {sgm: {p1: 60}}\n", "g.yaml", {{"matcher.sgm.p2", "50"}});
  ASSERT_FALSE(clash.has_value());
  EXPECT_EQ(clash.status().message(),
            "g.yaml with --set: matcher.sgm.p2 = 50: must be greater than matcher.sgm.p1 = 60");
}

TEST(Config, DefaultRunsOnDepthBinsWithARangeMaskAndThesisPresetsOnLevels) {
  auto d = preset("default");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->vision.bins.mode, vision::BinMode::kDepth);
  EXPECT_DOUBLE_EQ(d->vision.bins.depth_step_mm, 100);
  EXPECT_DOUBLE_EQ(d->vision.range.max_range_mm, 5000);
  EXPECT_EQ(d->vision.floor.mode, vision::FloorMode::kFloorAndCeiling);
  EXPECT_DOUBLE_EQ(d->vision.floor.ceiling_height_mm, 2000);
  for (const char* name : {"thesis-corridor", "thesis-lowlight", "thesis-open-area"}) {
    auto t = preset(name);
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(t->vision.bins.mode, vision::BinMode::kLevels) << name;
    EXPECT_FALSE(t->vision.range.enabled()) << name;
  }
  auto c = parse_config("bins: {mode: fixed, step_px: 0.5}\nmeld: {min_range_mm: 400, max_range_mm: 3000}\n",
                        "bins.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  EXPECT_EQ(c->vision.bins.mode, vision::BinMode::kFixed);
  EXPECT_DOUBLE_EQ(c->vision.bins.step_px, 0.5);
  EXPECT_DOUBLE_EQ(c->vision.range.min_range_mm, 400);
  EXPECT_DOUBLE_EQ(c->vision.range.max_range_mm, 3000);
  auto bad = parse_config("bins: {mode: quarter}\n", "bad.yaml");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.status().message(),
            "bad.yaml: bins.mode: 'quarter': must be one of levels, fixed, depth");
  auto inverted = parse_config("meld: {min_range_mm: 3000, max_range_mm: 2000}\n", "inv.yaml");
  ASSERT_FALSE(inverted.has_value());
  EXPECT_NE(inverted.status().message().find("meld.min_range_mm = 3000 and meld.max_range_mm = 2000"),
            std::string::npos)
      << inverted.status().message();
}

}  // namespace
}  // namespace stereomap::pipeline

namespace stereomap::pipeline {
namespace {

StereoRig rig_of(double fx, double baseline_mm, int width = 1226, int height = 370) {
  StereoRig rig;
  rig.intrinsics = {.fx = fx, .fy = fx, .cx = width / 2.0, .cy = height / 2.0, .width = width,
                    .height = height};
  rig.baseline_mm = baseline_mm;
  return rig;
}

TEST(RigWindow, DefaultDerivesDAndTheFarRangeFromFxB) {
  // The simulated rig: fx·B = 22 500 px·mm keeps the preset's D = 48.
  auto sim = preset("default");
  ASSERT_TRUE(derive_for_rig(*sim, rig_of(250, 90, 320, 240)).is_ok());
  EXPECT_EQ(sim->matcher.max_disparity, 48);
  EXPECT_DOUBLE_EQ(sim->vision.range.max_range_mm, 4740);  // sqrt(250 · 22 500 / 0.25)
  EXPECT_DOUBLE_EQ(sim->projection.max_range_mm, 4740);
  EXPECT_EQ(sim->window.derived.size(), 3u);
  // KITTI: fx·B = 707.09 px · 537.2 mm.
  auto kitti = preset("default");
  ASSERT_TRUE(derive_for_rig(*kitti, rig_of(707.09, 537.2)).is_ok());
  EXPECT_EQ(kitti->matcher.max_disparity, 127);  // the cap: 809 wanted for 0.47 m
  EXPECT_NEAR(kitti->vision.range.max_range_mm, 19490, 10);
  EXPECT_NE(kitti->window.derived[0].find("wants D = 809"), std::string::npos)
      << kitti->window.derived[0];
  // Thesis presets derive nothing.
  auto thesis = preset("thesis-corridor");
  ASSERT_TRUE(derive_for_rig(*thesis, rig_of(707.09, 537.2)).is_ok());
  EXPECT_EQ(thesis->matcher.max_disparity, 20);
  EXPECT_TRUE(thesis->window.derived.empty());
}

// fx·B = 1e15 px·mm wants a D of ~2e12, past int: it used to be cast to int (undefined; UBSan's
// float-cast-overflow). D is the cap, the note says what was wanted, and such a rig sees nothing
// within the mapped range: the documented error.
TEST(RigWindow, HugeFocalBaselineWantsTheCapNotAnIntOverflow) {
  auto c = preset("default");
  const Status st = derive_for_rig(*c, rig_of(1e9, 1e6));
  EXPECT_EQ(c->matcher.max_disparity, 127);
  ASSERT_FALSE(c->window.derived.empty());
  EXPECT_NE(c->window.derived[0].find("e+12, at most window.max_disparity_cap 127"),
            std::string::npos)
      << c->window.derived[0];
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message().rfind("matcher.max_disparity = 127 sees nothing nearer than ", 0), 0u)
      << st.message();
}

// fuzz/config_fuzzer: a section given as a scalar threw from yaml-cpp past the reader.
TEST(Config, ScalarSectionIsAnErrorNotAnException) {
  auto c = parse_config("planes: planes\n", "s.yaml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.status().message(), "s.yaml: planes: must be a mapping");
  // A mapping where a value belongs is named too.
  auto v = parse_config("hss: {a: 1}\n", "v.yaml");
  ASSERT_FALSE(v.has_value());
  EXPECT_EQ(v.status().message(), "v.yaml: hss: has the wrong type (an integer expected)");
}

// fuzz/config_fuzzer: an unknown key with a carriage return in it broke the one-line message.
TEST(Config, UnknownKeyIsQuotedOnOneLine) {
  auto c = parse_config("pre\rset: thesis-corridor\n", "k.yaml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.status().message().rfind("k.yaml: pre\\rset: unknown key (known: preset, ", 0), 0u)
      << c.status().message();
}

TEST(RigWindow, ExplicitKeysAreKeptAndAnEmptyWindowIsAnError) {
  auto c = parse_config("matcher: {max_disparity: 64}\nprojection: {max_range_mm: 8000}\n", "k.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  ASSERT_TRUE(derive_for_rig(*c, rig_of(707.09, 537.2)).is_ok());
  EXPECT_EQ(c->matcher.max_disparity, 64);
  EXPECT_DOUBLE_EQ(c->projection.max_range_mm, 8000);
  EXPECT_NEAR(c->vision.range.max_range_mm, 19490, 10);  // not set: derived
  ASSERT_EQ(c->window.derived.size(), 1u);
  // D = 16 on KITTI sees from 23.7 m; the mapped range stops at 8 m.
  auto empty = parse_config("matcher: {max_disparity: 16}\nmeld: {max_range_mm: 8000}\n"
                            "projection: {max_range_mm: 8000}\n",
                            "e.yaml");
  ASSERT_TRUE(empty.has_value());
  const Status st = derive_for_rig(*empty, rig_of(707.09, 537.2));
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(),
            "matcher.max_disparity = 16 sees nothing nearer than 23741 mm, beyond "
            "meld.max_range_mm/projection.max_range_mm = 8000 mm: nothing would be mapped "
            "(fx·B = 379849 px·mm)");
  auto bad = parse_config("window: {near_mm: 0}\n", "w.yaml");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.status().message(), "w.yaml: window.near_mm = 0: must be in (0, 1e6]");
}

}  // namespace
}  // namespace stereomap::pipeline

namespace stereomap::pipeline {
namespace {

TEST(Config, PlanesHullIsRemovedWithAOneLineReason) {
  auto c = parse_config("planes: {hull: true}\n", "old.yaml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.status().message(),
            "old.yaml: planes.hull: removed: the hull never changed the map (`stereomap planes "
            "--hull` still computes it)");
}

}  // namespace
}  // namespace stereomap::pipeline
