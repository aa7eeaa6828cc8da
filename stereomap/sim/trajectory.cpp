#include "stereomap/sim/trajectory.h"

#include <algorithm>
#include <cmath>

#include "stereomap/sim/rng.h"

namespace stereomap::sim {

namespace {

// The motion as a list of phases: a turn in place or a straight drive.
struct Phase {
  Pose2D start;
  double duration_s = 0;
  double turn_rad = 0;   // for a turn
  double drive_mm = 0;   // for a drive
};

std::vector<Phase> phases(const Path& path) {
  std::vector<Phase> out;
  const auto& wp = path.waypoints_mm;
  const double w = deg_to_rad(path.turn_rate_deg_s);
  auto heading_to = [&](std::size_t k) {
    return std::atan2(wp[k + 1].y - wp[k].y, wp[k + 1].x - wp[k].x);
  };
  double heading = path.start_heading_given ? deg_to_rad(path.start_heading_deg) : heading_to(0);
  for (std::size_t k = 0; k + 1 < wp.size(); ++k) {
    const double want = heading_to(k);
    const double turn = wrap_angle(want - heading);
    if (std::abs(turn) > 1e-12) {
      out.push_back({{wp[k].x, wp[k].y, wrap_angle(heading)}, std::abs(turn) / w, turn, 0.0});
    }
    heading = want;
    const double len = std::hypot(wp[k + 1].x - wp[k].x, wp[k + 1].y - wp[k].y);
    out.push_back({{wp[k].x, wp[k].y, wrap_angle(heading)}, len / path.speed_mm_s, 0.0, len});
  }
  return out;
}

Pose2D pose_at(const std::vector<Phase>& ph, double t) {
  for (const Phase& p : ph) {
    if (t <= p.duration_s || &p == &ph.back()) {
      const double f = p.duration_s > 0 ? std::clamp(t / p.duration_s, 0.0, 1.0) : 1.0;
      if (p.drive_mm > 0) {
        const double d = f * p.drive_mm;
        return {p.start.x_mm + d * std::cos(p.start.theta_rad),
                p.start.y_mm + d * std::sin(p.start.theta_rad), p.start.theta_rad};
      }
      return {p.start.x_mm, p.start.y_mm, wrap_angle(p.start.theta_rad + f * p.turn_rad)};
    }
    t -= p.duration_s;
  }
  return {};
}

}  // namespace

double path_duration_s(const Path& path) {
  double total = 0;
  for (const Phase& p : phases(path)) total += p.duration_s;
  return total;
}

std::vector<TrajectorySample> sample_trajectory(const Path& path, const OdometryNoise& noise,
                                                std::uint64_t seed) {
  const std::vector<Phase> ph = phases(path);
  double total = 0;
  for (const Phase& p : ph) total += p.duration_s;
  const int frames = static_cast<int>(std::floor(total * path.frame_rate_hz + 1e-9)) + 1;
  std::vector<TrajectorySample> out;
  out.reserve(static_cast<std::size_t>(frames));
  Pose2D odom;
  for (int i = 0; i < frames; ++i) {
    TrajectorySample s;
    s.frame = i;
    s.time_s = i / path.frame_rate_hz;
    s.truth = pose_at(ph, s.time_s);
    if (i == 0) {
      odom = s.truth;
    } else {
      // The true motion since the last frame in the robot's frame, measured with noise:
      // distance and heading change each get a zero-mean Gaussian error.
      const Pose2D delta = out.back().truth.inverse().compose(s.truth);
      const double dist = std::hypot(delta.x_mm, delta.y_mm);
      const double dist_m = dist / 1000.0;
      const double turn_deg = std::abs(rad_to_deg(delta.theta_rad));
      const double sd_trans = std::sqrt(noise.trans_var_mm2_per_m * dist_m);
      const double sd_head = deg_to_rad(std::sqrt(noise.heading_var_deg2_per_m * dist_m +
                                                  noise.heading_var_deg2_per_deg * turn_deg));
      const auto stream = static_cast<std::uint64_t>(RngStream::kOdometry);
      const double n1 = normal_from(counter_hash(seed, stream, static_cast<std::uint64_t>(i), 1));
      const double n2 = normal_from(counter_hash(seed, stream, static_cast<std::uint64_t>(i), 2));
      const double measured = dist + sd_trans * n1;
      const double dir = dist > 0 ? std::atan2(delta.y_mm, delta.x_mm) : 0.0;
      const Pose2D step{measured * std::cos(dir), measured * std::sin(dir),
                        delta.theta_rad + sd_head * n2};
      odom = odom.compose(step);
    }
    s.odometry = odom;
    out.push_back(s);
  }
  return out;
}

}  // namespace stereomap::sim
