// `stereomap disparity LEFT RIGHT -o OUT.png`: one stereo pair through a matcher, written as a
// KITTI-style 16-bit disparity PNG (and optionally an 8-bit view). With --calib a raw pair is
// rectified first (stereo::Rectifier), so a calibrated camera's images can be matched directly.

#include <chrono>
#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "apps/stereomap/command.h"
#include "apps/stereomap/preset_option.h"
#include "stereomap/core/cv_interop.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/images.h"
#include "stereomap/pipeline/config.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/stereo/rectify.h"
#include "stereomap/stereo/semi_global.h"

namespace stereomap::cli {
namespace {

struct DisparityArgs {
  std::string left;
  std::string right;
  std::string output;
  std::string display;
  std::string calib;
  std::string matcher = "sgm";
  std::string preset;
  std::string scale = "1";
  int max_disparity = stereo::MatcherOptions{}.max_disparity;
  stereo::BirchfieldTomasiOptions bt;
  std::string dissimilarity = "one-sided";
  std::string post_processing = "propagate";
  std::string config;
  std::string fill;
  std::string census;
  int paths = 8;
  int p1 = 0;
  int p2 = 0;
  int threads = 0;
};

std::string size_of(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

// "0.5" or a fraction such as "1/3" (so that a third is exactly a third), in (0, 1].
Expected<double> parse_scale(const std::string& text) {
  auto bad = [&text] {
    return Status::error("--scale = '" + text + "': must be a number or a fraction in (0, 1]");
  };
  double value = 0;
  try {
    std::size_t used = 0;
    const auto slash = text.find('/');
    if (slash == std::string::npos) {
      value = std::stod(text, &used);
      if (used != text.size()) return bad();
    } else {
      const std::string num = text.substr(0, slash);
      const std::string den = text.substr(slash + 1);
      const double n = std::stod(num, &used);
      if (used != num.size()) return bad();
      const double d = std::stod(den, &used);
      if (used != den.size() || d == 0.0) return bad();
      value = n / d;
    }
  } catch (const std::exception&) {
    return bad();
  }
  if (!(value > 0.0 && value <= 1.0)) return bad();
  return value;
}

// Library messages name the options field ("matcher.bt.match_reward = -1: ..."); on the
// command line the user knows the flag, so the field is replaced by it.
Status with_flag_names(Status st) {
  static const std::pair<const char*, const char*> kFlags[] = {
      {"matcher.max_disparity", "--max-disparity"},
      {"matcher.kind", "--matcher"},
      {"matcher preset", "--preset"},
      {"matcher.bt.occlusion_penalty", "--occlusion-penalty"},
      {"matcher.bt.match_reward", "--match-reward"},
      {"matcher.bt.resist_min_run", "--resist-min-run"},
      {"matcher.bt.propagate_min_run", "--propagate-min-run"},
      {"matcher.bt.overrun_step_min_run", "--overrun-step-min-run"},
      {"matcher.sgm.paths", "--paths"},
      {"matcher.sgm.p1", "--p1"},
      {"matcher.sgm.p2", "--p2"},
      {"matcher.sgm.threads", "--threads"}};
  if (st) return st;
  const std::string& msg = st.message();
  for (const auto& [field, flag] : kFlags) {
    const std::string f = field;
    if (msg.compare(0, f.size(), f) == 0) return Status::error(flag + msg.substr(f.size()));
  }
  return st;
}

// The options as the user gave them: a preset first, then every option given explicitly.
Expected<stereo::MatcherOptions> build_options(const DisparityArgs& a, const CLI::App& sub) {
  stereo::MatcherOptions o;
  // Without a config the matcher's settings are the default run preset's (sgm, its settings).
  o.sgm = stereo::MatcherOptions{}.sgm;
  if (!a.config.empty()) {
    // The matcher section of a run configuration (docs/configuration.md), then the flags.
    auto c = pipeline::load_config(a.config);
    if (!c) return c.status();
    o = c->matcher;
  }
  if (a.preset == "birchfield") {
    auto p = stereo::apply_matcher_preset(a.preset, o);
    if (!p) return p.status();
    o = *p;
  } else if (!a.preset.empty()) {
    // A run preset: the matcher settings `run --preset NAME` starts from.
    if (!a.config.empty()) {
      return Status::error("--preset " + a.preset + " and --config " + a.config +
                           ": give one or the other (a config names its preset in `preset:`)");
    }
    auto p = pipeline::preset(a.preset);
    if (!p) return p.status();
    o = p->matcher;
  }
  if ((a.preset.empty() && a.config.empty()) || sub.count("--matcher") > 0) {
    auto kind = stereo::parse_matcher_kind(a.matcher);
    if (!kind) return kind.status();
    o.kind = *kind;
  }
  if (sub.count("--max-disparity") > 0) o.max_disparity = a.max_disparity;
  if (sub.count("--occlusion-penalty") > 0) o.bt.occlusion_penalty = a.bt.occlusion_penalty;
  if (sub.count("--match-reward") > 0) o.bt.match_reward = a.bt.match_reward;
  if (sub.count("--resist-min-run") > 0) o.bt.resist_min_run = a.bt.resist_min_run;
  if (sub.count("--propagate-min-run") > 0) o.bt.propagate_min_run = a.bt.propagate_min_run;
  if (sub.count("--overrun-step-min-run") > 0) {
    o.bt.overrun_step_min_run = a.bt.overrun_step_min_run;
  }
  if (sub.count("--paths") > 0) o.sgm.paths = a.paths;
  if (sub.count("--p1") > 0) o.sgm.p1 = a.p1;
  if (sub.count("--p2") > 0) o.sgm.p2 = a.p2;
  if (sub.count("--threads") > 0) o.sgm.threads = a.threads;
  if (!a.census.empty()) {
    if (a.census == "5x5") o.sgm.census = stereo::CensusWindow::k5x5;
    else if (a.census == "7x7") o.sgm.census = stereo::CensusWindow::k7x7;
    else if (a.census == "9x7") o.sgm.census = stereo::CensusWindow::k9x7;
    else return Status::error("--census = '" + a.census + "': must be 5x5, 7x7 or 9x7");
  }
  if (sub.count("--fill") > 0 && o.kind == stereo::MatcherKind::kSemiGlobal) {
    // For sgm, --fill sets its own fill step; for the others it is applied afterwards.
    if (a.fill == "none") o.sgm.fill = stereo::FillMode::kNone;
    else if (a.fill == "background") o.sgm.fill = stereo::FillMode::kBackground;
  }
  if (sub.count("--dissimilarity") == 0 && sub.count("--post-processing") == 0) {
    STEREOMAP_RETURN_IF_ERROR(stereo::validate(o));
    return o;
  }
  if (a.dissimilarity == "one-sided") {
    o.bt.dissimilarity = stereo::DissimilarityMode::kOneSided;
  } else if (a.dissimilarity == "symmetric") {
    o.bt.dissimilarity = stereo::DissimilarityMode::kSymmetric;
  } else {
    return Status::error("--dissimilarity = '" + a.dissimilarity +
                         "': must be one-sided or symmetric");
  }
  if (a.post_processing == "propagate") {
    o.bt.post_processing = stereo::BtPostProcessing::kPropagate;
  } else if (a.post_processing == "none") {
    o.bt.post_processing = stereo::BtPostProcessing::kNone;
  } else {
    return Status::error("--post-processing = '" + a.post_processing +
                         "': must be propagate or none");
  }
  STEREOMAP_RETURN_IF_ERROR(stereo::validate(o));
  return o;
}

Status run(const DisparityArgs& a, const CLI::App& sub) {
  auto options = build_options(a, sub);
  if (!options) return with_flag_names(options.status());
  auto scale = parse_scale(a.scale);
  if (!scale) return scale.status();
  // The calibration is read before the images so that a bad file is reported first, and the
  // Rectifier's maps are made here, once.
  std::optional<stereo::Rectifier> rectifier;
  if (!a.calib.empty()) {
    auto calib = io::read_calibration(a.calib);
    if (!calib) return calib.status();
    auto r = stereo::Rectifier::create(*calib);
    if (!r) return r.status().with_context(a.calib);
    rectifier = std::move(*r);
  }
  auto left = io::read_gray(a.left);
  if (!left) return left.status();
  auto right = io::read_gray(a.right);
  if (!right) return right.status();
  if (rectifier) {
    // Each image against the calibration, so the message names the file that is wrong (this
    // also catches a pair of two different sizes).
    const std::string against = " (calibration " + a.calib + ")";
    STEREOMAP_RETURN_IF_ERROR(
        rectifier->check_input(*left, stereo::Side::kLeft).with_context(a.left + against));
    STEREOMAP_RETURN_IF_ERROR(
        rectifier->check_input(*right, stereo::Side::kRight).with_context(a.right + against));
    // Rectified at the calibration's size, before any --scale: the maps are for that size.
    // A `rectified: true` calibration passes the images through unchanged.
    stereo::RectifiedPair pair;
    STEREOMAP_RETURN_IF_ERROR(rectifier->rectify(*left, *right, pair));
    *left = pair.left;
    *right = pair.right;
  } else if (left->size() != right->size()) {
    return Status::error(a.left + " is " + size_of(*left) + " but " + a.right + " is " +
                         size_of(*right) + ": sizes must be equal");
  }
  if (*scale != 1.0) {
    // Gray first, then area averaging: the order the demo, the tests and the docs use.
    cv::Mat l;
    cv::Mat r;
    cv::resize(*left, l, cv::Size(), *scale, *scale, cv::INTER_AREA);
    cv::resize(*right, r, cv::Size(), *scale, *scale, cv::INTER_AREA);
    if (l.empty() || l.cols < 2) {
      return Status::error("--scale = " + a.scale + ": leaves " + a.left + " too small (" +
                           size_of(l) + ")");
    }
    *left = l;
    *right = r;
  }
  if (options->max_disparity >= left->cols) {
    return Status::error("--max-disparity = " + std::to_string(options->max_disparity) +
                         ": must be below the image width " + std::to_string(left->cols) + " of " +
                         a.left);
  }
  auto matcher = stereo::create_matcher(*options);
  if (!matcher) return matcher.status();
  Image<std::uint16_t> sixteenths(left->cols, left->rows);
  const auto start = std::chrono::steady_clock::now();
  STEREOMAP_RETURN_IF_ERROR((*matcher)->compute_subpixel(
      as_view<std::uint8_t>(*left), as_view<std::uint8_t>(*right), sixteenths.view()));
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (a.fill == "background" && options->kind != stereo::MatcherKind::kSemiGlobal) {
    stereo::fill_missing_background(sixteenths.view(), 0);
  }
  // Sub-pixel values on disk (× 256), whole levels for the view.
  cv::Mat as_float;
  as_mat(sixteenths).convertTo(as_float, CV_32F, 1.0 / 16.0);
  Disparity disparity(left->cols, left->rows);
  stereo::sixteenths_to_levels(sixteenths.view(), options->max_disparity, disparity.view());
  STEREOMAP_RETURN_IF_ERROR(io::write_disparity_png(a.output, as_float));
  if (!a.display.empty()) {
    STEREOMAP_RETURN_IF_ERROR(
        io::write_image(a.display, io::disparity_view(disparity.view(), options->max_disparity)));
  }
  long estimated = 0;
  for (int y = 0; y < disparity.height(); ++y) {
    for (int x = 0; x < disparity.width(); ++x) estimated += disparity(x, y) != 0 ? 1 : 0;
  }
  std::printf("%s: %dx%d, %s, D=%d, %.1f ms, %.1f %% of pixels with an estimate\n",
              a.output.c_str(), disparity.width(), disparity.height(),
              std::string(stereo::to_string(options->kind)).c_str(), options->max_disparity, ms,
              100.0 * static_cast<double>(estimated) /
                  static_cast<double>(disparity.width() * disparity.height()));
  if (rectifier) {
    std::printf("%s %s: rectified rig f %.2f px, cx %.2f px, cy %.2f px, baseline %.2f mm\n",
                rectifier->passes_through() ? "calibration (rectified: true)" : "rectified with",
                a.calib.c_str(), rectifier->rig().intrinsics.fx, rectifier->rig().intrinsics.cx,
                rectifier->rig().intrinsics.cy, rectifier->rig().baseline_mm);
  }
  if (!a.display.empty()) std::printf("%s: view, level D = 255\n", a.display.c_str());
  return Status::ok();
}

const CommandSpec kSpec{
    "disparity",
    "Disparity of one stereo pair, rectified or raw with --calib (16-bit PNG, value = "
    "disparity x 256)",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<DisparityArgs>();
      sub.add_option("LEFT", a->left,
                     "left image, rectified unless --calib is given (colour is converted to gray)")->type_name("FILE")
          ->required();
      sub.add_option("RIGHT", a->right, "right image, same size")->type_name("FILE")->required();
      sub.add_option("-o,--output", a->output,
                     "OUT.png: 16-bit PNG, value = disparity x 256, 0 = no estimate")->type_name("FILE")
          ->required();
      sub.add_option("--matcher", a->matcher, "sgm | bt | opencv-bm | opencv-sgbm")
          ->type_name("NAME")
          ->check(CLI::IsMember({"sgm", "bt", "opencv-bm", "opencv-sgbm"}))
          ->capture_default_str();
      sub.add_option("--config", a->config,
                     "YAML run configuration: its matcher section (kind, D, matcher.sgm) is used; "
                     "flags override it")->type_name("FILE");
      sub.add_option("--fill", a->fill,
                     "none | background: fill runs of missing pixels along each row with the "
                     "smaller disparity of their ends (sgm: its own fill step; default: sgm's "
                     "setting, none for the others)")
          ->check(CLI::IsMember({"none", "background"}));
      sub.add_option("--census", a->census, "sgm: census window 5x5 | 7x7 | 9x7")->type_name("WxH");
      sub.add_option("--paths", a->paths, "sgm: aggregation paths, 4 or 8");
      sub.add_option("--p1", a->p1, "sgm: penalty of a one-level disparity change, [1, 255]");
      sub.add_option("--p2", a->p2, "sgm: penalty of larger changes, (p1, 2000]");
      sub.add_option("--threads", a->threads, "sgm: worker threads, 0 = all cores");
      sub.add_option("--max-disparity", a->max_disparity,
                     "D in pixels, [1, 255], below the image width (thesis preset: 20)")
          ->capture_default_str();
      add_preset_option(sub, a->preset,
                        "the matcher settings of `run --preset NAME` (thesis-*: the thesis's "
                        "BT, D = 20; default: sgm, D = 48, no fill), or birchfield: OpenCV "
                        "1.x's BT parameters on the current D; explicit options override it",
                        {"birchfield"});
      sub.add_option("--display", a->display, "VIEW.png: 8-bit view, D shown as 255")->type_name("FILE");
      sub.add_option("--calib", a->calib,
                     "calib.yaml, a ROS camera_info pair (left.yaml) or an OpenCV stereo file: "
                     "rectify a raw pair with it before matching (a rectified one only checks "
                     "the image size)")->type_name("FILE");
      sub.add_option("--scale", a->scale,
                     "shrink both images by this factor, e.g. 0.5 or 1/3 (area averaging), before "
                     "matching; disparities are then in the shrunk image's pixels, (0, 1]")->type_name("FACTOR")
          ->capture_default_str();
      sub.add_option("--occlusion-penalty", a->bt.occlusion_penalty,
                     "bt param1: cost per occlusion move, intensity levels, [0, 1000]")
          ->capture_default_str();
      sub.add_option("--match-reward", a->bt.match_reward,
                     "bt param2: reward per match move, intensity levels, [0, 255]")
          ->capture_default_str();
      sub.add_option("--resist-min-run", a->bt.resist_min_run,
                     "bt param3 ('highly reliable'): smaller-disparity runs this long stop a "
                     "propagation, pixels")
          ->capture_default_str();
      sub.add_option("--propagate-min-run", a->bt.propagate_min_run,
                     "bt param4 ('moderately reliable'): runs this long propagate, pixels")
          ->capture_default_str();
      sub.add_option("--overrun-step-min-run", a->bt.overrun_step_min_run,
                     "bt param5 ('slightly reliable'): shorter sources stop at a disparity one "
                     "level higher, pixels")
          ->capture_default_str();
      sub.add_option("--dissimilarity", a->dissimilarity,
                     "bt: one-sided (OpenCV 1.x) | symmetric (the paper)")
          ->capture_default_str();
      sub.add_option("--post-processing", a->post_processing, "bt: propagate | none")
          ->capture_default_str();
      return [a, &sub]() { return run(*a, sub); };
    }};

STEREOMAP_REGISTER_COMMAND(kSpec);

}  // namespace
}  // namespace stereomap::cli
