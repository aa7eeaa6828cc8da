#include "stereomap/sim/scene.h"

#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"

namespace stereomap::sim {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "stereomap-scene/1";

// Parsing errors travel as an exception inside this file only; parse_scene turns them into one
// Status at the boundary.
struct FieldError {
  std::string path;
  std::string reason;
};

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw FieldError{path, reason};
}

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}
std::string index(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Every object is read through this view: it remembers which keys were used, so a misspelled
// key is an error instead of being silently ignored.
class Obj {
 public:
  Obj(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) fail(path_.empty() ? "(top level)" : path_, "must be a JSON object");
  }
  ~Obj() = default;
  Obj(const Obj&) = delete;
  Obj& operator=(const Obj&) = delete;

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string at(const std::string& key) const { return join(path_, key); }
  bool has(const std::string& key) {
    used_.insert(key);
    return j_.contains(key) && !j_.at(key).is_null();
  }
  const json& get(const std::string& key) {
    used_.insert(key);
    if (!j_.contains(key)) fail(at(key), "missing");
    return j_.at(key);
  }

  double number(const std::string& key, double def, double lo, double hi, bool open_lo = false) {
    if (!has(key)) return check(key, def, lo, hi, open_lo);
    const json& v = j_.at(key);
    if (!v.is_number()) fail(at(key), "must be a number");
    return check(key, v.get<double>(), lo, hi, open_lo);
  }
  double required_number(const std::string& key, double lo, double hi, bool open_lo = false) {
    const json& v = get(key);
    if (!v.is_number()) fail(at(key), "must be a number");
    return check(key, v.get<double>(), lo, hi, open_lo);
  }
  int integer(const std::string& key, int def, int lo, int hi) {
    if (!has(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_number_integer()) fail(at(key), "must be an integer");
    const auto x = v.get<long long>();
    if (x < lo || x > hi) {
      fail(at(key), "= " + std::to_string(x) + ": must be in [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
    }
    return static_cast<int>(x);
  }
  std::string string(const std::string& key, const std::string& def) {
    if (!has(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_string()) fail(at(key), "must be a string");
    return v.get<std::string>();
  }
  std::string required_string(const std::string& key) {
    const json& v = get(key);
    if (!v.is_string()) fail(at(key), "must be a string");
    return v.get<std::string>();
  }
  bool boolean(const std::string& key, bool def) {
    if (!has(key)) return def;
    const json& v = j_.at(key);
    if (!v.is_boolean()) fail(at(key), "must be true or false");
    return v.get<bool>();
  }
  template <typename E>
  E choice(const std::string& key, E def, const std::vector<std::pair<std::string, E>>& names) {
    if (!has(key)) return def;
    const json& v = j_.at(key);
    std::string all;
    for (const auto& [n, e] : names) all += (all.empty() ? "" : ", ") + n;
    if (!v.is_string()) fail(at(key), "must be one of " + all);
    for (const auto& [n, e] : names)
      if (n == v.get<std::string>()) return e;
    fail(at(key), "= \"" + field_text(v.get<std::string>()) + "\": must be one of " + all);
  }
  // Each object of the list at `key`, when there is one: read(item), then item.done().
  template <typename F>
  void for_each_in(const std::string& key, F&& read) {
    if (!has(key)) return;
    const json& list = get(key);
    if (!list.is_array()) fail(at(key), "must be a list");
    for (std::size_t k = 0; k < list.size(); ++k) {
      Obj item(list[k], index(at(key), k));
      read(item);
      item.done();
    }
  }
  // Call after reading: any key not read is a typo or an unsupported field.
  void done() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      // The key is the file's text: quoted with its control bytes escaped (fuzz finding 17).
      if (!used_.count(it.key())) fail(at(field_text(it.key())), "unknown field");
    }
  }

 private:
  double check(const std::string& key, double v, double lo, double hi, bool open_lo) const {
    if (!std::isfinite(v) || v < lo || v > hi || (open_lo && v == lo)) {
      fail(at(key), "= " + fmt(v) + ": must be in " + (open_lo ? "(" : "[") + fmt(lo) + ", " +
                        fmt(hi) + "]");
    }
    return v;
  }
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
};

constexpr double kMaxCoord = 1e7;  // 10 km: beyond this a scene is surely a unit mistake

Point2 read_point(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number()) {
    fail(path, "must be [x, y] in mm");
  }
  const Point2 p{j[0].get<double>(), j[1].get<double>()};
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || std::abs(p.x) > kMaxCoord ||
      std::abs(p.y) > kMaxCoord) {
    fail(path, "coordinates must be finite and within ±1e7 mm");
  }
  return p;
}

std::vector<Point2> read_points(const json& j, const std::string& path, std::size_t min_count) {
  if (!j.is_array()) fail(path, "must be a list of [x, y] points");
  if (j.size() < min_count) fail(path, "needs at least " + std::to_string(min_count) + " points");
  std::vector<Point2> pts;
  for (std::size_t i = 0; i < j.size(); ++i) pts.push_back(read_point(j[i], index(path, i)));
  return pts;
}

const std::vector<std::pair<std::string, MaterialKind>> kKindNames = {
    {"paint", MaterialKind::kPaint},       {"carpet", MaterialKind::kCarpet},
    {"baseboard", MaterialKind::kBaseboard}, {"wood", MaterialKind::kWood},
    {"poster", MaterialKind::kPoster},     {"brick", MaterialKind::kBrick},
    {"tile", MaterialKind::kTile},         {"fabric", MaterialKind::kFabric},
    {"ceiling_tile", MaterialKind::kCeilingTile}};
const std::vector<std::pair<std::string, ExposureMode>> kExposureNames = {
    {"auto", ExposureMode::kAuto}, {"manual", ExposureMode::kManual}};
