#pragma once
// The robot's motion along a scene's waypoints, sampled at the frame rate, with the odometry a
// real robot would report: true per-frame motion plus Gaussian errors whose variances grow with
// distance driven and angle turned (zero by default).

#include <cstdint>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/sim/scene.h"

namespace stereomap::sim {

/// One frame's poses.
struct TrajectorySample {
  int frame = 0;
  double time_s = 0.0;
  Pose2D truth;     ///< where the robot really is
  Pose2D odometry;  ///< where its odometry says it is (starts equal to the truth)
};

/// Samples the path at `path.frame_rate_hz`: drive straight between waypoints at speed, turn in
/// place at each one (the shorter way), first turning from the start heading if one is given.
/// The last frame is the last whole frame period that fits in the motion.
std::vector<TrajectorySample> sample_trajectory(const Path& path, const OdometryNoise& noise,
                                                std::uint64_t seed);

/// Duration of the whole path, seconds.
double path_duration_s(const Path& path);

}  // namespace stereomap::sim
