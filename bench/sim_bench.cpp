// Simulator speed: one 320×240 stereo pair with its ground truth (left disparity, depth and
// hits), per render path, on the built-in scenes. Figures: docs/performance.md#simulator.

#include <benchmark/benchmark.h>

#include <memory>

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

void BM_RenderPair(benchmark::State& state) {
  static Fixture f = make("corridor", 0, 0, 320, 240, RenderPath::kColumns);
  run(state, f);
}
BENCHMARK(BM_RenderPair)->Unit(benchmark::kMillisecond);

void BM_RenderPair_PerSample(benchmark::State& state) {
  static Fixture f = make("corridor", 0, 0, 320, 240, RenderPath::kPerSample);
  run(state, f);
}
BENCHMARK(BM_RenderPair_PerSample)->Unit(benchmark::kMillisecond);

void BM_RenderPair_CorridorRight(benchmark::State& state) {
  static Fixture f = make("corridor", 270, 0, 320, 240, RenderPath::kColumns);
  run(state, f);
}
BENCHMARK(BM_RenderPair_CorridorRight)->Unit(benchmark::kMillisecond);

void BM_RenderPair_ClassroomTilted(benchmark::State& state) {
  static Fixture f = make("classroom", 270, 20, 320, 240, RenderPath::kPerSample);
  run(state, f);
}
BENCHMARK(BM_RenderPair_ClassroomTilted)->Unit(benchmark::kMillisecond);

void BM_RenderPair_ClassroomLevel(benchmark::State& state) {
  static Fixture f = make("classroom", 270, 0, 320, 240, RenderPath::kColumns);
  run(state, f);
}
BENCHMARK(BM_RenderPair_ClassroomLevel)->Unit(benchmark::kMillisecond);

// The dim lobby (couches, chairs, tile floor), camera forward.
void BM_RenderPair_Lobby(benchmark::State& state) {
  static Fixture f = make("lobby", 0, 0, 320, 240, RenderPath::kColumns);
  run(state, f);
}
BENCHMARK(BM_RenderPair_Lobby)->Unit(benchmark::kMillisecond);

void BM_RenderPair_640(benchmark::State& state) {
  static Fixture f = make("corridor", 0, 0, 640, 480, RenderPath::kColumns);
  run(state, f);
}
BENCHMARK(BM_RenderPair_640)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
