#pragma once
// Scenes that several of the simulator's tests start from.

#include "stereomap/core/status.h"
#include "stereomap/sim/builtin_scenes.h"

namespace stereomap::sim::testing {

/// The built-in corridor with the camera looking along it (mount yaw 0) rather than at its
/// left wall, at the corridor's own image size.
inline Expected<Scene> corridor_looking_ahead() {
  auto scene = builtin_scene("corridor");
  if (scene) scene->camera.mount_yaw_deg = 0;
  return scene;
}

}  // namespace stereomap::sim::testing
