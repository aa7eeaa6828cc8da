#include "stereomap/sim/sonar.h"

#include <algorithm>
#include <cmath>

#include "stereomap/sim/rng.h"

namespace stereomap::sim {

std::vector<double> sonar_readings(const World& world, const SonarRing& ring,
                                   const Pose2D& robot_pose, std::uint64_t seed,
                                   std::int64_t frame) {
  std::vector<double> out(ring.transducers.size(), kSonarNoEcho);
  const double half = deg_to_rad(ring.cone_deg) / 2;
  const double spread = std::tan(half);  // vertical half-width of the beam per mm of range
  const double limit = deg_to_rad(ring.specular_limit_deg);
  for (std::size_t ti = 0; ti < ring.transducers.size(); ++ti) {
    const Transducer& td = ring.transducers[ti];
    const Pose2D pose = robot_pose.compose({td.x_mm, td.y_mm, deg_to_rad(td.yaw_deg)});
    double best = INFINITY;
    for (int k = 0; k < ring.rays; ++k) {
      const double a = ring.rays == 1 ? 0.0 : -half + 2 * half * k / (ring.rays - 1);
      const double th = pose.theta_rad + a;
      const Ray2 ray{{pose.x_mm, pose.y_mm}, {std::cos(th), std::sin(th)}};  // t in mm
      double first = INFINITY;
      double incidence = 0;
      for (const Prism& p : world.prisms) {
        const FootprintCrossing c = world.cross(p, ray);
        if (!c.hit || c.t_in < 0 || c.t_in >= first) continue;
        const double lo = ring.height_mm - c.t_in * spread, hi = ring.height_mm + c.t_in * spread;
        if (p.z_top < lo || p.z_bottom > hi) continue;  // the beam passes over or under it
        const Surface& s = world.surfaces[static_cast<std::size_t>(p.first_surface + c.edge)];
        first = c.t_in;
        incidence = std::acos(std::clamp(std::abs(s.normal.x * ray.d.x + s.normal.y * ray.d.y),
                                         0.0, 1.0));
      }
      if (!std::isfinite(first)) continue;
      if (ring.specular == SpecularMode::kOn && incidence > limit) continue;
      best = std::min(best, first);
    }
    if (!std::isfinite(best)) continue;
    const double noise =
        ring.range_noise_mm *
        normal_from(counter_hash(seed, static_cast<std::uint64_t>(RngStream::kSonar),
                                 static_cast<std::uint64_t>(frame), ti));
    const double r = best + noise;
    if (r >= ring.min_range_mm && r <= ring.max_range_mm) out[ti] = r;
  }
  return out;
}

}  // namespace stereomap::sim