const std::vector<std::pair<std::string, NoiseMode>> kNoiseNames = {{"on", NoiseMode::kOn},
                                                                     {"off", NoiseMode::kOff}};
const std::vector<std::pair<std::string, SpecularMode>> kSpecularNames = {
    {"on", SpecularMode::kOn}, {"off", SpecularMode::kOff}};

template <typename E>
std::string name_of(E e, const std::vector<std::pair<std::string, E>>& names) {
  for (const auto& [n, v] : names)
    if (v == e) return n;
  return "?";
}

double signed_area(const std::vector<Point2>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % poly.size()];
    a += p.x * q.y - q.x * p.y;
  }
  return 0.5 * a;
}

Scene parse(const json& root) {
  Scene s;
  Obj top(root, "");
  const std::string format = top.string("format", kFormat);
  if (format != kFormat) fail("format", "= \"" + field_text(format) + "\": must be \"" + kFormat + "\"");
  s.name = top.string("name", "unnamed");
  s.description = top.string("description", "");

  {
    const json& mats = top.get("materials");
    if (!mats.is_array()) fail("materials", "must be a list");
    for (std::size_t i = 0; i < mats.size(); ++i) {
      Obj o(mats[i], index("materials", i));
      Material m;
      m.name = o.required_string("name");
      m.kind = o.choice("kind", MaterialKind::kPaint, kKindNames);
      m.albedo = o.number("albedo", 0.7, 0.01, 0.95);
      m.contrast = o.number("contrast", 0.0, 0.0, 1.0);
      m.scale_mm = o.number("scale_mm", 0.0, 0.0, 5000.0);
      if (m.scale_mm != 0 && m.scale_mm < 1) fail(o.at("scale_mm"), "must be 0 or in [1, 5000]");
      m.seed = static_cast<std::uint32_t>(o.number("seed", 0, 0, 4294967295.0));
      o.done();
      s.materials.push_back(m);
    }
  }

  top.for_each_in("walls", [&](Obj& o) {
    Wall w;
    w.points = read_points(o.get("points"), o.at("points"), 2);
    w.height_mm = o.number("height_mm", 2700.0, 0.0, 20000.0, true);
    w.material = o.required_string("material");
    w.baseboard_height_mm = o.number("baseboard_height_mm", 0.0, 0.0, 20000.0);
    w.baseboard_material = o.string("baseboard_material", "");
    o.for_each_in("decals", [&](Obj& d) {
      Decal dc;
      dc.material = d.required_string("material");
      dc.from_mm = d.required_number("from_mm", 0.0, kMaxCoord);
      dc.to_mm = d.required_number("to_mm", 0.0, kMaxCoord);
      dc.bottom_mm = d.required_number("bottom_mm", 0.0, 20000.0);
      dc.top_mm = d.required_number("top_mm", 0.0, 20000.0);
      w.decals.push_back(dc);
    });
    o.for_each_in("doorways", [&](Obj& d) {
      Doorway dw;
      dw.from_mm = d.required_number("from_mm", 0.0, kMaxCoord);
      dw.to_mm = d.required_number("to_mm", 0.0, kMaxCoord);
      dw.height_mm = d.number("height_mm", 0.0, 0.0, 20000.0);
      w.doorways.push_back(dw);
    });
    s.walls.push_back(std::move(w));
  });

  top.for_each_in("boxes", [&](Obj& o) {
    Box b;
    const bool has_fp = o.has("footprint");
    const bool has_center = o.has("center_mm");
    if (has_fp == has_center) {
      fail(o.path(), "needs either footprint or center_mm (with size_mm or radius_mm)");
    }
    if (has_fp) {
      b.footprint = read_points(o.get("footprint"), o.at("footprint"), 3);
    } else {
      const Point2 c = read_point(o.get("center_mm"), o.at("center_mm"));
      const double yaw = deg_to_rad(o.number("yaw_deg", 0.0, -360.0, 360.0));
      const double cy = std::cos(yaw), sy = std::sin(yaw);
      if (o.has("size_mm")) {
        const Point2 sz = read_point(o.get("size_mm"), o.at("size_mm"));
        if (!(sz.x > 0 && sz.y > 0)) fail(o.at("size_mm"), "both sides must be > 0");
        const double hx = sz.x / 2, hy = sz.y / 2;
        for (Point2 p : {Point2{-hx, -hy}, Point2{hx, -hy}, Point2{hx, hy}, Point2{-hx, hy}}) {
          b.footprint.push_back({c.x + cy * p.x - sy * p.y, c.y + sy * p.x + cy * p.y});
        }
      } else if (o.has("radius_mm")) {
        const double r = o.required_number("radius_mm", 0.0, 1e5, true);
        const int sides = o.integer("sides", 12, 3, 64);
        for (int k = 0; k < sides; ++k) {
          const double a = yaw + 2.0 * kPi * k / sides;
          b.footprint.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
        }
      } else {
        fail(o.path(), "center_mm needs size_mm or radius_mm");
      }
    }
    b.bottom_mm = o.number("bottom_mm", 0.0, 0.0, 20000.0);
    b.top_mm = o.required_number("top_mm", 0.0, 20000.0, true);
    b.material = o.required_string("material");
    b.top_material = o.string("top_material", "");
    s.boxes.push_back(std::move(b));
  });

  {
    Obj o(top.get("floor"), "floor");
    s.floor.material = o.required_string("material");
    o.for_each_in("regions", [&](Obj& r) {
      FloorRegion fr;
      fr.min_mm = read_point(r.get("min_mm"), r.at("min_mm"));
      fr.max_mm = read_point(r.get("max_mm"), r.at("max_mm"));
      fr.material = r.required_string("material");
      s.floor.regions.push_back(fr);
    });
    o.done();
  }

  if (top.has("ceiling")) {
    Obj o(top.get("ceiling"), "ceiling");
    s.ceiling.present = true;
    s.ceiling.height_mm = o.required_number("height_mm", 0.0, 20000.0, true);
    s.ceiling.material = o.required_string("material");
    o.done();
  } else {
    s.ceiling.present = false;
    s.ceiling.material.clear();
  }

  if (top.has("lighting")) {
    Obj o(top.get("lighting"), "lighting");
    s.lighting.ambient_lux = o.number("ambient_lux", 50.0, 0.0, 1e5);
    s.lighting.level = o.number("level", 1.0, 0.0, 100.0);
    o.for_each_in("fixtures", [&](Obj& f) {
      Fixture fx;
      fx.center_mm = read_point(f.get("center_mm"), f.at("center_mm"));
      if (f.has("size_mm")) fx.size_mm = read_point(f.get("size_mm"), f.at("size_mm"));
      fx.intensity_cd = f.number("intensity_cd", 1200.0, 0.0, 1e6);
      fx.height_mm = f.number("height_mm", 0.0, 0.0, 20000.0);
      s.lighting.fixtures.push_back(fx);
    });
    o.done();
  }

  {
    Obj o(top.get("path"), "path");
    s.path.waypoints_mm = read_points(o.get("waypoints_mm"), o.at("waypoints_mm"), 2);
    s.path.start_heading_given = o.has("start_heading_deg");
    s.path.start_heading_deg = o.number("start_heading_deg", 0.0, -360.0, 360.0);
    s.path.speed_mm_s = o.number("speed_mm_s", 300.0, 0.0, 5000.0, true);
    s.path.turn_rate_deg_s = o.number("turn_rate_deg_s", 45.0, 0.0, 720.0, true);
    s.path.frame_rate_hz = o.number("frame_rate_hz", 10.0, 0.0, 200.0, true);
    s.path.robot_radius_mm = o.number("robot_radius_mm", 250.0, 0.0, 2000.0);
    o.done();
  }

  if (top.has("camera")) {
    Obj o(top.get("camera"), "camera");
    CameraRig& c = s.camera;
    c.width = o.integer("width", 320, 16, 4096);
    c.height = o.integer("height", 240, 16, 4096);
    c.focal_length_mm = o.number("focal_length_mm", 6.0, 0.0, 100.0, true);
    c.sensor_width_mm = o.number("sensor_width_mm", 7.68, 0.0, 100.0, true);
    c.baseline_mm = o.number("baseline_mm", 90.0, 0.0, 2000.0, true);
    c.supersample = o.integer("supersample", 2, 2, 8);
    c.mount_yaw_deg = o.number("mount_yaw_deg", 0.0, -360.0, 360.0);
    c.mount_offset_x_mm = o.number("mount_offset_x_mm", 216.0, -5000.0, 5000.0);
    c.mount_offset_y_mm = o.number("mount_offset_y_mm", 0.0, -5000.0, 5000.0);
    c.mount_height_mm = o.number("mount_height_mm", 470.0, 0.0, 10000.0, true);
    c.tilt_deg = o.number("tilt_deg", 0.0, -45.0, 45.0);
    if (o.has("sensor")) {
      Obj so(o.get("sensor"), o.at("sensor"));
      Sensor& n = c.sensor;
      n.exposure = so.choice("exposure", ExposureMode::kAuto, kExposureNames);
      n.exposure_ms = so.number("exposure_ms", 10.0, 0.0, 1000.0, true);
      n.gain = so.number("gain", 1.0, 1.0, 64.0);
      n.max_exposure_ms = so.number("max_exposure_ms", 50.0, 0.0, 1000.0, true);
      n.max_gain = so.number("max_gain", 16.0, 1.0, 64.0);
      n.target_level_dn = so.number("target_level_dn", 110.0, 10.0, 245.0);
      n.sensitivity_e_per_nit_ms = so.number("sensitivity_e_per_nit_ms", 54.0, 0.0, 1e6, true);
      n.full_well_e = so.number("full_well_e", 30000.0, 100.0, 1e7);
      n.read_noise_e = so.number("read_noise_e", 20.0, 0.0, 1e4);
      n.black_level_dn = so.number("black_level_dn", 2.0, 0.0, 64.0);
      n.noise = so.choice("noise", NoiseMode::kOn, kNoiseNames);
      so.done();
    }
    o.done();
  }

  s.sonar.transducers = SonarRing::pioneer_p2at8();
  if (top.has("sonar")) {
    Obj o(top.get("sonar"), "sonar");
    SonarRing& r = s.sonar;
    r.enabled = o.boolean("enabled", true);
    r.height_mm = o.number("height_mm", 250.0, 0.0, 5000.0, true);
    r.cone_deg = o.number("cone_deg", 30.0, 0.0, 120.0, true);
    r.min_range_mm = o.number("min_range_mm", 150.0, 0.0, 20000.0);
    r.max_range_mm = o.number("max_range_mm", 5000.0, 0.0, 20000.0, true);
    r.range_noise_mm = o.number("range_noise_mm", 10.0, 0.0, 1000.0);
    r.specular = o.choice("specular", SpecularMode::kOn, kSpecularNames);
    r.specular_limit_deg = o.number("specular_limit_deg", 40.0, 0.0, 90.0, true);
    r.rays = o.integer("rays", 31, 1, 1001);
    if (o.has("transducers")) {
      const json& ts = o.get("transducers");
      if (!ts.is_array() || ts.empty()) fail(o.at("transducers"), "must be a non-empty list");
      r.transducers.clear();
      for (std::size_t k = 0; k < ts.size(); ++k) {
        Obj t(ts[k], index(o.at("transducers"), k));
        Transducer td;
        td.x_mm = t.required_number("x_mm", -5000.0, 5000.0);
        td.y_mm = t.required_number("y_mm", -5000.0, 5000.0);
        td.yaw_deg = t.required_number("yaw_deg", -360.0, 360.0);
        t.done();
        r.transducers.push_back(td);
      }
    }
    o.done();
  }

  if (top.has("odometry")) {
    Obj o(top.get("odometry"), "odometry");
    s.odometry.trans_var_mm2_per_m = o.number("trans_var_mm2_per_m", 0.0, 0.0, 1e6);
    s.odometry.heading_var_deg2_per_m = o.number("heading_var_deg2_per_m", 0.0, 0.0, 1e4);
    s.odometry.heading_var_deg2_per_deg = o.number("heading_var_deg2_per_deg", 0.0, 0.0, 100.0);
    o.done();
  }

  if (top.has("ground_truth")) {
    Obj o(top.get("ground_truth"), "ground_truth");
    s.ground_truth.resolution_mm = o.number("resolution_mm", 100.0, 10.0, 1000.0);
    s.ground_truth.visible_range_mm = o.number("visible_range_mm", 5000.0, 0.0, 1e5, true);
    o.done();
  }
  top.done();

  // Footprints are stored counter-clockwise whatever order the file used.
  for (Box& b : s.boxes) {
    if (signed_area(b.footprint) < 0) std::reverse(b.footprint.begin(), b.footprint.end());
  }
  return s;
}

