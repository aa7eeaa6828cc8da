#pragma once
// The thesis's stereo head, which its presets and the tests and benchmarks at its size use.

#include "stereomap/core/geometry.h"

namespace stereomap {

/// The thesis's head as the simulator renders it: 320×240, a 6 mm lens on a 7.68 mm wide sensor
/// (fx = 320·6/7.68 = 250 px), principal point at the image centre, 90 mm baseline.
inline constexpr StereoRig kThesisRig{{250.0, 250.0, 159.5, 119.5, 320, 240}, 90.0};

}  // namespace stereomap
