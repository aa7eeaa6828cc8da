#pragma once
// The thesis's three experiments (ch. IV) as built-in scenes: `corridor`, `lobby`, `classroom`.
// Their layout and the reasons for each choice are in docs/scene-format.md#built-in-scenes.

#include <string>
#include <vector>

#include "stereomap/core/status.h"
#include "stereomap/sim/scene.h"

namespace stereomap::sim {

struct BuiltinSceneInfo {
  std::string name;
  std::string summary;
};

/// The built-in scenes, in a fixed order.
std::vector<BuiltinSceneInfo> builtin_scenes();

/// The scene called `name`; an error listing the names when there is none.
Expected<Scene> builtin_scene(const std::string& name);

}  // namespace stereomap::sim