// Distance from point p to segment ab.
double point_segment_distance(Point2 p, Point2 a, Point2 b) {
  const Point2 ab = b - a, ap = p - a;
  const double len2 = ab.x * ab.x + ab.y * ab.y;
  double t = len2 > 0 ? (ap.x * ab.x + ap.y * ab.y) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const Point2 q = a + t * ab;
  return std::hypot(p.x - q.x, p.y - q.y);
}

double cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }

bool segments_intersect(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 &&
         d4 != 0;
}

double segment_segment_distance(Point2 a, Point2 b, Point2 c, Point2 d) {
  if (segments_intersect(a, b, c, d)) return 0.0;
  return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d),
                   point_segment_distance(c, a, b), point_segment_distance(d, a, b)});
}

bool inside_convex(Point2 p, const std::vector<Point2>& poly) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    if (cross(poly[(i + 1) % poly.size()] - poly[i], p - poly[i]) < 0) return false;
  }
  return true;
}

// "field = value: rule" when the reason starts with the value, else "field: reason".
std::string field_message(const std::string& path, const std::string& reason) {
  return path + (reason.rfind("= ", 0) == 0 ? " " : ": ") + reason;
}

Status field_error(const std::string& path, const std::string& reason) {
  return Status::error(field_message(path, reason));
}

