#include "stereomap/mapping/sonar.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace stereomap::mapping {

namespace {

Status field_error(const char* field, double v, const char* rule) {
  std::ostringstream s;
  s << "sonar." << field << " = " << v << ": must be in " << rule;
  return Status::error(s.str());
}

}  // namespace

std::vector<SonarSensor> p2at8_sonar_ring() {
  // x, y in mm on the robot, heading in degrees (ARIA's p2at8 robot parameters).
  static constexpr double kRing[16][3] = {
      {147, 136, 90},     {193, 119, 50},     {227, 79, 30},      {245, 27, 10},
      {245, -27, -10},    {227, -79, -30},    {193, -119, -50},   {147, -136, -90},
      {-144, -136, -90},  {-189, -119, -130}, {-223, -79, -150},  {-241, -27, -170},
      {-241, 27, 170},    {-223, 79, 150},    {-189, 119, 130},   {-144, 136, 90}};
  std::vector<SonarSensor> ring;
  for (const auto& s : kRing) ring.push_back({s[0], s[1], deg_to_rad(s[2])});
  return ring;
}

Status validate(const SonarOptions& o) {
  if (!(o.cone_deg > 0 && o.cone_deg <= 120)) return field_error("cone_deg", o.cone_deg, "(0, 120]");
  if (!(o.max_range_mm > 0 && o.max_range_mm <= 20000)) {
    return field_error("max_range_mm", o.max_range_mm, "(0, 20000]");
  }
  if (!(o.min_range_mm >= 0 && o.min_range_mm < o.max_range_mm)) {
    return field_error("min_range_mm", o.min_range_mm, "[0, max_range_mm)");
  }
  if (!(o.range_tolerance_mm > 0 && o.range_tolerance_mm <= 1000)) {
    return field_error("range_tolerance_mm", o.range_tolerance_mm, "(0, 1000]");
  }
  STEREOMAP_RETURN_IF_ERROR(validate_probabilities(
      "sonar", "occupied_probability", o.occupied_probability, "empty_probability",
      o.empty_probability, o.min_probability, o.max_probability));
  if (o.no_echo != NoEchoMode::kIgnore && o.no_echo != NoEchoMode::kFree) {
    return Status::error("sonar.no_echo: must be ignore or free");
  }
  return Status::ok();
}

Expected<SonarGrid> SonarGrid::create(const GridGeometry& geometry, const SonarOptions& options,
                                      std::vector<SonarSensor> ring) {
  STEREOMAP_RETURN_IF_ERROR(validate(geometry));
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  if (ring.empty() || ring.size() > 64) {
    return Status::error("sonar ring: has " + std::to_string(ring.size()) +
                         " sensors: must have 1 to 64");
  }
  for (const SonarSensor& s : ring) {
    if (!std::isfinite(s.x_mm) || !std::isfinite(s.y_mm) || !std::isfinite(s.yaw_rad)) {
      return Status::error("sonar ring: sensor poses must be finite");
    }
  }
  SonarGrid g;
  g.geometry_ = geometry;
  g.options_ = options;
  g.ring_ = std::move(ring);
  g.half_cone_rad_ = deg_to_rad(options.cone_deg) / 2;
  g.min_ = static_cast<float>(logit(options.min_probability));
  g.max_ = static_cast<float>(logit(options.max_probability));
  return g;
}

double SonarGrid::model_probability(double range_mm, double delta_mm, double angle_rad) const {
  const SonarOptions& o = options_;
  const double a = std::abs(angle_rad) / half_cone_rad_;
  if (a > 1) return 0.5;
  const double eps = o.range_tolerance_mm;
  if (delta_mm > range_mm + eps) return 0.5;
  // Angular weight: full on the axis, none at the cone's edge (Elfes's 1 − (2θ/ω)²).
  const double w_angle = 1 - a * a;
  if (delta_mm >= range_mm - eps) {
    const double t = (delta_mm - range_mm) / eps;
    return 0.5 + (o.occupied_probability - 0.5) * w_angle * (1 - t * t);
  }
  // Empty region: most certain next to the sensor, fading to nothing at the arc's near edge.
  const double span = range_mm - eps - o.min_range_mm;
  double w_range = 1;
  if (span > 0 && delta_mm > o.min_range_mm) {
    const double t = (delta_mm - o.min_range_mm) / span;
    w_range = 1 - t * t;
  }
  return 0.5 - (0.5 - o.empty_probability) * w_angle * w_range;
}

