// Vision stages on real disparity images (our Birchfield–Tomasi matcher on the Aloe pair): each
// stage alone (BM_Stage) beside its plain reference (and OpenCV's connected components for
// labelling), and all stages together (BM_VisionStages), at 320×240 / D = 20 (the thesis) and
// 1280×1024 / D = 80. Figures: docs/performance.md.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/cv_interop.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/vision/reference_stages.h"
#include "stereomap/vision/vision_stages.h"

namespace stereomap::vision {
namespace {

// The fixture's disparity: the project's own Birchfield–Tomasi matcher (stereo::create_matcher
// with MatcherKind::kBirchfieldTomasi and the `birchfield` preset; the pipeline's default preset
// uses the thesis's parameters since its retune) on the Aloe pair resized to width×height, searching Aloe's whole range: D_match =
// ceil(d_max) with d_max = 211 · width / 1282 (aloeGT.png: 211 px at 1282). Its disparities
// (pixels) are then quantised to levels 1..D with D = 20 · width / 320 (the thesis's 20 at
// 320×240): level = ceil(d · D / d_max), so the nearest leaves get level D as the nearest object
// did in the thesis's images.
// The Aloe pair (opencv-doc) in gray, resized to width×height; exits when it is missing.
std::pair<cv::Mat, cv::Mat> aloe_pair(int width, int height) {
  const std::string dir = STEREOMAP_OPENCV_DATA;
  cv::Mat left = cv::imread(dir + "/aloeL.jpg", cv::IMREAD_GRAYSCALE);
  cv::Mat right = cv::imread(dir + "/aloeR.jpg", cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty()) {
    std::fprintf(stderr, "vision_bench: cannot read %s/aloeL.jpg, aloeR.jpg (opencv-doc)\n",
                 dir.c_str());
    std::exit(2);
  }
  cv::resize(left, left, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  cv::resize(right, right, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return {left, right};
}

Disparity aloe_disparity_levels(int width, int height) {
  const auto [left, right] = aloe_pair(width, height);
  const double d_max = 211.0 * width / 1282.0;
  const int levels = 20 * width / 320;
  stereo::MatcherOptions options = *stereo::apply_matcher_preset("birchfield");
  options.max_disparity = static_cast<int>(std::ceil(d_max));
  auto matcher = stereo::create_matcher(options);
  if (!matcher) {
    std::fprintf(stderr, "vision_bench: %s\n", matcher.status().message().c_str());
    std::exit(2);
  }
  Disparity matched(width, height, 0);
  const Status st = (*matcher)->compute(as_view<std::uint8_t>(left),
                                        as_view<std::uint8_t>(right), matched.view());
  if (!st) {
    std::fprintf(stderr, "vision_bench: matching Aloe at %dx%d: %s\n", width, height,
                 st.message().c_str());
    std::exit(2);
  }
  Disparity out(width, height, 0);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* d = matched.view().row(y);
    for (int x = 0; x < width; ++x) {
      if (d[x] == 0) continue;
      out(x, y) = static_cast<std::uint8_t>(
          std::clamp(static_cast<int>(std::ceil(d[x] * levels / d_max)), 1, levels));
    }
  }
  return out;
}

struct Fixture {
  Disparity input;          // matcher output
  Disparity after_spikes;   // input of meld/mask
  Disparity after_meld;     // input of labelling
  Labelling labelling;      // input of plane fitting
  VisionOptions options;    // the preset, scaled to the image's levels
  FloorGeometry camera;     // the thesis's camera, scaled to the image
  int max_level = 20;
};

// A thesis preset (set for D = 20 at 320×240) scaled with the number of levels and rows, so
// that the 1280×1024 image sees the same scene the same way.
VisionOptions scaled_preset(const std::string& name, int width) {
  const int k = width / 320;
  VisionOptions o = *vision_preset(name);
  o.spikes.max_run *= k;
  o.meld.mask_level = (o.meld.mask_level - 1) * k + 1;
  o.meld.proximity_px *= k;
  o.meld.variance_levels *= k;
  o.labels.min_level = o.meld.mask_level;
  return o;
}

const Fixture& fixture(int width, int height, const std::string& preset) {
  static std::map<std::string, Disparity> inputs;
  static std::map<std::string, Fixture> cache;
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  auto it = cache.find(size + preset);
  if (it != cache.end()) return it->second;
  auto in = inputs.find(size);
  if (in == inputs.end()) in = inputs.emplace(size, aloe_disparity_levels(width, height)).first;
  Fixture f;
  f.input = in->second;
  f.options = scaled_preset(preset, width);
  f.max_level = 20 * width / 320;
  f.camera.rig.intrinsics = {.fx = 1.25 * width, .fy = 1.25 * width, .cx = (width - 1) / 2.0,
                             .cy = (height - 1) / 2.0, .width = width, .height = height};
  f.camera.rig.baseline_mm = 90;
  f.camera.mount.height_mm = 470;
  f.after_spikes = f.input;
  smooth_spikes(f.options.spikes, f.after_spikes.view());
  f.after_meld = f.after_spikes;
  meld_and_mask(f.options.meld, f.after_meld.view());
  label_objects(f.options.labels, f.after_meld.view(), f.labelling);
  return cache.emplace(size + preset, std::move(f)).first->second;
}

void copy_pixels(const Disparity& from, Disparity& to) {
  std::copy_n(from.data(), static_cast<std::size_t>(from.width()) * from.height(), to.data());
}

void set_items(benchmark::State& state, const Disparity& img) {
  state.SetItemsProcessed(state.iterations() * img.width() * img.height());
}

enum class Stage { kCopy, kFloor, kSpikes, kMeld, kLabels, kPlanes, kPlanesHull };
enum class Impl { kFast, kReference, kOpenCv };

// One stage on its real input. Stages that work in place first copy their input back into the
// working image; that copy is timed too and is reported alone as Stage::kCopy.
// Stage benchmarks use the open-area preset (m = 9): of the thesis's three it keeps the most
// pixels for labelling, so it is the slowest.
void BM_Stage(benchmark::State& state, Stage stage, Impl impl, int width, int height) {
  const Fixture& f = fixture(width, height, "open-area");
  Disparity work = f.input;
  Labelling labelling;
  std::vector<Plane> planes;
  auto floor = FloorModel::create(FloorOptions{}, f.camera);
  if (!floor) {
    state.SkipWithError(floor.status().message().c_str());
    return;
  }
  cv::Mat mask, cc_labels, cc_stats, cc_centroids;
  // A stage that works in place: its input copied into `work`, then the stage on it; or its
  // reference, which returns a new image.
  auto in_place = [&](const Disparity& input, auto&& fast, auto&& plain) {
    if (impl == Impl::kFast) {
      copy_pixels(input, work);
      benchmark::DoNotOptimize(fast(work.view()));
    } else {
      work = plain(input.view());
    }
  };
  const MeldMaskOptions& m = f.options.meld;
  for (auto _ : state) {
    switch (stage) {
      case Stage::kCopy:
        copy_pixels(f.input, work);
        break;
      case Stage::kFloor:
        in_place(
            f.input, [&](auto out) { return remove_floor(*floor, out); },
            [&](auto in) { return reference::remove_floor(in, FloorOptions{}, f.camera); });
        break;
      case Stage::kSpikes:
        in_place(
            f.input, [&](auto out) { return smooth_spikes(f.options.spikes, out); },
            [&](auto in) { return reference::smooth_spikes(in, f.options.spikes.max_run); });
        break;
      case Stage::kMeld:
        in_place(
            f.after_spikes, [&](auto out) { return meld_and_mask(m, out); },
            [&](auto in) {
              return reference::meld_and_mask(in, m.mask_level, m.proximity_px,
                                              m.variance_levels);
            });
        break;
      case Stage::kLabels:
        if (impl == Impl::kFast) {
          benchmark::DoNotOptimize(
              label_objects(f.options.labels, f.after_meld.view(), labelling));
        } else if (impl == Impl::kReference) {
          labelling = reference::label_objects(f.after_meld.view(), f.options.labels.min_level);
        } else {
          // The OpenCV way: one connected-components pass per level examined. It has no seed
          // rule (thin objects are kept), so it does a little less work than our stage.
          const cv::Mat levels = as_mat(f.after_meld.view());
          for (int level = f.max_level; level >= f.options.labels.min_level; --level) {
            cv::compare(levels, level, mask, cv::CMP_EQ);
            benchmark::DoNotOptimize(
                cv::connectedComponentsWithStats(mask, cc_labels, cc_stats, cc_centroids, 4,
                                                 CV_32S));
          }
        }
        break;
      case Stage::kPlanes:
        benchmark::DoNotOptimize(fit_planes({}, f.labelling, planes));
        break;
      case Stage::kPlanesHull:
        benchmark::DoNotOptimize(
            fit_planes({.shape = PlaneShape::kRectangleAndHull}, f.labelling, planes));
        break;
    }
    benchmark::ClobberMemory();
  }
  set_items(state, f.input);
  state.counters["objects"] = static_cast<double>(f.labelling.objects.size());
}

// Stages 2–5 with a thesis preset, as the thesis ran them, or 1–5 with floor removal on.
void BM_VisionStages(benchmark::State& state, const char* preset, bool with_floor, int width,
                     int height) {
  const Fixture& f = fixture(width, height, preset);
  VisionOptions o = f.options;
  std::optional<FloorGeometry> camera;
  if (with_floor) {
    o.floor.mode = FloorMode::kFloor;
    camera = f.camera;
  }
  auto stages = VisionStages::create(o, camera);
  if (!stages) {
    state.SkipWithError(stages.status().message().c_str());
    return;
  }
  VisionResult result;
  for (auto _ : state) {
    const Status st = stages->run(f.input.view(), result);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(result.planes.data());
  }
  set_items(state, f.input);
  state.counters["planes"] = static_cast<double>(result.planes.size());
  state.counters["labelled_%"] = 100.0 * result.stats.labels.pixels_labelled / (width * height);
  state.counters["changed_%"] =
      100.0 * (result.stats.spikes.pixels_erased + result.stats.meld.pixels_changed()) /
      (width * height);
}

// The default preset's stages on sub-pixel input: our semi-global matcher's disparity × 16 on
// Aloe at 320×240 (D = 64, Aloe's range at that size), floor removal on, a 5 m range mask, planes
// of 120 pixels or more; the stages run on 100 mm depth bins (run_subpixel) or, in the same run,
// on the same disparity rounded to whole levels (run), as before sub-pixel bins.
struct SubpixelFixture {
  Image<std::uint16_t> sixteenths;
  Disparity levels;
  FloorGeometry camera;
};

const SubpixelFixture& subpixel_fixture() {
  static const SubpixelFixture f = [] {
    SubpixelFixture s;
    const int width = 320, height = 240;
    const auto [left, right] = aloe_pair(width, height);
    stereo::MatcherOptions options;
    options.kind = stereo::MatcherKind::kSemiGlobal;
    options.max_disparity = 64;
    options.sgm.threads = 1;
    auto matcher = stereo::create_matcher(options);
    s.sixteenths = Image<std::uint16_t>(width, height);
    if (!matcher || !(*matcher)->compute_subpixel(as_view<std::uint8_t>(left),
                                                  as_view<std::uint8_t>(right),
                                                  s.sixteenths.view())) {
      std::fprintf(stderr, "vision_bench: sgm on Aloe failed\n");
      std::exit(2);
    }
    s.levels = Disparity(width, height);
    stereo::sixteenths_to_levels(s.sixteenths.view(), 64, s.levels.view());
    s.camera.rig.intrinsics = {.fx = 400, .fy = 400, .cx = 159.5, .cy = 119.5, .width = width,
                               .height = height};
    s.camera.rig.baseline_mm = 90;
    s.camera.mount.height_mm = 470;
    return s;
  }();
  return f;
}

void BM_VisionStagesDefault(benchmark::State& state, bool subpixel) {
  const SubpixelFixture& f = subpixel_fixture();
  VisionOptions o;
  o.bins = {.mode = BinMode::kDepth, .step_px = 0.25, .depth_step_mm = 100};
  o.range = {.min_range_mm = 0, .max_range_mm = 5000};
  o.planes.min_pixels = 120;
  const VisionInput input{.max_disparity = 64,
                          .camera = {f.camera.rig.intrinsics.fx * f.camera.rig.baseline_mm, 0.0}};
  auto stages = VisionStages::create(o, f.camera, input);
  if (!stages) {
    state.SkipWithError(stages.status().message().c_str());
    return;
  }
  VisionResult result;
  for (auto _ : state) {
    const Status st = subpixel ? stages->run_subpixel(f.sixteenths.view(), result)
                               : stages->run(f.levels.view(), result);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(result.planes.data());
  }
  set_items(state, f.levels);
  state.counters["planes"] = static_cast<double>(result.planes.size());
}
BENCHMARK_CAPTURE(BM_VisionStagesDefault, levels/320x240, false);
BENCHMARK_CAPTURE(BM_VisionStagesDefault, depth_bins/320x240, true);

// Each stage with the implementations it is timed in, then the three runs of all stages; each
// at both sizes, registered by main() as BM_Stage/<name><impl>/<size> and
// BM_VisionStages/<name>/<size>.
struct StageCase {
  const char* name;
  Stage stage;
  std::vector<Impl> impls;
};
const std::vector<StageCase> kStageCases = {
    {"copy_frame", Stage::kCopy, {Impl::kFast}},
    {"floor", Stage::kFloor, {Impl::kFast, Impl::kReference}},
    {"hss", Stage::kSpikes, {Impl::kFast, Impl::kReference}},
    {"meld", Stage::kMeld, {Impl::kFast, Impl::kReference}},
    {"labels", Stage::kLabels, {Impl::kFast, Impl::kReference, Impl::kOpenCv}},
    {"planes", Stage::kPlanes, {Impl::kFast}},
    {"planes_hull", Stage::kPlanesHull, {Impl::kFast}},
};
struct AllStagesCase {
  const char* name;
  const char* preset;
  bool with_floor;
};
constexpr AllStagesCase kAllStagesCases[] = {
    {"corridor", "corridor", false},
    {"open_area", "open-area", false},
    {"open_area_floor", "open-area", true},
};
constexpr std::pair<int, int> kSizes[] = {{320, 240}, {1280, 1024}};

const char* suffix(Impl impl) {
  return impl == Impl::kReference ? "_reference" : impl == Impl::kOpenCv ? "_opencv_cc" : "";
}

std::string size_name(std::pair<int, int> size) {
  return std::to_string(size.first) + "x" + std::to_string(size.second);
}

void register_benchmarks() {
  for (const StageCase& c : kStageCases) {
    for (Impl impl : c.impls) {
      for (const auto& size : kSizes) {
        const std::string name =
            std::string("BM_Stage/") + c.name + suffix(impl) + "/" + size_name(size);
        benchmark::RegisterBenchmark(name.c_str(), BM_Stage, c.stage, impl, size.first,
                                     size.second);
      }
    }
  }
  for (const AllStagesCase& c : kAllStagesCases) {
    for (const auto& size : kSizes) {
      const std::string name = std::string("BM_VisionStages/") + c.name + "/" + size_name(size);
      benchmark::RegisterBenchmark(name.c_str(), BM_VisionStages, c.preset, c.with_floor,
                                   size.first, size.second);
    }
  }
}

}  // namespace
}  // namespace stereomap::vision

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core, for the OpenCV peers as for the stages
  stereomap::vision::register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
