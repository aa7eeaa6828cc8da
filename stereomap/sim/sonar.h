#pragma once
// The Pioneer sonar ring: each transducer reports the range of the first echo within its cone.
// The cone is a fan of rays in the horizontal plane; a ray echoes from the first face it meets
// whose height range overlaps the beam's vertical spread at that distance, unless the face is hit
// beyond the specular limit (the sound glances off and never returns). Ranges outside
// [min_range, max_range] read as no echo.

#include <cstdint>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/sim/scene.h"
#include "stereomap/sim/world.h"

namespace stereomap::sim {

/// Value of a reading with no echo (in memory and in sonar.csv).
inline constexpr double kSonarNoEcho = -1.0;

/// Readings of every transducer of `ring` (mm, or kSonarNoEcho) from `robot_pose`; range noise
/// is drawn from (seed, frame).
std::vector<double> sonar_readings(const World& world, const SonarRing& ring,
                                   const Pose2D& robot_pose, std::uint64_t seed,
                                   std::int64_t frame);

}  // namespace stereomap::sim
