// `stereomap calibrate`: chessboard image pairs in, calib.yaml (and optionally a ROS camera_info
// pair) out (README, docs/calibration.md).

#include <glob.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/stereomap/command.h"
#include "stereomap/core/progress.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/camera_info.h"
#include "stereomap/io/images.h"
#include "stereomap/stereo/calibration.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::vector<std::string> left, right;
  std::string board;
  double square_mm = 0.0;
  std::string output;
  std::string camera_info_dir;  ///< empty: no camera_info pair
  std::string distortion = "brown4";
  double alpha = 0.0;
  int corner_window_px = 5;
};

// Expands each pattern (the program does it, so quoting the pattern works the same in every
// shell); a pattern without wildcards names one file. The result is sorted by name, so that
// left and right pair up by their numbering.
Expected<std::vector<fs::path>> expand(const std::vector<std::string>& patterns,
                                       const char* option) {
  std::vector<fs::path> files;
  for (const std::string& pattern : patterns) {
    glob_t g{};
    const int rc = ::glob(pattern.c_str(), GLOB_MARK, nullptr, &g);
    if (rc == GLOB_NOMATCH) {
      ::globfree(&g);
      return Status::error(std::string(option) + " '" + pattern + "': no file matches");
    }
    if (rc != 0) {
      ::globfree(&g);
      return Status::error(std::string(option) + " '" + pattern + "': cannot read the folder");
    }
    for (std::size_t i = 0; i < g.gl_pathc; ++i) {
      std::string p = g.gl_pathv[i];
      if (!p.empty() && p.back() == '/') continue;  // GLOB_MARK marks folders
      files.emplace_back(std::move(p));
    }
    ::globfree(&g);
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  if (files.empty()) return Status::error(std::string(option) + ": matches only folders");
  return files;
}

void print_report(const stereo::StereoCalibrationResult& r, const fs::path& output,
                  const std::string& camera_info_dir) {
  const stereo::CalibrationReport& rep = r.report;
  std::printf("views: %zu used, %zu rejected\n", rep.views.size(), rep.rejected.size());
  for (const auto& [name, status] : rep.rejected) {
    std::printf("  rejected %s: %s\n", name.c_str(), std::string(to_string(status)).c_str());
  }
  std::printf("%-34s %9s %9s %12s\n", "view", "left px", "right px", "epipolar px");
  for (const stereo::ViewError& v : rep.views) {
    std::printf("%-34s %9.3f %9.3f %12.3f\n", v.name.c_str(), v.left_rms_px, v.right_rms_px,
                v.epipolar_max_px);
  }
  std::printf("RMS reprojection error: %.3f px (each camera alone: left %.3f, right %.3f)\n",
              rep.rms_px, rep.left_rms_px, rep.right_rms_px);
  std::printf("baseline: %.2f mm\n", rep.baseline_mm);
  std::printf("rectified epipolar error: mean %.3f px, max %.3f px\n", rep.epipolar_mean_px,
              rep.epipolar_max_px);
  const StereoRig rig = r.calibration.rig();
  std::printf("rectified rig: f %.2f px, cx %.2f px, cy %.2f px, baseline %.2f mm\n",
              rig.intrinsics.fx, rig.intrinsics.cx, rig.intrinsics.cy, rig.baseline_mm);
  std::printf("wrote %s\n", output.string().c_str());
  if (!camera_info_dir.empty()) {
    std::printf("wrote %s and %s (ROS camera_info)\n",
                (fs::path(camera_info_dir) / "left.yaml").string().c_str(),
                (fs::path(camera_info_dir) / "right.yaml").string().c_str());
  }
}

Status run(const CalibrateArgs& a) {
  stereo::StereoCalibrationOptions options;
  options.board.square_mm = a.square_mm;
  STEREOMAP_RETURN_IF_ERROR(stereo::parse_board_size(a.board, options.board)
                                .with_context("--board"));
  auto model = stereo::parse_distortion_model(a.distortion);
  if (!model) return model.status().with_context("--distortion");
  options.distortion = *model;
  options.alpha = a.alpha;
  options.corner_window_px = a.corner_window_px;
  // CLI11 has range-checked each option; this catches what only the combination shows.
  STEREOMAP_RETURN_IF_ERROR(stereo::validate(options).with_context("options"));

  auto left = expand(a.left, "--left");
  if (!left) return left.status();
  auto right = expand(a.right, "--right");
  if (!right) return right.status();
  if (left->size() != right->size()) {
    return Status::error("--left matches " + std::to_string(left->size()) + " files, --right " +
                         std::to_string(right->size()) + ": they must pair up one to one");
  }

  std::vector<stereo::ViewCorners> views;
  views.reserve(left->size());
  Progress progress("calibrate: finding corners", static_cast<long>(left->size()));
  for (std::size_t i = 0; i < left->size(); ++i) {
    const fs::path& lp = (*left)[i];
    const fs::path& rp = (*right)[i];
    auto li = io::read_gray(lp);
    if (!li) return li.status();
    auto ri = io::read_gray(rp);
    if (!ri) return ri.status();
    auto v = stereo::detect_view(lp.filename().string() + " + " + rp.filename().string(), *li,
                                 *ri, options);
    if (!v) return v.status().with_context(lp.string());
    views.push_back(std::move(*v));
    progress.update(static_cast<long>(i + 1), views.back().usable() ? "board found" : "no board");
  }
  progress.finish();

  auto result = stereo::calibrate_stereo(views, options);
  if (!result) return result.status();
  STEREOMAP_RETURN_IF_ERROR(io::write_calibration(a.output, result->calibration));
  if (!a.camera_info_dir.empty()) {
    STEREOMAP_RETURN_IF_ERROR(
        io::write_camera_info_pair(a.camera_info_dir, result->calibration));
  }
  print_report(*result, a.output, a.camera_info_dir);
  return Status::ok();
}

CommandSpec spec{
    "calibrate", "Calibrate a stereo camera from chessboard image pairs; writes calib.yaml",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<CalibrateArgs>();
      sub.add_option("--left", a->left,
                     "left images: a quoted pattern ('DIR/left*.jpg') or files; sorted by name")->type_name("FILE")
          ->required();
      sub.add_option("--right", a->right, "right images, paired with --left in name order")->type_name("FILE")
          ->required();
      sub.add_option("--board", a->board, "inner corners per row x per column, e.g. 9x6")->type_name("COLSxROWS")
          ->required();
      sub.add_option("--square", a->square_mm, "side of one chessboard square, mm, (0, 10000]")
          ->required()
          ->check(CLI::Validator(
              [](std::string& text) -> std::string {
                double v = 0;
                const bool parsed = CLI::detail::lexical_cast(text, v);
                return parsed && v > 0 && v <= 10000 ? "" : text + ": must be in (0, 10000] mm";
              },
              "(0, 10000]"));
      sub.add_option("-o,--output", a->output, "calibration file to write (calib.yaml)")->type_name("FILE")
          ->required();
      sub.add_option("--camera-info", a->camera_info_dir,
                     "also write the pair as ROS camera_info files DIR/left.yaml and "
                     "DIR/right.yaml (readable by --calib DIR/left.yaml)")->type_name("DIR");
      sub.add_option("--distortion", a->distortion,
                     "lens model: radial2 | brown4 | brown5 | rational8")
          ->capture_default_str()
          ->check(CLI::IsMember({"radial2", "brown4", "brown5", "rational8"}));
      sub.add_option("--alpha", a->alpha,
                     "rectification scaling in [0, 1]: 0 only valid pixels, 1 all source pixels")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0));
      sub.add_option("--corner-window", a->corner_window_px,
                     "half-size of the sub-pixel corner search window, px, [2, 30]")
          ->capture_default_str()
          ->check(CLI::Range(2, 30));
      return [a] { return run(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(spec);

}  // namespace
}  // namespace stereomap::cli
