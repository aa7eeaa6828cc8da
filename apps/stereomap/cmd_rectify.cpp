// `stereomap rectify`: one raw pair and calib.yaml in, the rectified pair out (see README).

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include <opencv2/imgproc.hpp>

#include "apps/stereomap/command.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/images.h"
#include "stereomap/stereo/rectify.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;

struct RectifyArgs {
  std::string left, right, calib, output_dir;
  bool check = false;
  int check_spacing_px = 32;
};

// Horizontal lines across a BGR copy: after a good rectification each line crosses the same
// scene features in both images.
cv::Mat with_lines(const cv::Mat& image, int spacing_px) {
  cv::Mat bgr;
  cv::Mat eight = image;
  if (image.depth() == CV_16U) image.convertTo(eight, CV_8U, 1.0 / 256.0);
  if (eight.channels() == 1) {
    cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR);
  } else if (eight.channels() == 4) {
    cv::cvtColor(eight, bgr, cv::COLOR_BGRA2BGR);
  } else {
    bgr = eight.clone();
  }
  for (int y = spacing_px / 2; y < bgr.rows; y += spacing_px) {
    cv::line(bgr, {0, y}, {bgr.cols - 1, y}, cv::Scalar(0, 255, 0), 1);
  }
  return bgr;
}

Status run(const RectifyArgs& a) {
  auto calib = io::read_calibration(a.calib);
  if (!calib) return calib.status();
  auto rectifier = stereo::Rectifier::create(*calib);
  if (!rectifier) return rectifier.status().with_context(a.calib);
  auto left = io::read_unchanged(a.left);
  if (!left) return left.status();
  auto right = io::read_unchanged(a.right);
  if (!right) return right.status();
  const std::string against = " (calibration " + a.calib + ")";
  STEREOMAP_RETURN_IF_ERROR(
      rectifier->check_input(*left, stereo::Side::kLeft).with_context(a.left + against));
  STEREOMAP_RETURN_IF_ERROR(
      rectifier->check_input(*right, stereo::Side::kRight).with_context(a.right + against));
  stereo::RectifiedPair out;
  STEREOMAP_RETURN_IF_ERROR(rectifier->rectify(*left, *right, out));
  std::error_code ec;
  fs::create_directories(a.output_dir, ec);
  if (ec) return Status::error("-o " + a.output_dir + ": cannot create: " + ec.message());
  const fs::path dir = a.output_dir;
  cv::Mat l = out.left, r = out.right;
  if (a.check) {
    l = with_lines(out.left, a.check_spacing_px);
    r = with_lines(out.right, a.check_spacing_px);
    cv::Mat side_by_side;
    cv::hconcat(l, r, side_by_side);
    STEREOMAP_RETURN_IF_ERROR(io::write_image(dir / "check.png", side_by_side));
  }
  STEREOMAP_RETURN_IF_ERROR(io::write_image(dir / "left.png", l));
  STEREOMAP_RETURN_IF_ERROR(io::write_image(dir / "right.png", r));
  const StereoRig& rig = rectifier->rig();
  std::printf("%s %s and %s to %s (rectified rig: f %.2f px, cx %.2f px, cy %.2f px, "
              "baseline %.2f mm)\n",
              rectifier->passes_through() ? "copied (calibration says rectified: true)"
                                          : "rectified",
              a.left.c_str(), a.right.c_str(), dir.string().c_str(), rig.intrinsics.fx,
              rig.intrinsics.cx, rig.intrinsics.cy, rig.baseline_mm);
  return Status::ok();
}

CommandSpec spec{
    "rectify", "Rectify one raw stereo pair with calib.yaml; writes DIR/left.png, DIR/right.png",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<RectifyArgs>();
      sub.add_option("left", a->left, "raw left image")->type_name("FILE")->required();
      sub.add_option("right", a->right, "raw right image")->type_name("FILE")->required();
      sub.add_option("--calib", a->calib,
                     "calibration: calib.yaml, ROS camera_info left.yaml (right.yaml beside it) "
                     "or OpenCV stereo YAML/XML")->type_name("FILE")
          ->required();
      sub.add_option("-o,--output", a->output_dir, "folder for left.png and right.png (made if "
                                                   "missing)")->type_name("DIR")
          ->required();
      sub.add_flag("--check", a->check,
                   "draw horizontal lines over the output and write check.png (side by side)");
      sub.add_option("--check-spacing", a->check_spacing_px,
                     "distance between the --check lines, px, [4, 1000]")
          ->capture_default_str()
          ->check(CLI::Range(4, 1000));
      return [a] { return run(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(spec);

}  // namespace
}  // namespace stereomap::cli
