#include <gtest/gtest.h>

#include <functional>

#include <nlohmann/json.hpp>

#include "stereomap/core/test_status.h"
#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/scene.h"

namespace stereomap::sim {
namespace {

using nlohmann::json;

TEST(BuiltinScenes, AllValidateAndRoundTripThroughJson) {
  for (const auto& info : builtin_scenes()) {
    auto s = builtin_scene(info.name);
    ASSERT_TRUE(s.has_value()) << s.status().message();
    const std::string text = scene_to_json(*s);
    auto back = parse_scene(text, info.name + ".json");
    ASSERT_TRUE(back.has_value()) << back.status().message();
    EXPECT_EQ(scene_to_json(*back), text) << info.name;
  }
  EXPECT_FALSE(builtin_scene("atrium").has_value());
}

TEST(SceneFile, WritingKeepsStringsAndPutsPointsOnOneLine) {
  auto s = builtin_scene("corridor");
  ASSERT_TRUE(s.has_value());
  s->description = "a [tricky]  \"description\", [1, 2]";
  const std::string text = scene_to_json(*s);
  EXPECT_NE(text.find("[-762.0, -1000.0]"), std::string::npos);  // a point on one line
  auto back = parse_scene(text, "copy.json");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_EQ(back->description, s->description);
}

TEST(BuiltinScenes, DimensionsFollowTheThesis) {
  auto corridor = builtin_scene("corridor");
  ASSERT_TRUE(corridor.has_value());
  // 66 ft long, 5 ft wide.
  const Wall& left = corridor->walls[0];
  EXPECT_NEAR(polyline_length(left.points), 66 * 304.8, 1e-6);
  EXPECT_NEAR(corridor->walls[1].points[0].x - left.points[0].x, 5 * 304.8, 1e-6);
  EXPECT_DOUBLE_EQ(corridor->camera.mount_height_mm, 470.0);
  EXPECT_DOUBLE_EQ(corridor->camera.rig().intrinsics.fx, 250.0);
  auto room = builtin_scene("classroom");
  ASSERT_TRUE(room.has_value());
  EXPECT_NEAR(polyline_length(room->walls[0].points), 2 * (110 + 45) * 304.8, 1e-6);
  EXPECT_DOUBLE_EQ(room->camera.tilt_deg, 20.0);
  EXPECT_DOUBLE_EQ(room->camera.mount_yaw_deg, 270.0);  // the thesis's pose 90: to the right
  EXPECT_DOUBLE_EQ(corridor->camera.mount_yaw_deg, 90.0);  // its pose 270: the left wall
}

// A small valid scene as JSON, to be broken one field at a time.
json small_scene() {
  return json::parse(R"({
    "materials": [{"name": "paint", "kind": "paint", "albedo": 0.8},
                  {"name": "carpet", "kind": "carpet"}],
    "walls": [{"points": [[-2000, -2000], [2000, -2000], [2000, 2000], [-2000, 2000],
                          [-2000, -2000]], "height_mm": 2500, "material": "paint"}],
    "boxes": [{"center_mm": [1000, 1000], "size_mm": [400, 400], "top_mm": 700,
               "material": "paint"}],
    "floor": {"material": "carpet"},
    "ceiling": {"height_mm": 2500, "material": "paint"},
    "lighting": {"ambient_lux": 50, "fixtures": [{"center_mm": [0, 0]}]},
    "path": {"waypoints_mm": [[-1000, -1000], [1000, -1000]]}
  })");
}

std::string error_of(const json& j) {
  return error_message(parse_scene(j.dump(), "scene.json"));
}

TEST(SceneFile, SmallSceneIsValid) {
  auto s = parse_scene(small_scene().dump(), "scene.json");
  ASSERT_TRUE(s.has_value()) << s.status().message();
  EXPECT_EQ(s->boxes[0].footprint.size(), 4u);
  EXPECT_EQ(s->sonar.transducers.size(), 16u);  // the P2-AT8 ring by default
}

TEST(SceneFile, InvalidScenesGiveTheDocumentedErrors) {
  struct Case {
    std::function<void(json&)> change;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j["walls"][0]["points"][1] = {-2000, -2000}; },
       "scene.json: walls[0].points[1]: repeats the previous point (< 1 mm apart)"},
      {[](json& j) { j["walls"][0]["material"] = "plaster"; },
       "scene.json: walls[0].material = \"plaster\": no material of that name in materials"},
      {[](json& j) { j["walls"][0]["heigth_mm"] = 3; }, "scene.json: walls[0].heigth_mm: unknown field"},
      // The fuzz/scene replay's finding 17: a key with a line break in it broke the one line.
      {[](json& j) { j["walls"][0]["do\nways"] = 1; },
       "scene.json: walls[0].do\\nways: unknown field"},
      {[](json& j) { j["walls"][0]["points"][2] = {1, 2, 3}; },
       "scene.json: walls[0].points[2]: must be [x, y] in mm"},
      {[](json& j) { j["materials"][0]["albedo"] = 1.5; },
       "scene.json: materials[0].albedo = 1.5: must be in [0.01, 0.95]"},
      {[](json& j) { j["materials"][1]["kind"] = "marble"; },
       "scene.json: materials[1].kind = \"marble\": must be one of paint, carpet, baseboard, "
       "wood, poster, brick, tile, fabric, ceiling_tile"},
      {[](json& j) {
         j["boxes"][0] = json::parse(R"({"footprint": [[0,0],[400,0],[100,100],[400,400],[0,400]],
                                        "top_mm": 500, "material": "paint"})");
       },
       "scene.json: boxes[0].footprint[2]: makes the footprint non-convex"},
      {[](json& j) { j["path"]["waypoints_mm"] = {{-1000, -1000}, {1000, 1000}}; },
       "scene.json: path.waypoints_mm[0]->[1]: passes 0 mm from boxes[0] (robot_radius_mm = 250)"},
      {[](json& j) { j["path"]["waypoints_mm"] = {{-1000, -1000}, {-1000, -1900}}; },
       "scene.json: path.waypoints_mm[0]->[1]: passes 100 mm from walls[0] (robot_radius_mm = 250)"},
      {[](json& j) { j["camera"] = {{"tilt_deg", 60}}; },
       "scene.json: camera.tilt_deg = 60: must be in [-45, 45]"},
      {[](json& j) { j["camera"] = {{"supersample", 1}}; },
       "scene.json: camera.supersample = 1: must be in [2, 8]"},
      {[](json& j) {
         j["walls"][0]["doorways"] = json::parse(R"([{"from_mm": 500, "to_mm": 1500},
                                                     {"from_mm": 1000, "to_mm": 2000}])");
       },
       "scene.json: walls[0].doorways[1]: overlaps an earlier doorway"},
      {[](json& j) { j.erase("floor"); }, "scene.json: floor: missing"},
      {[](json& j) { j["lighting"]["fixtures"][0]["size_mm"] = {0, 100}; },
       "scene.json: lighting.fixtures[0].size_mm: both sides must be > 0"},
  };
  for (const Case& c : cases) {
    json j = small_scene();
    c.change(j);
    EXPECT_EQ(error_of(j), c.message);
  }
  EXPECT_EQ(error_message(parse_scene("{\n \"materials\": [\n}", "broken.json")),
            "broken.json: not valid JSON (line 3)");
  // fuzz/scene_fuzzer: a number past double's range is nlohmann's out_of_range, which escaped.
  EXPECT_EQ(error_message(parse_scene("{\"materials\": [{\"name\": 76e5555}]}", "huge.json")),
            "huge.json: not valid JSON (a number out of range)");
}

TEST(SceneFile, ClockwiseFootprintsAreStoredCounterClockwise) {
  json j = small_scene();
  j["boxes"][0] = json::parse(
      R"({"footprint": [[0,0],[0,400],[400,400],[400,0]], "top_mm": 500, "material": "paint"})");
  auto s = parse_scene(j.dump(), "scene.json");
  ASSERT_TRUE(s.has_value()) << s.status().message();
  const auto& f = s->boxes[0].footprint;
  double area = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    area += f[i].x * f[(i + 1) % f.size()].y - f[(i + 1) % f.size()].x * f[i].y;
  }
  EXPECT_GT(area, 0);
}

}  // namespace
}  // namespace stereomap::sim
