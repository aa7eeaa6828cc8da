// Rectification per frame: stereo::Rectifier (fixed-point maps made once) against float maps
// made once and against maps recomputed every frame (what calling cv::undistort-style code per
// frame costs). One stereo pair per iteration; sizes as in STYLE.md. Figures:
// docs/calibration.md#speed.

#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/stereo/rectify.h"

namespace {

using stereomap::stereo::Calibration;

// A webcam-like raw rig at the given size (barrel distortion, small rotation, 80 mm baseline).
Calibration make_calibration(int width, int height) {
  Calibration c;
  c.image_width = width;
  c.image_height = height;
  const double f = 0.8 * width;
  c.K1 = (cv::Mat_<double>(3, 3) << f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1);
  c.K2 = c.K1.clone();
  c.D1 = (cv::Mat_<double>(1, 5) << -0.25, 0.08, 0.001, -0.0005, 0.0);
  c.D2 = c.D1.clone();
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -80.0, 0.6, -1.2);
  const cv::Size size(width, height);
  cv::stereoRectify(c.K1, c.D1, c.K2, c.D2, size, c.R, c.T, c.R1, c.R2, c.P1, c.P2, c.Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0, size);
  (void)stereomap::stereo::derive_rectified_geometry(c);
  return c;
}

struct Inputs {
  Calibration calib;
  cv::Mat left, right;
  Inputs(int width, int height) : calib(make_calibration(width, height)) {
    left.create(height, width, CV_8UC1);
    right.create(height, width, CV_8UC1);
    cv::randu(left, 0, 256);
    cv::randu(right, 0, 256);
  }
};

void BM_Rectifier(benchmark::State& state) {
  const Inputs in(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto rectifier = stereomap::stereo::Rectifier::create(in.calib);
  if (!rectifier) {
    state.SkipWithError(rectifier.status().message().c_str());
    return;
  }
  stereomap::stereo::RectifiedPair out;
  for (auto _ : state) {
    (void)rectifier->rectify(in.left, in.right, out);
    benchmark::DoNotOptimize(out.left.data);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_FloatMapsOnce(benchmark::State& state) {
  const Inputs in(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const cv::Size size(in.calib.image_width, in.calib.image_height);
  cv::Mat lx, ly, rx, ry, out_l, out_r;
  cv::initUndistortRectifyMap(in.calib.K1, in.calib.D1, in.calib.R1, in.calib.P1, size, CV_32FC1,
                              lx, ly);
  cv::initUndistortRectifyMap(in.calib.K2, in.calib.D2, in.calib.R2, in.calib.P2, size, CV_32FC1,
                              rx, ry);
  for (auto _ : state) {
    cv::remap(in.left, out_l, lx, ly, cv::INTER_LINEAR);
    cv::remap(in.right, out_r, rx, ry, cv::INTER_LINEAR);
    benchmark::DoNotOptimize(out_l.data);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_MapsEveryFrame(benchmark::State& state) {
  const Inputs in(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const cv::Size size(in.calib.image_width, in.calib.image_height);
  cv::Mat m1, m2, out_l, out_r;
  for (auto _ : state) {
    cv::initUndistortRectifyMap(in.calib.K1, in.calib.D1, in.calib.R1, in.calib.P1, size,
                                CV_16SC2, m1, m2);
    cv::remap(in.left, out_l, m1, m2, cv::INTER_LINEAR);
    cv::initUndistortRectifyMap(in.calib.K2, in.calib.D2, in.calib.R2, in.calib.P2, size,
                                CV_16SC2, m1, m2);
    cv::remap(in.right, out_r, m1, m2, cv::INTER_LINEAR);
    benchmark::DoNotOptimize(out_l.data);
  }
  state.SetItemsProcessed(state.iterations());
}

void sizes(benchmark::internal::Benchmark* b) { b->Args({320, 240})->Args({640, 480}); }

BENCHMARK(BM_Rectifier)->Apply(sizes);
BENCHMARK(BM_FloatMapsOnce)->Apply(sizes);
BENCHMARK(BM_MapsEveryFrame)->Apply(sizes);

}  // namespace

BENCHMARK_MAIN();