Status check_material(const Scene& s, const std::string& name, const std::string& path) {
  if (name.empty()) return field_error(path, "missing material name");
  if (s.material_index(name) < 0) {
    return field_error(path, "= \"" + field_text(name) + "\": no material of that name in materials");
  }
  return Status::ok();
}

}  // namespace

StereoRig CameraRig::rig() const {
  StereoRig r;
  const double f = focal_length_mm / pixel_pitch_mm();
  r.intrinsics = {f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height};
  r.baseline_mm = baseline_mm;
  return r;
}

Mount CameraRig::mount() const {
  return Mount{deg_to_rad(mount_yaw_deg), mount_offset_x_mm, mount_offset_y_mm, mount_height_mm,
               deg_to_rad(tilt_deg)};
}

std::vector<Transducer> SonarRing::pioneer_p2at8() {
  // Front array at ±10, ±30, ±50, ±90 degrees on the nose of a P2-AT8 body, the rear array
  // mirrored (positions approximate the robot's published sonar layout).
  const double xs[4] = {240, 220, 185, 145};
  const double ys[4] = {25, 80, 115, 130};
  const double yaws[4] = {10, 30, 50, 90};
  std::vector<Transducer> t;
  for (int i = 3; i >= 0; --i) t.push_back({xs[i], ys[i], yaws[i]});        // left to front
  for (int i = 0; i < 4; ++i) t.push_back({xs[i], -ys[i], -yaws[i]});       // front to right
  for (int i = 3; i >= 0; --i) t.push_back({-xs[i], -ys[i], -180 + yaws[i]});  // rear, right
  for (int i = 0; i < 4; ++i) t.push_back({-xs[i], ys[i], 180 - yaws[i]});     // rear, left
  return t;
}

int Scene::material_index(const std::string& n) const {
  for (std::size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == n) return static_cast<int>(i);
  return -1;
}

double polyline_length(const std::vector<Point2>& pts) {
  double len = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) len += std::hypot(pts[i].x - pts[i - 1].x,
                                                                 pts[i].y - pts[i - 1].y);
  return len;
}