void SonarGrid::apply_cone(const Pose2D& sensor, double range_mm, bool echo,
                           SonarUpdateStats& stats) {
  const double reach = echo ? range_mm + options_.range_tolerance_mm : range_mm;
  // Bounding box of the sector: the apex, the two edge rays and the axis-aligned extremes the
  // arc passes through.
  CellBox box;
  auto add = [&](double ang) {
    box.extend(geometry_.cell_of({sensor.x_mm + reach * std::cos(ang),
                                  sensor.y_mm + reach * std::sin(ang)}));
  };
  box.extend(geometry_.cell_of({sensor.x_mm, sensor.y_mm}));
  add(sensor.theta_rad - half_cone_rad_);
  add(sensor.theta_rad + half_cone_rad_);
  add(sensor.theta_rad);
  for (int q = 0; q < 4; ++q) {
    const double ang = q * kPi / 2;
    if (std::abs(wrap_angle(ang - sensor.theta_rad)) <= half_cone_rad_) add(ang);
  }
  for (int y = box.min_y; y <= box.max_y; ++y) {
    for (int x = box.min_x; x <= box.max_x; ++x) {
      const Point2 c = geometry_.centre_of({x, y});
      const double dx = c.x - sensor.x_mm, dy = c.y - sensor.y_mm;
      const double delta = std::hypot(dx, dy);
      if (delta > reach) continue;
      const double angle = wrap_angle(std::atan2(dy, dx) - sensor.theta_rad);
      // With no echo in kFree mode the whole cone up to max range is the empty region: the
      // model with the arc pushed just beyond the reach.
      const double p = echo ? model_probability(range_mm, delta, angle)
                            : model_probability(reach + options_.range_tolerance_mm + 1,
                                                delta, angle);
      if (p == 0.5) continue;
      float& l = cells_.at({x, y});
      if (std::isnan(l)) l = 0.0f;
      l = std::clamp(l + static_cast<float>(logit(p)), min_, max_);
      ++stats.cells;
    }
  }
}

Expected<SonarUpdateStats> SonarGrid::update(const Pose2D& robot,
                                             std::span<const double> ranges_mm) {
  if (ranges_mm.size() != ring_.size()) {
    return Status::error("sonar frame: has " + std::to_string(ranges_mm.size()) +
                         " readings: the ring has " + std::to_string(ring_.size()) + " sensors");
  }
  if (!std::isfinite(robot.x_mm) || !std::isfinite(robot.y_mm) ||
      !std::isfinite(robot.theta_rad) || std::abs(robot.x_mm) > 1e9 ||
      std::abs(robot.y_mm) > 1e9) {
    return Status::error("sonar frame: robot pose must be finite and within 1e9 mm of the origin");
  }
  SonarUpdateStats stats;
  for (std::size_t i = 0; i < ring_.size(); ++i) {
    const double r = ranges_mm[i];
    const SonarSensor& s = ring_[i];
    const Pose2D sensor = robot.compose({s.x_mm, s.y_mm, s.yaw_rad});
    if (std::isnan(r) || r < 0 || (r > 0 && r < options_.min_range_mm)) {
      ++stats.invalid;
    } else if (r == 0 || r >= options_.max_range_mm) {
      ++stats.no_echo;
      if (options_.no_echo == NoEchoMode::kFree) {
        apply_cone(sensor, options_.max_range_mm, false, stats);
      }
    } else {
      ++stats.readings;
      apply_cone(sensor, r, true, stats);
    }
  }
  return stats;
}

Status SonarGrid::merge(const SonarGrid& other) {
  if (std::abs(geometry_.resolution_mm - other.geometry_.resolution_mm) >
      1e-9 * geometry_.resolution_mm) {
    return Status::error("cannot merge sonar grids of different resolutions");
  }
  add_evidence(other);
  return Status::ok();
}

}  // namespace stereomap::mapping
