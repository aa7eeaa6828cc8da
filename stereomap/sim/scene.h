#pragma once
// A simulated world as a scene file describes it (docs/scene-format.md): a floor plan of vertical
// walls and box obstacles, their procedural materials, ceiling lights, the robot's path, the
// stereo rig and the sonar ring. Millimetres and degrees, as in the file; the renderer compiles
// this into its own fast form (world.h).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"

namespace stereomap::sim {

/// The procedural patterns a material can have (docs/scene-format.md#materials).
enum class MaterialKind {
  kPaint,        ///< low-texture paint: the albedo with faint multi-scale noise
  kCarpet,       ///< patterned carpet: a two-tone repeating motif over fibre noise
  kBaseboard,    ///< dark vinyl cove base: nearly uniform, faint noise
  kWood,         ///< planks with wavy grain stripes along u
  kPoster,       ///< bold random blocks and strokes, high contrast
  kBrick,        ///< running-bond bricks with lighter mortar joints
  kTile,         ///< square floor tiles with grout lines and speckle
  kFabric,       ///< woven upholstery: fine weave, low contrast
  kCeilingTile,  ///< acoustic ceiling tiles in a T-bar grid, fissured
};

/// A material: a procedural albedo pattern defined in world units.
struct Material {
  std::string name;                          ///< referenced by walls, boxes, floor, ceiling
  MaterialKind kind = MaterialKind::kPaint;  ///< the pattern
  double albedo = 0.7;    ///< mean diffuse reflectance; [0.01, 0.95]
  double contrast = 0.0;  ///< relative pattern amplitude; 0 = the kind's default; [0, 1]
  double scale_mm = 0.0;  ///< main feature size; 0 = the kind's default; [1, 5000]
  std::uint32_t seed = 0; ///< pattern seed; 0 = derived from the name
};

/// A rectangle of another material on a wall (a poster, a patterned sheet, a partition panel),
/// placed by distance along the wall's polyline and height above the floor.
struct Decal {
  std::string material;
  double from_mm = 0.0;    ///< start, along the polyline from its first point; >= 0
  double to_mm = 0.0;      ///< end; > from_mm, <= polyline length
  double bottom_mm = 0.0;  ///< >= 0
  double top_mm = 0.0;     ///< > bottom_mm, <= wall height
};

/// An opening in a wall, by distance along its polyline. Above `height_mm` the wall continues
/// (a lintel); the opening is free space in the ground-truth map.
struct Doorway {
  double from_mm = 0.0;
  double to_mm = 0.0;
  double height_mm = 0.0;  ///< top of the opening; 0 = the wall's full height (no lintel)
};

/// A vertical wall along a 2D polyline, visible from both sides.
struct Wall {
  std::vector<Point2> points;   ///< >= 2 points, mm; consecutive points distinct
  double height_mm = 2700.0;    ///< (0, 20000]
  std::string material;
  double baseboard_height_mm = 0.0;  ///< 0 = none; [0, height_mm)
  std::string baseboard_material;    ///< required when baseboard_height_mm > 0
  std::vector<Decal> decals;
  std::vector<Doorway> doorways;     ///< must not overlap
};

/// An obstacle: a vertical prism over a convex footprint from `bottom_mm` to `top_mm` (a raised
/// slab such as a table top has bottom_mm > 0; the robot's camera can see under it).
struct Box {
  std::vector<Point2> footprint;  ///< convex, >= 3 vertices, counter-clockwise (fixed on load)
  double bottom_mm = 0.0;         ///< [0, top_mm)
  double top_mm = 700.0;          ///< (bottom_mm, 20000]
  std::string material;           ///< sides
  std::string top_material;       ///< top and underside; empty = `material`
};

/// A floor rectangle of another material (a rug, carpet under furniture).
struct FloorRegion {
  Point2 min_mm;
  Point2 max_mm;  ///< > min_mm on both axes
  std::string material;
};

struct Floor {
  std::string material;
  std::vector<FloorRegion> regions;  ///< later regions win where they overlap
};

struct Ceiling {
  bool present = true;       ///< false: open above (rays that miss everything see black)
  double height_mm = 2700.0; ///< above every wall's base; (0, 20000]
  std::string material;
};

/// A ceiling light fixture: a downward Lambertian emitter (intensity I·cos θ from straight
/// down), drawn as a bright axis-aligned rectangle at its height.
struct Fixture {
  Point2 center_mm;
  Point2 size_mm{600.0, 1200.0};  ///< x and y extent of the glowing panel, mm; > 0
  double intensity_cd = 1200.0;   ///< luminous intensity straight down, candela; [0, 1e6]
  double height_mm = 0.0;         ///< 0 = at the ceiling
};

struct Lighting {
  double ambient_lux = 50.0;  ///< uniform indirect illuminance on every surface; [0, 1e5]
  double level = 1.0;         ///< multiplies every fixture and the ambient term; [0, 100]
  std::vector<Fixture> fixtures;
};

/// The robot's route: straight drives between waypoints at `speed_mm_s`, turning in place at
/// each waypoint at `turn_rate_deg_s` (a skid-steered Pioneer turns on the spot).
struct Path {
  std::vector<Point2> waypoints_mm;  ///< >= 2, consecutive ones distinct
  double start_heading_deg = 0.0;    ///< heading at the first waypoint before turning
  bool start_heading_given = false;  ///< false: start facing the second waypoint
  double speed_mm_s = 300.0;         ///< (0, 5000]
  double turn_rate_deg_s = 45.0;     ///< (0, 720]
  double frame_rate_hz = 10.0;       ///< (0, 200]; the thesis ran at 10 Hz
  double robot_radius_mm = 250.0;    ///< clearance the path keeps from walls and boxes; [0, 2000]
};

/// Auto exposure (meter the scene, then exposure time, then gain) or fixed settings.
enum class ExposureMode { kAuto, kManual };
/// Photon shot noise and read noise on or off (off only for tests and clean references).
enum class NoiseMode { kOn, kOff };

/// The image sensor behind each lens (both cameras share it). Defaults and their derivation:
/// docs/simulator.md#sensor.
struct Sensor {
  ExposureMode exposure = ExposureMode::kAuto;
  double exposure_ms = 10.0;      ///< manual exposure; (0, 1000]
  double gain = 1.0;              ///< manual analogue gain; [1, 64]
  double max_exposure_ms = 50.0;  ///< auto exposure limit (half a 10 Hz frame); (0, 1000]
  double max_gain = 16.0;         ///< auto gain limit; [1, 64]
  double target_level_dn = 110.0; ///< auto exposure aims the mean here; [10, 245]
  double sensitivity_e_per_nit_ms = 54.0;  ///< electrons per (cd/m² · ms) per pixel; (0, 1e6]
  double full_well_e = 30000.0;   ///< electrons that saturate a pixel (255 at gain 1); [100, 1e7]
  double read_noise_e = 20.0;     ///< σ of the read noise, electrons; [0, 1e4]
  double black_level_dn = 2.0;    ///< pedestal added before quantisation; [0, 64]
  NoiseMode noise = NoiseMode::kOn;
};

/// The stereo head: a rectified pinhole pair with shared intrinsics; the right camera sits
/// `baseline_mm` along the left camera's +x. Default: the thesis's Videre STH-MDCS.
struct CameraRig {
  int width = 320;                 ///< pixels; [16, 4096]
  int height = 240;                ///< pixels; [16, 4096]
  double focal_length_mm = 6.0;    ///< (0, 100]
  double sensor_width_mm = 7.68;   ///< imager width covered by `width` pixels (1/2" format)
  double baseline_mm = 90.0;       ///< (0, 2000]
  int supersample = 2;             ///< n×n rays per pixel, box-filtered; [2, 8]
  double mount_yaw_deg = 0.0;      ///< 0 forward, 90 left, 270 right
  double mount_offset_x_mm = 216.0;///< 8.5" ahead of the robot's centre
  double mount_offset_y_mm = 0.0;
  double mount_height_mm = 470.0;  ///< 18.5" above the floor; (0, 10000]
  double tilt_deg = 0.0;           ///< up positive; [-45, 45]
  Sensor sensor;