Status validate(const Scene& s) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.materials.size(); ++i) {
    const Material& m = s.materials[i];
    const std::string p = index("materials", i);
    if (m.name.empty()) return field_error(p + ".name", "must not be empty");
    if (!names.insert(m.name).second) {
      return field_error(p + ".name", "= \"" + field_text(m.name) + "\": defined twice");
    }
    if (!(m.albedo >= 0.01 && m.albedo <= 0.95)) {
      return field_error(p + ".albedo", "= " + fmt(m.albedo) + ": must be in [0.01, 0.95]");
    }
    if (!(m.contrast >= 0 && m.contrast <= 1)) {
      return field_error(p + ".contrast", "= " + fmt(m.contrast) + ": must be in [0, 1]");
    }
    if (!(m.scale_mm == 0 || (m.scale_mm >= 1 && m.scale_mm <= 5000))) {
      return field_error(p + ".scale_mm", "= " + fmt(m.scale_mm) + ": must be 0 or in [1, 5000]");
    }
  }
  for (std::size_t i = 0; i < s.walls.size(); ++i) {
    const Wall& w = s.walls[i];
    const std::string p = index("walls", i);
    if (w.points.size() < 2) return field_error(p + ".points", "needs at least 2 points");
    for (std::size_t k = 1; k < w.points.size(); ++k) {
      const Point2 d = w.points[k] - w.points[k - 1];
      if (std::hypot(d.x, d.y) < 1.0) {
        return field_error(index(p + ".points", k), "repeats the previous point (< 1 mm apart)");
      }
    }
    if (!(w.height_mm > 0 && w.height_mm <= 20000)) {
      return field_error(p + ".height_mm", "= " + fmt(w.height_mm) + ": must be in (0, 20000]");
    }
    STEREOMAP_RETURN_IF_ERROR(check_material(s, w.material, p + ".material"));
    if (w.baseboard_height_mm > 0) {
      if (w.baseboard_height_mm >= w.height_mm) {
        return field_error(p + ".baseboard_height_mm",
                           "= " + fmt(w.baseboard_height_mm) + ": must be below height_mm");
      }
      STEREOMAP_RETURN_IF_ERROR(
          check_material(s, w.baseboard_material, p + ".baseboard_material"));
    }
    const double len = polyline_length(w.points);
    for (std::size_t k = 0; k < w.decals.size(); ++k) {
      const Decal& d = w.decals[k];
      const std::string dp = index(p + ".decals", k);
      STEREOMAP_RETURN_IF_ERROR(check_material(s, d.material, dp + ".material"));
      if (!(d.from_mm >= 0 && d.to_mm > d.from_mm && d.to_mm <= len + 1e-6)) {
        return field_error(dp, "from_mm/to_mm = " + fmt(d.from_mm) + "/" + fmt(d.to_mm) +
                                   ": need 0 <= from_mm < to_mm <= wall length " + fmt(len));
      }
      if (!(d.bottom_mm >= 0 && d.top_mm > d.bottom_mm && d.top_mm <= w.height_mm)) {
        return field_error(dp, "bottom_mm/top_mm = " + fmt(d.bottom_mm) + "/" + fmt(d.top_mm) +
                                   ": need 0 <= bottom_mm < top_mm <= wall height");
      }
    }
    std::vector<std::pair<double, double>> spans;
    for (std::size_t k = 0; k < w.doorways.size(); ++k) {
      const Doorway& d = w.doorways[k];
      const std::string dp = index(p + ".doorways", k);
      if (!(d.from_mm >= 0 && d.to_mm > d.from_mm && d.to_mm <= len + 1e-6)) {
        return field_error(dp, "from_mm/to_mm = " + fmt(d.from_mm) + "/" + fmt(d.to_mm) +
                                   ": need 0 <= from_mm < to_mm <= wall length " + fmt(len));
      }
      if (d.height_mm < 0 || d.height_mm > w.height_mm) {
        return field_error(dp + ".height_mm", "= " + fmt(d.height_mm) +
                                                  ": must be in [0, wall height]");
      }
      for (const auto& [a, b] : spans) {
        if (d.from_mm < b && a < d.to_mm) return field_error(dp, "overlaps an earlier doorway");
      }
      spans.emplace_back(d.from_mm, d.to_mm);
    }
  }
  for (std::size_t i = 0; i < s.boxes.size(); ++i) {
    const Box& b = s.boxes[i];
    const std::string p = index("boxes", i);
    if (b.footprint.size() < 3) return field_error(p + ".footprint", "needs at least 3 points");
    const double area = signed_area(b.footprint);
    if (std::abs(area) < 1.0) return field_error(p + ".footprint", "has no area");
    const double sign = area > 0 ? 1.0 : -1.0;
    const std::size_t n = b.footprint.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Point2 a = b.footprint[k], c = b.footprint[(k + 1) % n],
                   d = b.footprint[(k + 2) % n];
      if (std::hypot(c.x - a.x, c.y - a.y) < 1.0) {
        return field_error(index(p + ".footprint", (k + 1) % n), "repeats the previous point");
      }
      if (sign * cross(c - a, d - c) < -1e-9 * std::abs(area)) {
        return field_error(index(p + ".footprint", (k + 1) % n), "makes the footprint non-convex");
      }
    }
    if (!(b.bottom_mm >= 0 && b.top_mm > b.bottom_mm && b.top_mm <= 20000)) {
      return field_error(p, "bottom_mm/top_mm = " + fmt(b.bottom_mm) + "/" + fmt(b.top_mm) +
                                ": need 0 <= bottom_mm < top_mm <= 20000");
    }
    STEREOMAP_RETURN_IF_ERROR(check_material(s, b.material, p + ".material"));
    if (!b.top_material.empty()) {
      STEREOMAP_RETURN_IF_ERROR(check_material(s, b.top_material, p + ".top_material"));
    }
  }
  STEREOMAP_RETURN_IF_ERROR(check_material(s, s.floor.material, "floor.material"));
  for (std::size_t k = 0; k < s.floor.regions.size(); ++k) {
    const FloorRegion& r = s.floor.regions[k];
    const std::string rp = index("floor.regions", k);
    if (!(r.max_mm.x > r.min_mm.x && r.max_mm.y > r.min_mm.y)) {
      return field_error(rp, "max_mm must exceed min_mm on both axes");
    }
    STEREOMAP_RETURN_IF_ERROR(check_material(s, r.material, rp + ".material"));
  }
  if (s.ceiling.present) {
    STEREOMAP_RETURN_IF_ERROR(check_material(s, s.ceiling.material, "ceiling.material"));
    if (!(s.ceiling.height_mm > 0)) return field_error("ceiling.height_mm", "must be > 0");
  }
  if (!(s.lighting.ambient_lux >= 0) || !(s.lighting.level >= 0)) {
    return field_error("lighting", "ambient_lux and level must be >= 0");
  }
  for (std::size_t k = 0; k < s.lighting.fixtures.size(); ++k) {
    const Fixture& f = s.lighting.fixtures[k];
    const std::string fp = index("lighting.fixtures", k);
    if (!(f.size_mm.x > 0 && f.size_mm.y > 0)) {
      return field_error(fp + ".size_mm", "both sides must be > 0");
    }
    if (f.height_mm == 0 && !s.ceiling.present) {
      return field_error(fp + ".height_mm", "needed when the scene has no ceiling");
    }
    const double h = f.height_mm > 0 ? f.height_mm : s.ceiling.height_mm;
    if (h <= s.camera.mount_height_mm) {
      return field_error(fp + ".height_mm", "= " + fmt(h) + ": must be above the camera");
    }
    if (!(f.intensity_cd >= 0)) return field_error(fp + ".intensity_cd", "must be >= 0");
  }

  // The camera.
  const CameraRig& c = s.camera;
  if (c.width < 16 || c.width > 4096 || c.height < 16 || c.height > 4096) {
    return field_error("camera.width/height", std::to_string(c.width) + "x" +
                                                  std::to_string(c.height) +
                                                  ": must be in [16, 4096]");
  }
  if (c.supersample < 2 || c.supersample > 8) {
    return field_error("camera.supersample",
                       "= " + std::to_string(c.supersample) + ": must be in [2, 8]");
  }
  if (!(c.tilt_deg >= -45 && c.tilt_deg <= 45)) {
    return field_error("camera.tilt_deg", "= " + fmt(c.tilt_deg) + ": must be in [-45, 45]");
  }
  if (!(c.focal_length_mm > 0) || !(c.sensor_width_mm > 0) || !(c.baseline_mm > 0) ||
      !(c.mount_height_mm > 0)) {
    return field_error("camera", "focal_length_mm, sensor_width_mm, baseline_mm and "
                                 "mount_height_mm must be > 0");
  }
  {
    // The steepest ray must still point forward in the level frame (the renderer relies on it).
    const StereoRig rig = c.rig();
    const double half_v = std::atan(std::max(rig.intrinsics.cy + 1, c.height - rig.intrinsics.cy) /
                                    rig.intrinsics.fy);
    if (std::abs(deg_to_rad(c.tilt_deg)) + half_v >= deg_to_rad(80.0)) {
      return field_error("camera.tilt_deg", "= " + fmt(c.tilt_deg) +
                                                ": tilt plus half the vertical field of view "
                                                "must stay below 80 degrees");
    }
  }
  if (s.ceiling.present && c.mount_height_mm >= s.ceiling.height_mm) {
    return field_error("camera.mount_height_mm", "= " + fmt(c.mount_height_mm) +
                                                     ": must be below the ceiling");
  }
  const Sensor& n = c.sensor;
  if (!(n.exposure_ms > 0 && n.max_exposure_ms > 0 && n.gain >= 1 && n.max_gain >= 1 &&
        n.full_well_e >= 100 && n.read_noise_e >= 0 && n.sensitivity_e_per_nit_ms > 0)) {
    return field_error("camera.sensor", "exposure, gain, full well and sensitivity must be "
                                        "positive (gains >= 1)");
  }

  // The path.
  const Path& path = s.path;
  if (path.waypoints_mm.size() < 2) return field_error("path.waypoints_mm", "needs 2 points");
  for (std::size_t k = 1; k < path.waypoints_mm.size(); ++k) {
    const Point2 d = path.waypoints_mm[k] - path.waypoints_mm[k - 1];
    if (std::hypot(d.x, d.y) < 1.0) {
      return field_error(index("path.waypoints_mm", k), "repeats the previous waypoint");
    }
  }
  if (!(path.speed_mm_s > 0) || !(path.turn_rate_deg_s > 0) || !(path.frame_rate_hz > 0)) {
    return field_error("path", "speed_mm_s, turn_rate_deg_s and frame_rate_hz must be > 0");
  }
  // The robot must not drive through walls or boxes: each leg keeps robot_radius_mm clear.
  const double r = path.robot_radius_mm;
  for (std::size_t k = 1; k < path.waypoints_mm.size(); ++k) {
    const Point2 a = path.waypoints_mm[k - 1], b = path.waypoints_mm[k];
    const std::string leg = "path.waypoints_mm[" + std::to_string(k - 1) + "]->[" +
                            std::to_string(k) + "]";
    for (std::size_t i = 0; i < s.walls.size(); ++i) {
      const Wall& w = s.walls[i];
      double along = 0;
      for (std::size_t j = 1; j < w.points.size(); ++j) {
        const Point2 p = w.points[j - 1], q = w.points[j];
        const double seg = std::hypot(q.x - p.x, q.y - p.y);
        // Pieces of this segment outside every doorway are solid.
        std::vector<std::pair<double, double>> solid{{along, along + seg}};
        for (const Doorway& d : w.doorways) {
          std::vector<std::pair<double, double>> next;
          for (auto [lo, hi] : solid) {
            if (d.to_mm <= lo || d.from_mm >= hi) {
              next.emplace_back(lo, hi);
              continue;
            }
            if (d.from_mm > lo) next.emplace_back(lo, d.from_mm);
            if (d.to_mm < hi) next.emplace_back(d.to_mm, hi);
          }
          solid = std::move(next);
        }
        for (auto [lo, hi] : solid) {
          const Point2 u = (1.0 / seg) * (q - p);
          const Point2 p0 = p + (lo - along) * u, p1 = p + (hi - along) * u;
          const double dist = segment_segment_distance(a, b, p0, p1);
          if (dist < r) {
            return field_error(leg, "passes " + fmt(std::round(dist)) + " mm from walls[" +
                                        std::to_string(i) + "] (robot_radius_mm = " + fmt(r) +
                                        ")");
          }
        }
        along += seg;
      }
    }
    for (std::size_t i = 0; i < s.boxes.size(); ++i) {
      const Box& bx = s.boxes[i];
      // Obstacles above the robot's camera do not block it (e.g. a high shelf).
      if (bx.bottom_mm > c.mount_height_mm + 100.0) continue;
      double dist = inside_convex(a, bx.footprint) ? 0.0 : 1e18;
      for (std::size_t j = 0; j < bx.footprint.size(); ++j) {
        dist = std::min(dist, segment_segment_distance(a, b, bx.footprint[j],
                                                       bx.footprint[(j + 1) % bx.footprint.size()]));
      }
      if (dist < r) {
        return field_error(leg, "passes " + fmt(std::round(dist)) + " mm from boxes[" +
                                    std::to_string(i) + "] (robot_radius_mm = " + fmt(r) + ")");
      }
    }
  }

  // The sonar ring.
  const SonarRing& so = s.sonar;
  if (so.enabled) {
    if (so.transducers.empty()) return field_error("sonar.transducers", "must not be empty");
    if (!(so.min_range_mm >= 0 && so.max_range_mm > so.min_range_mm)) {
      return field_error("sonar", "min_range_mm/max_range_mm = " + fmt(so.min_range_mm) + "/" +
                                      fmt(so.max_range_mm) + ": need 0 <= min < max");
    }
    if (so.rays < 1) return field_error("sonar.rays", "must be >= 1");
  }
  const OdometryNoise& od = s.odometry;
  if (!(od.trans_var_mm2_per_m >= 0 && od.heading_var_deg2_per_m >= 0 &&
        od.heading_var_deg2_per_deg >= 0)) {
    return field_error("odometry", "variances must be >= 0");
  }
  if (!(s.ground_truth.resolution_mm >= 10 && s.ground_truth.resolution_mm <= 1000)) {
    return field_error("ground_truth.resolution_mm", "= " + fmt(s.ground_truth.resolution_mm) +
                                                         ": must be in [10, 1000]");
  }
  if (!(s.ground_truth.visible_range_mm > 0)) {
    return field_error("ground_truth.visible_range_mm", "must be > 0");
  }
  return Status::ok();
}

