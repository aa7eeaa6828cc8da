#include "stereomap/sim/builtin_scenes.h"

#include <cmath>

namespace stereomap::sim {

namespace {

constexpr double kFoot = 304.8;  // mm

Wall wall(std::vector<Point2> pts, double height, const std::string& material,
          const std::string& baseboard = "baseboard", double baseboard_h = 100.0) {
  Wall w;
  w.points = std::move(pts);
  w.height_mm = height;
  w.material = material;
  if (!baseboard.empty()) {
    w.baseboard_height_mm = baseboard_h;
    w.baseboard_material = baseboard;
  }
  return w;
}

Box rect_box(Point2 c, Point2 size, double bottom, double top, const std::string& material,
             const std::string& top_material = "") {
  Box b;
  const double hx = size.x / 2, hy = size.y / 2;
  b.footprint = {{c.x - hx, c.y - hy}, {c.x + hx, c.y - hy}, {c.x + hx, c.y + hy},
                 {c.x - hx, c.y + hy}};
  b.bottom_mm = bottom;
  b.top_mm = top;
  b.material = material;
  b.top_material = top_material;
  return b;
}

Box round_box(Point2 c, double r, double top, const std::string& material,
              const std::string& top_material = "") {
  Box b;
  for (int k = 0; k < 12; ++k) {
    const double a = 2 * kPi * k / 12;
    b.footprint.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
  }
  b.top_mm = top;
  b.material = material;
  b.top_material = top_material;
  return b;
}

Fixture fixture(Point2 c, Point2 size, double cd) {
  Fixture f;
  f.center_mm = c;
  f.size_mm = size;
  f.intensity_cd = cd;
  return f;
}

// Thesis §4.2: a 66 ft × 5 ft hallway in Bldg 194 with white low-texture walls, dark
// baseboards, a medium patterned carpet, fluorescent lights, trash cans and recycling bins, a
// patterned sheet on one wall near the start, a more textured partition on the other, and two
// open doorways. The hallway runs along +y (as in the thesis's figures, units of 100 mm) with the
// robot driving up its centre line. The thesis's first run (its "pose 270") mapped the left wall
// (fig. 4.1a: its poses count clockwise); stereomap's mount yaw counts counter-clockwise, so
// the camera faces left: yaw 90.
Scene corridor() {
  Scene s;
  s.name = "corridor";
  s.description =
      "Thesis experiment 1 (sec. 4.2): 66 ft x 5 ft hallway, white low-texture walls, dark "
      "baseboards, patterned carpet, trash cans and recycling bins, a patterned sheet and a "
      "textured partition near the start, two open doorways; camera facing the left wall (the "
      "thesis's run a, its pose 270).";
  s.materials = {
      {"white_paint", MaterialKind::kPaint, 0.82, 0.02},
      {"baseboard", MaterialKind::kBaseboard, 0.06},
      {"carpet", MaterialKind::kCarpet, 0.30, 0.35, 152},
      {"ceiling", MaterialKind::kCeilingTile, 0.75},
      {"sheet", MaterialKind::kPoster, 0.5, 0.9, 50},
      {"partition", MaterialKind::kFabric, 0.35, 0.4, 4},
      {"room_paint", MaterialKind::kPaint, 0.7, 0.03},
      {"grey_plastic", MaterialKind::kPaint, 0.30, 0.08, 20},
      {"blue_plastic", MaterialKind::kPaint, 0.15, 0.10, 20},
      {"bin_inside", MaterialKind::kPaint, 0.04, 0.05},
  };
  const double half = 2.5 * kFoot;  // 762 mm: the corridor is 5 ft wide
  const double y0 = -1000, y1 = y0 + 66 * kFoot;
  const double H = 2700, door_h = 2032, door_w = 915;
  // The left wall (x < 0) has a doorway centred at y = 13 m, the right one at y = 8.7 m (the
  // thesis's doorway centres at (-8, 130) and (8, 87)).
  Wall left = wall({{-half, y0}, {-half, y1}}, H, "white_paint");
  left.doorways.push_back({13000 - door_w / 2 - y0, 13000 + door_w / 2 - y0, door_h});
  left.decals.push_back({"partition", 0 - y0, 1500 - y0, 0, 1800});  // (-10, 0)..(-10, 15)
  Wall right = wall({{half, y0}, {half, y1}}, H, "white_paint");
  right.doorways.push_back({8700 - door_w / 2 - y0, 8700 + door_w / 2 - y0, door_h});
  right.decals.push_back({"sheet", 0 - y0, 500 - y0, 300, 1500});  // (10, 0)..(10, 5)
  s.walls = {left, right, wall({{-half, y0}, {half, y0}}, H, "white_paint"),
             wall({{-half, y1}, {half, y1}}, H, "white_paint")};
  // Rooms behind the doorways so that what is seen through them is a real, lit room.
  const double depth = 3500, width = 3500;
  s.walls.push_back(wall({{-half, 13000 - width / 2}, {-half - depth, 13000 - width / 2},
                          {-half - depth, 13000 + width / 2}, {-half, 13000 + width / 2}},
                         H, "room_paint"));
  s.walls.push_back(wall({{half, 8700 - width / 2}, {half + depth, 8700 - width / 2},
                          {half + depth, 8700 + width / 2}, {half, 8700 + width / 2}},
                         H, "room_paint"));
  // Obstacles where the thesis's sonar and vision both found them: (-8, 65), (8, 80), (-5, 120).
  s.boxes.push_back(round_box({-half + 200, 6500}, 180, 700, "grey_plastic", "bin_inside"));
  s.boxes.push_back(rect_box({half - 160, 8000}, {300, 520}, 0, 800, "blue_plastic", "bin_inside"));
  s.boxes.push_back(round_box({-half + 230, 12000}, 210, 760, "grey_plastic", "bin_inside"));
  s.floor.material = "carpet";
  s.ceiling = {true, H, "ceiling"};
  s.lighting.ambient_lux = 60;
  for (double y = y0 + 800; y < y1; y += 2400) {
    s.lighting.fixtures.push_back(fixture({0, y}, {300, 1200}, 1100));
  }
  s.lighting.fixtures.push_back(fixture({-half - depth / 2, 13000}, {600, 1200}, 1500));
  s.lighting.fixtures.push_back(fixture({half + depth / 2, 8700}, {600, 1200}, 1500));
  s.path.waypoints_mm = {{0, 0}, {0, 17500}};
  s.camera.mount_yaw_deg = 90;
  s.sonar.transducers = SonarRing::pioneer_p2at8();
  return s;
}

// Thesis §4.3: the lobby of Bldg 642, very dim, many dark couches and chairs, tile floor where
// the robot drove and dark carpet under the furniture; the only things the thesis's vision
// detected were a wall corner at (-80, 45) and an elevator recess in the hall at (-110, 45).
Scene lobby() {
  Scene s;
  s.name = "lobby";
  s.description =
      "Thesis experiment 2 (sec. 4.3): a very dim lobby with dark couches and chairs on dark "
      "carpet, tile floor along the robot's way, a hall with an elevator recess; camera forward.";
  s.materials = {
      {"wall", MaterialKind::kPaint, 0.55, 0.03},
      {"baseboard", MaterialKind::kBaseboard, 0.05},
      {"tile", MaterialKind::kTile, 0.45, 0.2, 305},
      {"dark_carpet", MaterialKind::kCarpet, 0.08, 0.25, 120},
      {"couch", MaterialKind::kFabric, 0.05, 0.15, 3},
      {"chair", MaterialKind::kFabric, 0.07, 0.15, 2.5},
      {"wood", MaterialKind::kWood, 0.18, 0.25},
      {"ceiling", MaterialKind::kCeilingTile, 0.7},
      {"elevator", MaterialKind::kPaint, 0.35, 0.04, 60},
  };
  const double H = 3000;
  // One closed outline for lobby and hall, with the elevator recess's back wall separate.
  s.walls.push_back(wall({{-10400, 4500}, {-10400, 3900}, {-8000, 3900}, {-8000, 4500},
                          {3000, 4500}, {3000, -5000}, {-8000, -5000}, {-8000, 1100},
                          {-15000, 1100}, {-15000, 3900}, {-11600, 3900}, {-11600, 4500}},
                         H, "wall"));
  s.walls.push_back(wall({{-11600, 4500}, {-10400, 4500}}, H, "elevator"));
  // Couches (seat and back) and chairs, each on a dark rug.
  auto couch = [&](Point2 c, bool along_x, bool back_positive) {
    const Point2 seat = along_x ? Point2{2000, 600} : Point2{600, 2000};
    const Point2 back = along_x ? Point2{2000, 250} : Point2{250, 2000};
    const double off = (back_positive ? 1 : -1) * 425;
    s.boxes.push_back(rect_box(c, seat, 0, 450, "couch"));
    s.boxes.push_back(rect_box(along_x ? Point2{c.x, c.y + off} : Point2{c.x + off, c.y}, back,
                               0, 820, "couch"));
  };
  couch({-2000, 3700}, true, true);
  couch({1500, 3700}, true, true);
  couch({2200, -1500}, false, true);
  couch({-3500, -4200}, true, false);
  for (Point2 c : {Point2{-5200, -2400}, Point2{-3800, -2400}, Point2{-5200, -1300},
                   Point2{-3800, -1300}}) {
    s.boxes.push_back(rect_box(c, {700, 700}, 0, 780, "chair"));
  }
  s.boxes.push_back(rect_box({-4500, -1850}, {800, 500}, 0, 420, "wood"));
  s.boxes.push_back(rect_box({-250, 2300}, {1100, 550}, 0, 420, "wood"));
  s.floor.material = "tile";
  s.floor.regions = {{{-3400, 2200}, {3000, 4500}, "dark_carpet"},
                     {{1200, -3200}, {3000, 200}, "dark_carpet"},
                     {{-6000, -5000}, {-1500, -600}, "dark_carpet"}};
  s.ceiling = {true, H, "ceiling"};
  s.lighting.ambient_lux = 3;
  for (Point2 c : {Point2{-1000, 0}, Point2{-5000, 1500}, Point2{1500, 2500},
                   Point2{-9500, 2500}, Point2{-13000, 2500}}) {
    s.lighting.fixtures.push_back(fixture(c, {200, 200}, 90));
  }
  s.path.waypoints_mm = {{0, 0}, {-6000, 0}, {-7000, 2500}, {-14000, 2500}};
  s.path.start_heading_deg = 180;
  s.path.start_heading_given = true;
  s.camera.mount_yaw_deg = 0;
  s.sonar.transducers = SonarRing::pioneer_p2at8();
  return s;
}

// Thesis §4.4: room 322 of Bldg 641, 110 ft × 45 ft, patterned carpet, white low-texture walls,
// dark baseboards, fluorescent lights, a false wall of tables about 4 ft in front of the walls
// lining nearly the whole room; driven counter-clockwise with the thesis's pose 90, which is to the
// right in its clockwise convention (fig. 4.1c): the camera faces out, at the tables 1.5 m away
// and the wall 4 ft behind them (stereomap yaw 270), tilted up 20 degrees.
Scene classroom() {
  Scene s;
  s.name = "classroom";
  s.description =
      "Thesis experiment 3 (sec. 4.4): a 110 ft x 45 ft classroom with a false wall of tables "
      "about 4 ft in front of the walls; driven counter-clockwise, camera facing out at the "
      "tables (the thesis's pose 90), tilted up 20 degrees.";
  s.materials = {
      {"white_paint", MaterialKind::kPaint, 0.8, 0.02},
      {"baseboard", MaterialKind::kBaseboard, 0.06},
      {"carpet", MaterialKind::kCarpet, 0.28, 0.35, 152},
      {"ceiling", MaterialKind::kCeilingTile, 0.75},
      {"table_top", MaterialKind::kWood, 0.35, 0.25},
      {"panel", MaterialKind::kPaint, 0.45, 0.08, 30},
      {"metal", MaterialKind::kPaint, 0.1, 0.05},
  };
  const double L = 110 * kFoot, Wd = 45 * kFoot, H = 2900;
  const double door_w = 915, door_h = 2032;
  Wall outline = wall({{0, 0}, {L, 0}, {L, Wd}, {0, Wd}, {0, 0}}, H, "white_paint");
  // Two doorways in the wall at y = 0, near each end.
  outline.doorways.push_back({2000, 2000 + door_w, door_h});
  outline.doorways.push_back({L - 2000 - door_w, L - 2000, door_h});
  s.walls.push_back(outline);
  // The false wall: 6 ft × 18 in training tables whose room-side edge is 4 ft from the wall,
  // each a top slab, a modesty panel along the room side and two back legs.
  const double front = 4 * kFoot, depth = 457, tl = 6 * kFoot;
  auto table = [&](Point2 c, bool along_x, double inward) {
    // inward: +1 when the room lies towards +y (or +x) from this table.
    const Point2 top = along_x ? Point2{tl, depth} : Point2{depth, tl};
    s.boxes.push_back(rect_box(c, top, 710, 740, "table_top"));
    const double po = inward * (depth / 2 - 10);
    const Point2 pc = along_x ? Point2{c.x, c.y + po} : Point2{c.x + po, c.y};
    s.boxes.push_back(rect_box(pc, along_x ? Point2{tl, 20} : Point2{20, tl}, 250, 710, "panel"));
    for (double e : {-1.0, 1.0}) {
      const double lo = -inward * (depth / 2 - 30), la = e * (tl / 2 - 30);
      const Point2 lc = along_x ? Point2{c.x + la, c.y + lo} : Point2{c.x + lo, c.y + la};
      s.boxes.push_back(rect_box(lc, {40, 40}, 0, 710, "metal"));
    }
  };
  const double inner0 = front, inner1x = L - front, inner1y = Wd - front;
  auto skip_door = [&](double x) {
    return (x + tl / 2 > 2000 - 300 && x - tl / 2 < 2000 + door_w + 300) ||
           (x + tl / 2 > L - 2000 - door_w - 300 && x - tl / 2 < L - 2000 + 300);
  };
  for (double x = inner0 + tl / 2; x + tl / 2 <= inner1x; x += tl) {
    if (!skip_door(x)) table({x, front - depth / 2}, true, 1.0);   // along y = 0, room above
    table({x, Wd - front + depth / 2}, true, -1.0);                 // along y = W, room below
  }
  for (double y = inner0 + depth + tl / 2; y + tl / 2 <= inner1y - depth; y += tl) {
    table({front - depth / 2, y}, false, 1.0);
    table({L - front + depth / 2, y}, false, -1.0);
  }
  s.floor.material = "carpet";
  s.ceiling = {true, H, "ceiling"};
  s.lighting.ambient_lux = 70;
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 4; ++j) {
      s.lighting.fixtures.push_back(
          fixture({(i + 0.5) * L / 12, (j + 0.5) * Wd / 4}, {600, 1200}, 1200));
    }
  }
  // Counter-clockwise loop 1.5 m inside the tables' front edges.
  const double m = front + 1500;
  s.path.waypoints_mm = {{m, m}, {L - m, m}, {L - m, Wd - m}, {m, Wd - m}, {m, m}};
  s.camera.mount_yaw_deg = 270;
  s.camera.tilt_deg = 20;
  s.sonar.transducers = SonarRing::pioneer_p2at8();
  return s;
}

}  // namespace

std::vector<BuiltinSceneInfo> builtin_scenes() {
  return {{"corridor", corridor().description},
          {"lobby", lobby().description},
          {"classroom", classroom().description}};
}

Expected<Scene> builtin_scene(const std::string& name) {
  Scene s;
  if (name == "corridor") {
    s = corridor();
  } else if (name == "lobby") {
    s = lobby();
  } else if (name == "classroom") {
    s = classroom();
  } else {
    return Status::error("scene \"" + name +
                         "\": no built-in scene of that name (corridor, lobby, classroom) and "
                         "not a .json file");
  }
  STEREOMAP_RETURN_IF_ERROR(validate(s).with_context("built-in scene " + name));
  return s;
}

}  // namespace stereomap::sim