  /// Pixel pitch in mm (square pixels).
  [[nodiscard]] double pixel_pitch_mm() const { return sensor_width_mm / width; }
  /// The rectified rig in pixels (principal point at the image centre).
  [[nodiscard]] StereoRig rig() const;
  /// The mount in the library's units.
  [[nodiscard]] Mount mount() const;
};

/// One sonar transducer on the robot (robot frame: x forward, y left).
struct Transducer {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double yaw_deg = 0.0;
};

/// Whether echoes from surfaces hit at a grazing angle are lost (specular reflection).
enum class SpecularMode { kOn, kOff };

/// The Pioneer sonar ring: first echo within each transducer's cone.
struct SonarRing {
  bool enabled = true;
  std::vector<Transducer> transducers = pioneer_p2at8();  ///< default: the P2-AT8's 16
  double height_mm = 250.0;       ///< above the floor; (0, 5000]
  double cone_deg = 30.0;         ///< full opening angle; (0, 120]
  double min_range_mm = 150.0;    ///< [0, max_range_mm)
  double max_range_mm = 5000.0;   ///< (0, 20000]
  double range_noise_mm = 10.0;   ///< σ of Gaussian range noise; [0, 1000]
  SpecularMode specular = SpecularMode::kOn;
  double specular_limit_deg = 40.0;  ///< incidence beyond which a ray returns no echo; (0, 90]
  int rays = 31;                  ///< rays across the cone; [1, 1001]