Expected<Scene> parse_scene(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann reports a byte offset; a line number is what a person editing the file needs.
    std::size_t line = 1;
    for (std::size_t i = 0; i < std::min(e.byte, text.size()); ++i) line += text[i] == '\n';
    return Status::error(source + ": not valid JSON (line " + std::to_string(line) + ")");
  } catch (const json::exception&) {
    // A number past double's range ("1e5555", fuzz/scene_fuzzer) is out_of_range, not a
    // parse_error; it escaped to std::terminate.
    return Status::error(source + ": not valid JSON (a number out of range)");
  }
  Scene scene;
  try {
    scene = parse(root);
  } catch (const FieldError& e) {
    return Status::error(source + ": " + field_message(e.path, e.reason));
  }
  Status st = validate(scene);
  if (!st) return Status::error(source + ": " + st.message());
  return scene;
}

Expected<Scene> load_scene(const std::filesystem::path& path) {
  auto text = read_file(path, kMaxSettingsFileBytes, "a scene");
  if (!text) return text.status();
  return parse_scene(*text, path.string());
}

namespace {
using ojson = nlohmann::ordered_json;
ojson point_json(Point2 p) { return ojson::array({p.x, p.y}); }
ojson points_json(const std::vector<Point2>& pts) {
  ojson a = ojson::array();
  for (Point2 p : pts) a.push_back(point_json(p));
  return a;
}

// Puts short innermost lists ([x, y] points) on one line, so scene files stay readable.
std::string compact_lists(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (in_string) {
      out += text[i];
      if (text[i] == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (text[i] == '"') {
        in_string = false;
      }
      continue;
    }
    if (text[i] == '"') in_string = true;
    if (text[i] == '[') {
      // Only lists of plain numbers: no nested list, object or string before the ']'.
      const std::size_t close = text.find_first_of("[]{\"", i + 1);
      if (close != std::string::npos && text[close] == ']') {
        std::string inner;
        bool space = false;
        for (std::size_t k = i + 1; k < close; ++k) {
          const char c = text[k];
          if (c == ' ' || c == '\n') {
            space = true;
            continue;
          }
          if (space && !inner.empty() && inner.back() == ',') inner += ' ';
          space = false;
          inner += c;
        }
        if (inner.size() < 60) {
          out += '[' + inner + ']';
          i = close;
          continue;
        }
      }
    }
    out += text[i];
  }
  return out;
}
}  // namespace

