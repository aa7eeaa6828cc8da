// BM_Pipeline: whole frames through everything (matcher, vision stages, projection,
// rasterisation, grids) on simulated corridor frames, with our Birchfield–Tomasi matcher and,
// as peers in the same run, OpenCV's StereoBM and StereoSGBM in its place. The thesis's whole
// pipeline ran at 10 Hz (100 ms per 320×240 frame) on a 1.6 GHz Pentium M.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <unistd.h>

#include <opencv2/core.hpp>

#include "stereomap/pipeline/inputs.h"
#include "stereomap/pipeline/pipeline.h"
#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/simulate.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;

struct Frames {
  std::vector<io::StereoFrame> frames;
  StereoRig rig;
  Mount mount;
};

// Every frame of an input (as `stereomap run` opens it) in memory; exits when it cannot be read.
Frames read_frames(const std::string& path) {
  auto config = pipeline::preset("default");
  pipeline::InputSpec spec;
  spec.paths = {path};
  auto input = pipeline::open_input(spec, *config);
  if (!input) {
    std::fprintf(stderr, "pipeline_bench: %s\n", input.status().message().c_str());
    std::exit(2);
  }
  Frames f;
  f.rig = input->rig;
  f.mount = input->mount;
  for (;;) {
    auto next = input->source->next();
    if (!next || !next->has_value()) break;
    f.frames.push_back(std::move(**next));
  }
  return f;
}

// Times whole frames of `f` through a pipeline made from `config`: items = frames, so
// items_per_second is fps.
void time_frames(benchmark::State& state, const pipeline::PipelineConfig& config, const Frames& f) {
  auto p = pipeline::Pipeline::create(config, f.rig, f.mount);
  if (!p) {
    state.SkipWithError(p.status().message().c_str());
    return;
  }
  pipeline::FrameResult result;
  // One untimed frame first, as BM_Disparity does: a camera stream sizes the matcher's scratch
  // memory (and faults it in, ~60 MB at 1226×370) once, not on every frame the loop times.
  if (const Status st = p->process(f.frames.front(), result); !st) {
    state.SkipWithError(st.message().c_str());
    return;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const Status st = p->process(f.frames[i++ % f.frames.size()], result);
    benchmark::DoNotOptimize(result.cells.segment_cells.data());
    if (!st) state.SkipWithError(st.message().c_str());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["D"] = p->config().matcher.max_disparity;
}

// Simulates 30 corridor frames at the given size once (the fixture), and keeps them in memory.
const Frames& corridor_frames(int width, int height) {
  static std::map<int, Frames> cache;
  auto it = cache.find(width);
  if (it != cache.end()) return it->second;
  auto scene = sim::builtin_scene("corridor");
  scene->camera.width = width;
  scene->camera.height = height;
  const fs::path dir = fs::temp_directory_path() /
                       ("stereomap_pipeline_bench_" + std::to_string(width) + "_" +
                        std::to_string(::getpid()));
  sim::SimulateOptions so;
  so.max_frames = 30;
  so.overwrite = io::OverwriteMode::kOverwrite;
  if (!sim::simulate_dataset(*scene, so, dir)) std::abort();
  Frames f = read_frames(dir.string());
  fs::remove_all(dir);
  return cache.emplace(width, std::move(f)).first->second;
}

void BM_Pipeline(benchmark::State& state, stereo::MatcherKind kind) {
  cv::setNumThreads(1);
  const int width = static_cast<int>(state.range(0));
  const int height = width * 3 / 4;
  const int d = static_cast<int>(state.range(1));
  const Frames& f = corridor_frames(width, height);
  auto config = *pipeline::preset("default");
  config.matcher.kind = kind;
  // OpenCV's matchers need D a multiple of 16 (they then search 0..D-1).
  const bool ours = kind == stereo::MatcherKind::kBirchfieldTomasi ||
                    kind == stereo::MatcherKind::kSemiGlobal;
  config.matcher.max_disparity = ours ? d : (d + 15) / 16 * 16;
  config.window.derive_max_disparity = false;  // the D given here, not the rig's
  config.matcher.sgm.threads = 1;
  time_frames(state, config, f);
}

// Real frames: the five KITTI pairs of tests/data/kitti-excerpt (1226×370), the `default`
// preset with what its window derives for that rig (D = 127, 19.5 m), sgm on 1 or 2 threads and
// OpenCV's SGBM.
void BM_PipelineKitti(benchmark::State& state, stereo::MatcherKind kind) {
  cv::setNumThreads(1);
  static const Frames f = read_frames(STEREOMAP_TEST_KITTI);
  auto config = *pipeline::preset("default");
  config.matcher.kind = kind;
  config.matcher.sgm.threads = static_cast<int>(state.range(0));
  time_frames(state, config, f);
}
BENCHMARK_CAPTURE(BM_PipelineKitti, sgm, stereo::MatcherKind::kSemiGlobal)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
// The same with more working memory than the default 60 MiB (matcher.sgm.memory_mib, the second
// argument): 80 MiB holds the image in two bands instead of three, 150 MiB in one, so that fewer
// overlap rows are stepped twice (docs/performance.md).
void BM_PipelineKittiMemory(benchmark::State& state) {
  cv::setNumThreads(1);
  static const Frames f = read_frames(STEREOMAP_TEST_KITTI);
  auto config = *pipeline::preset("default");
  config.matcher.kind = stereo::MatcherKind::kSemiGlobal;
  config.matcher.sgm.threads = static_cast<int>(state.range(0));
  config.matcher.sgm.memory_mib = static_cast<int>(state.range(1));
  time_frames(state, config, f);
}
BENCHMARK(BM_PipelineKittiMemory)
    ->Args({2, 80})->Args({2, 150})->Unit(benchmark::kMillisecond)->UseRealTime();
// The peer in the same run: OpenCV's StereoSGBM (5 paths, one thread) in sgm's place.
BENCHMARK_CAPTURE(BM_PipelineKitti, opencv_sgbm, stereo::MatcherKind::kOpenCvSGBM)
    ->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_CAPTURE(BM_Pipeline, sgm, stereo::MatcherKind::kSemiGlobal)
    ->Args({320, 20})->Args({320, 48})->Args({640, 64})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline, bt, stereo::MatcherKind::kBirchfieldTomasi)
    ->Args({320, 20})->Args({640, 64})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline, opencv_bm, stereo::MatcherKind::kOpenCvBM)
    ->Args({320, 20})->Args({640, 64})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline, opencv_sgbm, stereo::MatcherKind::kOpenCvSGBM)
    ->Args({320, 20})->Args({640, 64})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace stereomap

BENCHMARK_MAIN();