  /// The P2-AT8 ring: front at ±10°, ±30°, ±50°, ±90°, the same at the rear.
  static std::vector<Transducer> pioneer_p2at8();
};

/// Odometry drift: each frame's true motion is measured with zero-mean Gaussian errors whose
/// variances grow with the distance driven and the angle turned. All zero = perfect odometry.
struct OdometryNoise {
  double trans_var_mm2_per_m = 0.0;      ///< translation variance per metre driven; [0, 1e6]
  double heading_var_deg2_per_m = 0.0;   ///< heading variance per metre driven; [0, 1e4]
  double heading_var_deg2_per_deg = 0.0; ///< heading variance per degree turned; [0, 100]
};

/// How the ground-truth maps are made.
struct GroundTruthSpec {
  double resolution_mm = 100.0;       ///< map cell side; [10, 1000]
  double visible_range_mm = 5000.0;   ///< gt/visible keeps what the camera saw this close; > 0
};

/// A whole scene file.
struct Scene {
  std::string name;
  std::string description;
  std::vector<Material> materials;
  std::vector<Wall> walls;
  std::vector<Box> boxes;
  Floor floor;
  Ceiling ceiling;
  Lighting lighting;
  Path path;
  CameraRig camera;
  SonarRing sonar;
  OdometryNoise odometry;
  GroundTruthSpec ground_truth;

  /// Index of the material called `name`, or -1.
  [[nodiscard]] int material_index(const std::string& name) const;
};

/// Checks every field and cross-reference; the message names the field path and the rule,
/// e.g. `walls[3].points[1]: repeats the previous point`.
Status validate(const Scene& scene);

/// Parses a scene from JSON text; errors are `<source>: <field path>: <reason>`.
Expected<Scene> parse_scene(const std::string& json_text, const std::string& source);

/// Reads and validates a scene file.
Expected<Scene> load_scene(const std::filesystem::path& path);

/// The scene as JSON text (every field explicit, so the copy in a data set is self-contained).
std::string scene_to_json(const Scene& scene);

/// The length of a polyline, mm.
double polyline_length(const std::vector<Point2>& points);

}  // namespace stereomap::sim
