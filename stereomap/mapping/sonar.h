#pragma once
// The thesis's baseline (ch. IV compares every vision map with a sonar map from the same run): a
// certainty grid built Moravec–Elfes style from the Pioneer's 16-sonar ring. Each reading is a
// cone; cells well inside the range are probably empty, cells on the arc at the range are
// probably occupied, both weighted by how close to the cone's axis and to the reading they lie,
// and combined with earlier evidence by Bayes' rule in log-odds.

#include <span>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/image.h"
#include "stereomap/mapping/grid.h"
#include "stereomap/mapping/occupancy.h"

namespace stereomap::mapping {

/// One transducer: its position on the robot (x forward, y left, mm) and facing direction.
struct SonarSensor {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double yaw_rad = 0.0;
};

/// The Pioneer P2-AT8's ring as ARIA's p2at8 parameters give it: sonars 0–7 across the front
/// from left (90°) through ±50°, ±30°, ±10° to right (−90°), sonars 8–15 across the rear from right
/// (−90°) through −130°, −150°, ±170°, 150°, 130° back to left (90°).
std::vector<SonarSensor> p2at8_sonar_ring();

/// What a reading at or beyond max_range_mm (or 0: no echo) means.
enum class NoEchoMode {
  kIgnore,  ///< nothing: specular walls often return no echo, so no evidence either way
  kFree,    ///< the cone is empty up to max_range_mm
};

struct SonarOptions {
  double cone_deg = 30.0;              ///< full opening angle of a cone; degrees, (0, 120]
  double min_range_mm = 150.0;         ///< shorter readings are invalid; mm, [0, max_range_mm)
  double max_range_mm = 5000.0;        ///< readings at or beyond: no echo; mm, (0, 20000]
  double range_tolerance_mm = 100.0;   ///< half-thickness ε of the occupied arc; mm, (0, 1000]
  double occupied_probability = 0.7;   ///< P(occupied) on the axis at the range; (0.5, 1)
  double empty_probability = 0.3;      ///< P(occupied) on the axis near the sensor; (0, 0.5)
  double min_probability = 0.12;       ///< clamp; (0, empty_probability]
  double max_probability = 0.97;       ///< clamp; [occupied_probability, 1)
  NoEchoMode no_echo = NoEchoMode::kIgnore;
};

/// Messages name the field: `sonar.cone_deg = 0: must be in (0, 120]`.
[[nodiscard]] Status validate(const SonarOptions& options);

/// What one frame of readings did.
struct SonarUpdateStats {
  int readings = 0;   ///< echoes used
  int no_echo = 0;    ///< readings of 0 or >= max_range_mm
  int invalid = 0;    ///< readings below min_range_mm, negative or not finite
  int cells = 0;      ///< cell updates
};

/// A sonar certainty grid over world cells (same convention and growth as OccupancyGrid).
class SonarGrid : public LogOddsGrid {
 public:
  [[nodiscard]] static Expected<SonarGrid> create(const GridGeometry& geometry,
                                                  const SonarOptions& options = {},
                                                  std::vector<SonarSensor> ring = p2at8_sonar_ring());

  /// Applies one frame: `ranges_mm[i]` is sensor i's reading (size must equal the ring's) with
  /// the robot at `robot`.
  Expected<SonarUpdateStats> update(const Pose2D& robot, std::span<const double> ranges_mm);

  /// P(occupied) the model gives a cell at distance `delta_mm` and angle `angle_rad` off the
  /// axis of a reading of `range_mm`; 0.5 outside the cone or beyond the arc. Exposed for tests.
  [[nodiscard]] double model_probability(double range_mm, double delta_mm,
                                         double angle_rad) const;

  /// Log-odds add, then clamp; fails when the resolutions differ.
  Status merge(const SonarGrid& other);
  /// The cone model and clamps.
  [[nodiscard]] const SonarOptions& options() const { return options_; }
  /// The sensors, in the order of update()'s ranges.
  [[nodiscard]] const std::vector<SonarSensor>& ring() const { return ring_; }

 private:
  SonarGrid() = default;
  void apply_cone(const Pose2D& sensor, double range_mm, bool echo, SonarUpdateStats& stats);

  SonarOptions options_;
  std::vector<SonarSensor> ring_;
  double half_cone_rad_ = 0;
};

}  // namespace stereomap::mapping
