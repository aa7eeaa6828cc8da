// `stereomap demo`: the README's main job until the whole pipeline exists. Runs the
// Birchfield–Tomasi matcher on the Aloe pair shipped with opencv-doc (one-third size, D = 70),
// writes the disparity images to ./stereomap-demo/ and prints its accuracy against aloeGT.png.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>

#include "apps/stereomap/command.h"
#include "stereomap/core/cv_interop.h"
#include "stereomap/io/images.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/stereo/metrics.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;

// Middlebury's Aloe at one-third size is 427x370 with disparities up to 70.3 px.
constexpr double kScale = 1.0 / 3.0;
constexpr int kMaxDisparity = 70;

Status run_demo() {
  const fs::path data = STEREOMAP_OPENCV_DATA;
  const fs::path out_dir = "stereomap-demo";
  cv::Mat images[2];
  const char* names[2] = {"aloeL.jpg", "aloeR.jpg"};
  for (int i = 0; i < 2; ++i) {
    auto img = io::read_gray(data / names[i]);
    if (!img) return img.status().with_context("demo data (install opencv-doc: scripts/setup.sh)");
    cv::resize(*img, images[i], cv::Size(), kScale, kScale, cv::INTER_AREA);
  }
  auto options = stereo::apply_matcher_preset("birchfield");
  if (!options) return options.status();
  options->max_disparity = kMaxDisparity;
  auto matcher = stereo::create_matcher(*options);
  if (!matcher) return matcher.status();
  Disparity disparity(images[0].cols, images[0].rows);
  const auto start = std::chrono::steady_clock::now();
  STEREOMAP_RETURN_IF_ERROR((*matcher)->compute(
      as_view<std::uint8_t>(images[0]), as_view<std::uint8_t>(images[1]), disparity.view()));
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return Status::error(out_dir.string() + ": cannot create folder: " + ec.message());
  const fs::path disparity_png = out_dir / "disparity.png";
  const fs::path view_png = out_dir / "disparity_view.png";
  STEREOMAP_RETURN_IF_ERROR(io::write_disparity_png(disparity_png, disparity.view()));
  STEREOMAP_RETURN_IF_ERROR(
      io::write_image(view_png, io::disparity_view(disparity.view(), kMaxDisparity)));

  auto truth = io::read_disparity(data / "aloeGT.png", 1.0 / kScale);
  if (!truth) return truth.status();
  cv::Mat gt;
  cv::resize(*truth, gt, images[0].size(), 0, 0, cv::INTER_NEAREST);
  auto m = stereo::evaluate_disparity(disparity.view(), as_view<float>(gt));
  if (!m) return m.status();

  std::printf(
      "stereomap demo: Birchfield-Tomasi (birchfield preset, D = %d) on Aloe at %dx%d "
      "in %.1f ms\n",
      kMaxDisparity, disparity.width(), disparity.height(), ms);
  std::printf(
      "  against aloeGT.png / 3: bad-2 %.2f %% (missing = bad), %.2f %% of estimated "
      "pixels; density %.2f %%; mean abs error %.2f px\n",
      m->bad[1].percent_with_missing, m->bad[1].percent_of_estimated, m->density_percent,
      m->mean_abs_error_px);
  std::printf("  wrote %s (16-bit, disparity x 256) and %s (view)\n", disparity_png.c_str(),
              view_png.c_str());
  std::printf("  check it: stereomap eval-disparity %s --gt %s --gt-scale 3\n",
              disparity_png.c_str(), (data / "aloeGT.png").c_str());
  return Status::ok();
}

const CommandSpec kSpec{"demo",
                        "Run the matcher on the Aloe pair from opencv-doc into ./stereomap-demo/",
                        [](CLI::App&) -> Runner { return [] { return run_demo(); }; }};

STEREOMAP_REGISTER_COMMAND(kSpec);

}  // namespace
}  // namespace stereomap::cli
