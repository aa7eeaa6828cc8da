// Simulator speed: one 320×240 stereo pair with its ground truth (left disparity, depth and
// hits), per render path, on the built-in scenes. Figures: docs/performance.md#simulator.

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>

#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/renderer.h"
#include "stereomap/sim/trajectory.h"

namespace {

using namespace stereomap;
using namespace stereomap::sim;

// Scene, world and renderer made once; frames taken along the scene's own path.
struct Fixture {
  Scene scene;
  std::shared_ptr<const World> world;
  std::unique_ptr<Renderer> renderer;
  std::vector<TrajectorySample> path;
};

Fixture make(const std::string& name, double yaw_deg, double tilt_deg, int width, int height,
             RenderPath render_path) {
  Fixture f;
  f.scene = *builtin_scene(name);
  f.scene.camera.mount_yaw_deg = yaw_deg;
  f.scene.camera.tilt_deg = tilt_deg;
  f.scene.camera.width = width;
  f.scene.camera.height = height;
  f.world = *World::build(f.scene);
  f.renderer = std::make_unique<Renderer>(
      std::move(*Renderer::create(f.world, f.scene.camera, {render_path, RightTruth::kOff})));
  f.path = sample_trajectory(f.scene.path, f.scene.odometry, 1);
  return f;
}

void run(benchmark::State& state, Fixture& f) {
  StereoRender out;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& s = f.path[(i * 7) % f.path.size()];
    f.renderer->render(s.truth, 1, static_cast<std::int64_t>(i), out);
    benchmark::DoNotOptimize(out.left.data());
    ++i;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

// One benchmark a row, registered by main() in this order; its fixture is made on its first run.
struct Case {
  const char* name;
  const char* scene;
  double yaw_deg;
  double tilt_deg;
  int width;
  int height;
  RenderPath render_path;
};
constexpr Case kCases[] = {
    {"BM_RenderPair", "corridor", 0, 0, 320, 240, RenderPath::kColumns},
    {"BM_RenderPair_PerSample", "corridor", 0, 0, 320, 240, RenderPath::kPerSample},
    {"BM_RenderPair_CorridorRight", "corridor", 270, 0, 320, 240, RenderPath::kColumns},
    {"BM_RenderPair_ClassroomTilted", "classroom", 270, 20, 320, 240, RenderPath::kPerSample},
    {"BM_RenderPair_ClassroomLevel", "classroom", 270, 0, 320, 240, RenderPath::kColumns},
    // The dim lobby (couches, chairs, tile floor), camera forward.
    {"BM_RenderPair_Lobby", "lobby", 0, 0, 320, 240, RenderPath::kColumns},
    {"BM_RenderPair_640", "corridor", 0, 0, 640, 480, RenderPath::kColumns},
};

void BM_RenderPair(benchmark::State& state, const Case& c) {
  static std::map<std::string, Fixture> fixtures;
  auto it = fixtures.find(c.name);
  if (it == fixtures.end()) {
    Fixture f = make(c.scene, c.yaw_deg, c.tilt_deg, c.width, c.height, c.render_path);
    it = fixtures.emplace(c.name, std::move(f)).first;
  }
  run(state, it->second);
}

}  // namespace

int main(int argc, char** argv) {
  for (const Case& c : kCases) {
    benchmark::RegisterBenchmark(c.name, BM_RenderPair, c)->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
