// BM_Disparity: our semi-global and Birchfield–Tomasi matchers against OpenCV's StereoBM and
// StereoSGBM in the same run, single-threaded unless the name says `threads2`, on the Aloe pair
// (opencv-doc) resized to the benchmark size. Items processed = disparity evaluations:
// W·H·(D+1) for sgm and bt, W·H·numDisparities for OpenCV. The sgm cases run its full default
// chain (8 paths, checks, median, speckles, fill); sgbm_hh is OpenCV's 8-path mode (MODE_HH),
// the one that matches our path count, and sgbm its default 5-path single pass. Each matcher
// matches one untimed frame first (the steady state of a stream, not the first allocation).
//   build/bin/stereo_bench --benchmark_min_time=0.2 --benchmark_repetitions=3

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "stereomap/core/cv_interop.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/stereo/semi_global.h"

namespace {

using stereomap::stereo::MatcherKind;

struct Pair {
  cv::Mat left;
  cv::Mat right;
};

// The Aloe pair resized to width×height, made once per size.
const Pair& aloe(int width, int height) {
  static std::map<std::pair<int, int>, Pair> cache;
  auto it = cache.find({width, height});
  if (it != cache.end()) return it->second;
  const std::string dir = STEREOMAP_OPENCV_DATA;
  cv::Mat l = cv::imread(dir + "/aloeL.jpg", cv::IMREAD_GRAYSCALE);
  cv::Mat r = cv::imread(dir + "/aloeR.jpg", cv::IMREAD_GRAYSCALE);
  Pair p;
  if (!l.empty() && !r.empty()) {
    cv::resize(l, p.left, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    cv::resize(r, p.right, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  }
  return cache.emplace(std::make_pair(width, height), std::move(p)).first->second;
}

void BM_Disparity(benchmark::State& state, MatcherKind kind, int width, int height,
                  int max_disparity, int threads, bool eight_paths) {
  const Pair& pair = aloe(width, height);
  if (pair.left.empty()) {
    state.SkipWithError("Aloe pair not found (apt-get install opencv-doc)");
    return;
  }
  stereomap::stereo::MatcherOptions options;
  options.kind = kind;
  options.max_disparity = max_disparity;
  options.sgm.threads = threads;
  if (eight_paths) options.sgbm.mode = stereomap::stereo::SgbmMode::kEightPaths;
  auto matcher = stereomap::stereo::create_matcher(options);
  if (!matcher) {
    state.SkipWithError(matcher.status().message().c_str());
    return;
  }
  stereomap::Disparity out(width, height);
  const auto left = stereomap::as_view<std::uint8_t>(pair.left);
  const auto right = stereomap::as_view<std::uint8_t>(pair.right);
  // One untimed frame first, as a camera stream has: every matcher sizes its scratch memory on
  // its first image and reuses it after.
  if (stereomap::Status st = (*matcher)->compute(left, right, out.view()); !st) {
    state.SkipWithError(st.message().c_str());
    return;
  }
  for (auto _ : state) {
    stereomap::Status st = (*matcher)->compute(left, right, out.view());
    if (!st) {
      state.SkipWithError(st.message().c_str());
      break;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const long levels = kind == MatcherKind::kBirchfieldTomasi || kind == MatcherKind::kSemiGlobal
                          ? max_disparity + 1
                          : stereomap::stereo::opencv_num_disparities(max_disparity);
  state.SetItemsProcessed(state.iterations() * static_cast<long>(width) * height * levels);
  state.counters["levels"] = static_cast<double>(levels);
}

// The semi-global matcher with its hand-written kernels capped at a level (portable, avx2,
// avx512), so that one machine also shows the figures of processors without AVX-512 or AVX2.
// The matcher's default chain, one thread.
void BM_SemiGlobalKernels(benchmark::State& state, stereomap::stereo::SgmKernels kernels,
                          int width, int height, int max_disparity) {
  const Pair& pair = aloe(width, height);
  if (pair.left.empty()) {
    state.SkipWithError("Aloe pair not found (apt-get install opencv-doc)");
    return;
  }
  if (kernels > stereomap::stereo::sgm_supported_kernels()) {
    state.SkipWithError("this processor does not run these kernels");
    return;
  }
  stereomap::stereo::SemiGlobalOptions options;
  options.threads = 1;
  stereomap::stereo::SemiGlobal sgm(max_disparity, options);
  sgm.use_kernels(kernels);
  stereomap::Image<std::uint16_t> out(width, height);
  const auto left = stereomap::as_view<std::uint8_t>(pair.left);
  const auto right = stereomap::as_view<std::uint8_t>(pair.right);
  sgm.compute(left, right, out.view());  // untimed: the scratch memory is sized here
  for (auto _ : state) {
    sgm.compute(left, right, out.view());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(width) * height *
                          (max_disparity + 1));
}

// Speckle removal on sgm's own output at 640×480, D = 127 (everything before the speckle step:
// median on, speckles and fill off), with its default window (100 px, 2 px): ours
// (stereo::remove_speckles) beside OpenCV's cv::filterSpeckles with the 16-bit conversions it
// needs, which it replaced in the matcher. The same pixels are cleared (tested).
void BM_Speckles(benchmark::State& state, bool opencv) {
  const Pair& pair = aloe(640, 480);
  if (pair.left.empty()) {
    state.SkipWithError("Aloe pair not found (apt-get install opencv-doc)");
    return;
  }
  stereomap::stereo::SemiGlobalOptions options;
  options.threads = 1;
  options.speckle_window_size = 0;
  options.fill = stereomap::stereo::FillMode::kNone;
  stereomap::stereo::SemiGlobal sgm(127, options);
  stereomap::Image<std::uint16_t> raw(640, 480);
  sgm.compute(stereomap::as_view<std::uint8_t>(pair.left),
              stereomap::as_view<std::uint8_t>(pair.right), raw.view());
  const int max_size = stereomap::stereo::SemiGlobalOptions{}.speckle_window_size;
  const int max_diff = stereomap::stereo::SemiGlobalOptions{}.speckle_range_px * 16;
  stereomap::Image<std::uint16_t> work(640, 480);
  stereomap::stereo::SpeckleScratch scratch;
  cv::Mat signed16, buffer;
  long cleared = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::copy(raw.data(), raw.data() + 640 * 480, work.data());
    state.ResumeTiming();
    if (opencv) {
      cv::Mat d = stereomap::as_mat(work);
      d.convertTo(signed16, CV_16S);
      cv::filterSpeckles(signed16, 0, max_size, max_diff, buffer);
      signed16.convertTo(d, CV_16U);
    } else {
      cleared = stereomap::stereo::remove_speckles(work.view(), max_size, max_diff, scratch);
    }
    benchmark::DoNotOptimize(work.data());
  }
  if (!opencv) state.counters["cleared"] = static_cast<double>(cleared);
}
BENCHMARK_CAPTURE(BM_Speckles, ours, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Speckles, opencv, true)->Unit(benchmark::kMillisecond);

void register_all() {
  struct Case {
    const char* name;
    MatcherKind kind;
    int width;
    int height;
    int max_disparity;
    int threads = 1;
    bool eight_paths = false;
  };
  // The thesis's size with its D = 20 (OpenCV needs a multiple of 16: 32), and VGA with D = 64.
  const Case cases[] = {
      {"bt/320x240/D20", MatcherKind::kBirchfieldTomasi, 320, 240, 20},
      {"opencv_bm/320x240/D32", MatcherKind::kOpenCvBM, 320, 240, 32},
      {"opencv_sgbm/320x240/D32", MatcherKind::kOpenCvSGBM, 320, 240, 32},
      {"bt/640x480/D64", MatcherKind::kBirchfieldTomasi, 640, 480, 64},
      {"opencv_bm/640x480/D64", MatcherKind::kOpenCvBM, 640, 480, 64},
      {"opencv_sgbm/640x480/D64", MatcherKind::kOpenCvSGBM, 640, 480, 64},
      // Aloe at one-third size, the setting of docs/accuracy.md.
      {"bt/427x370/D70", MatcherKind::kBirchfieldTomasi, 427, 370, 70},
      {"opencv_bm/427x370/D70", MatcherKind::kOpenCvBM, 427, 370, 70},
      {"opencv_sgbm/427x370/D70", MatcherKind::kOpenCvSGBM, 427, 370, 70},
      // The semi-global matcher's targets (docs/performance.md): VGA with D = 128, one and two
      // threads, beside OpenCV SGBM's 5- and 8-path modes; the thesis's size; 1280×1024.
      {"sgm/320x240/D48", MatcherKind::kSemiGlobal, 320, 240, 48},
      {"opencv_sgbm/320x240/D48", MatcherKind::kOpenCvSGBM, 320, 240, 48},
      {"sgm/427x370/D70", MatcherKind::kSemiGlobal, 427, 370, 70},
      {"sgm/640x480/D64", MatcherKind::kSemiGlobal, 640, 480, 64},
      {"sgm/640x480/D128", MatcherKind::kSemiGlobal, 640, 480, 128},
      {"sgm/640x480/D128/threads2", MatcherKind::kSemiGlobal, 640, 480, 128, 2},
      // The same 128 candidate disparities as OpenCV's numDisparities = 128 (0..127): our D is
      // the largest disparity searched, so D = 128 is 129 candidates, a 16-level vector more.
      {"sgm/640x480/D127", MatcherKind::kSemiGlobal, 640, 480, 127},
      {"sgm/640x480/D127/threads2", MatcherKind::kSemiGlobal, 640, 480, 127, 2},
      {"opencv_sgbm/640x480/D128", MatcherKind::kOpenCvSGBM, 640, 480, 128},
      {"opencv_sgbm_hh/640x480/D128", MatcherKind::kOpenCvSGBM, 640, 480, 128, 1, true},
      {"sgm/1280x1024/D128/threads2", MatcherKind::kSemiGlobal, 1280, 1024, 128, 2},
  };
  for (const auto& c : cases) {
    benchmark::RegisterBenchmark((std::string("BM_Disparity/") + c.name).c_str(), BM_Disparity,
                                 c.kind, c.width, c.height, c.max_disparity, c.threads,
                                 c.eight_paths)
        ->Unit(benchmark::kMillisecond);
  }
  using stereomap::stereo::SgmKernels;
  for (SgmKernels k : {SgmKernels::kPortable, SgmKernels::kAvx2, SgmKernels::kAvx512}) {
    benchmark::RegisterBenchmark(
        (std::string("BM_SemiGlobalKernels/") + std::string(to_string(k)) + "/640x480/D128")
            .c_str(),
        BM_SemiGlobalKernels, k, 640, 480, 128)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // single-threaded comparison: one core, as on a small robot computer
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