std::string scene_to_json(const Scene& s) {
  ojson j;
  j["format"] = kFormat;
  j["name"] = s.name;
  j["description"] = s.description;
  ojson mats = ojson::array();
  for (const Material& m : s.materials) {
    mats.push_back({{"name", m.name}, {"kind", name_of(m.kind, kKindNames)},
                    {"albedo", m.albedo}, {"contrast", m.contrast}, {"scale_mm", m.scale_mm},
                    {"seed", m.seed}});
  }
  j["materials"] = mats;
  ojson walls = ojson::array();
  for (const Wall& w : s.walls) {
    ojson o = {{"points", points_json(w.points)}, {"height_mm", w.height_mm},
              {"material", w.material}};
    if (w.baseboard_height_mm > 0) {
      o["baseboard_height_mm"] = w.baseboard_height_mm;
      o["baseboard_material"] = w.baseboard_material;
    }
    if (!w.decals.empty()) {
      ojson ds = ojson::array();
      for (const Decal& d : w.decals) {
        ds.push_back({{"material", d.material}, {"from_mm", d.from_mm}, {"to_mm", d.to_mm},
                      {"bottom_mm", d.bottom_mm}, {"top_mm", d.top_mm}});
      }
      o["decals"] = ds;
    }
    if (!w.doorways.empty()) {
      ojson ds = ojson::array();
      for (const Doorway& d : w.doorways) {
        ds.push_back({{"from_mm", d.from_mm}, {"to_mm", d.to_mm}, {"height_mm", d.height_mm}});
      }
      o["doorways"] = ds;
    }
    walls.push_back(o);
  }
  j["walls"] = walls;
  ojson boxes = ojson::array();
  for (const Box& b : s.boxes) {
    ojson o = {{"footprint", points_json(b.footprint)}, {"bottom_mm", b.bottom_mm},
              {"top_mm", b.top_mm}, {"material", b.material}};
    if (!b.top_material.empty()) o["top_material"] = b.top_material;
    boxes.push_back(o);
  }
  j["boxes"] = boxes;
  ojson regions = ojson::array();
  for (const FloorRegion& r : s.floor.regions) {
    regions.push_back({{"min_mm", point_json(r.min_mm)}, {"max_mm", point_json(r.max_mm)},
                       {"material", r.material}});
  }
  j["floor"] = {{"material", s.floor.material}, {"regions", regions}};
  if (s.ceiling.present) {
    j["ceiling"] = {{"height_mm", s.ceiling.height_mm}, {"material", s.ceiling.material}};
  }
  ojson fixtures = ojson::array();
  for (const Fixture& f : s.lighting.fixtures) {
    fixtures.push_back({{"center_mm", point_json(f.center_mm)}, {"size_mm", point_json(f.size_mm)},
                        {"intensity_cd", f.intensity_cd}, {"height_mm", f.height_mm}});
  }
  j["lighting"] = {{"ambient_lux", s.lighting.ambient_lux}, {"level", s.lighting.level},
                   {"fixtures", fixtures}};
  ojson path = {{"waypoints_mm", points_json(s.path.waypoints_mm)},
               {"speed_mm_s", s.path.speed_mm_s},
               {"turn_rate_deg_s", s.path.turn_rate_deg_s},
               {"frame_rate_hz", s.path.frame_rate_hz},
               {"robot_radius_mm", s.path.robot_radius_mm}};
  if (s.path.start_heading_given) path["start_heading_deg"] = s.path.start_heading_deg;
  j["path"] = path;
  const CameraRig& c = s.camera;
  const Sensor& n = c.sensor;
  j["camera"] = {
      {"width", c.width},
      {"height", c.height},
      {"focal_length_mm", c.focal_length_mm},
      {"sensor_width_mm", c.sensor_width_mm},
      {"baseline_mm", c.baseline_mm},
      {"supersample", c.supersample},
      {"mount_yaw_deg", c.mount_yaw_deg},
      {"mount_offset_x_mm", c.mount_offset_x_mm},
      {"mount_offset_y_mm", c.mount_offset_y_mm},
      {"mount_height_mm", c.mount_height_mm},
      {"tilt_deg", c.tilt_deg},
      {"sensor",
       {{"exposure", name_of(n.exposure, kExposureNames)},
        {"exposure_ms", n.exposure_ms},
        {"gain", n.gain},
        {"max_exposure_ms", n.max_exposure_ms},
        {"max_gain", n.max_gain},
        {"target_level_dn", n.target_level_dn},
        {"sensitivity_e_per_nit_ms", n.sensitivity_e_per_nit_ms},
        {"full_well_e", n.full_well_e},
        {"read_noise_e", n.read_noise_e},
        {"black_level_dn", n.black_level_dn},
        {"noise", name_of(n.noise, kNoiseNames)}}}};
  ojson ts = ojson::array();
  for (const Transducer& t : s.sonar.transducers) {
    ts.push_back({{"x_mm", t.x_mm}, {"y_mm", t.y_mm}, {"yaw_deg", t.yaw_deg}});
  }
  j["sonar"] = {{"enabled", s.sonar.enabled},
                {"height_mm", s.sonar.height_mm},
                {"cone_deg", s.sonar.cone_deg},
                {"min_range_mm", s.sonar.min_range_mm},
                {"max_range_mm", s.sonar.max_range_mm},
                {"range_noise_mm", s.sonar.range_noise_mm},
                {"specular", name_of(s.sonar.specular, kSpecularNames)},
                {"specular_limit_deg", s.sonar.specular_limit_deg},
                {"rays", s.sonar.rays},
                {"transducers", ts}};
  j["odometry"] = {{"trans_var_mm2_per_m", s.odometry.trans_var_mm2_per_m},
                   {"heading_var_deg2_per_m", s.odometry.heading_var_deg2_per_m},
                   {"heading_var_deg2_per_deg", s.odometry.heading_var_deg2_per_deg}};
  j["ground_truth"] = {{"resolution_mm", s.ground_truth.resolution_mm},
                       {"visible_range_mm", s.ground_truth.visible_range_mm}};
  return compact_lists(j.dump(2)) + "\n";
}

}  // namespace stereomap::sim
