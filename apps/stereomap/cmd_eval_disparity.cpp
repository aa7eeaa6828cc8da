// `stereomap eval-disparity OUT.png --gt GT.png --gt-scale S`: bad-pixel rates, mean absolute
// error and density of a disparity image against ground truth, as a table or JSON.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "apps/stereomap/command.h"
#include "stereomap/core/cv_interop.h"
#include "stereomap/io/images.h"
#include "stereomap/stereo/metrics.h"

namespace stereomap::cli {
namespace {

struct EvalArgs {
  std::string estimate;
  std::string truth;
  double gt_scale = 1.0;
  std::string mask;
  bool json = false;
};

std::string size_of(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

// The ground truth may be stored `scale` times larger than the estimate (e.g. aloeGT.png, full
// size, against a one-third-size estimate with --gt-scale 3): it is then sampled to the
// estimate's size by nearest neighbour. Resizers round the shrunk size either way, hence the
// one-pixel tolerance. Any other size difference is an error.
bool is_scaled_size(const cv::Mat& big, const cv::Size& small, double scale) {
  return std::abs(big.cols / scale - small.width) < 1.0 &&
         std::abs(big.rows / scale - small.height) < 1.0;
}

Status run(const EvalArgs& a) {
  if (!(std::isfinite(a.gt_scale) && a.gt_scale > 0)) {
    std::ostringstream text;
    text << a.gt_scale;
    return Status::error("--gt-scale = " + text.str() + ": must be a positive number");
  }
  auto estimate = io::read_disparity(a.estimate);
  if (!estimate) return estimate.status();
  auto truth = io::read_disparity(a.truth, a.gt_scale);
  if (!truth) return truth.status();
  const cv::Size size = estimate->size();
  const cv::Size truth_size = truth->size();
  cv::Mat gt = *truth;
  if (truth_size != size) {
    if (!is_scaled_size(*truth, size, a.gt_scale)) {
      return Status::error(a.truth + " is " + size_of(*truth) + " but " + a.estimate + " is " +
                           size_of(*estimate) +
                           ": sizes must be equal, or the ground truth --gt-scale times larger");
    }
    cv::resize(*truth, gt, size, 0, 0, cv::INTER_NEAREST);
  }
  cv::Mat mask;
  if (!a.mask.empty()) {
    auto m = io::read_gray(a.mask);
    if (!m) return m.status();
    mask = *m;
    if (mask.size() != size) {
      if (mask.size() != truth_size || truth_size == size) {
        return Status::error(a.mask + " is " + size_of(mask) + " but " + a.estimate + " is " +
                             size_of(*estimate) +
                             ": the mask must have the size of the estimate or of the ground "
                             "truth");
      }
      cv::resize(*m, mask, size, 0, 0, cv::INTER_NEAREST);
    }
  }
  auto metrics = stereo::evaluate_disparity(
      as_view<float>(*estimate), as_view<float>(gt),
      mask.empty() ? ImageView<const std::uint8_t>{} : as_view<std::uint8_t>(mask));
  if (!metrics) return metrics.status().with_context(a.estimate);
  const auto& m = *metrics;
  if (a.json) {
    nlohmann::json j;
    j["estimate"] = a.estimate;
    j["ground_truth"] = a.truth;
    j["gt_scale"] = a.gt_scale;
    j["mask"] = a.mask.empty() ? nlohmann::json() : nlohmann::json(a.mask);
    j["gt_pixels"] = m.gt_pixels;
    j["estimated_pixels"] = m.estimated_pixels;
    j["density_percent"] = m.density_percent;
    j["mean_abs_error_px"] = m.mean_abs_error_px;
    for (const auto& b : m.bad) {
      j["bad_" + std::to_string(static_cast<int>(b.threshold_px))] = {
          {"threshold_px", b.threshold_px},
          {"with_missing_percent", b.percent_with_missing},
          {"of_estimated_percent", b.percent_of_estimated}};
    }
    std::cout << j.dump(2) << "\n";
    return Status::ok();
  }
  std::printf("%s against %s (values / %g)%s\n", a.estimate.c_str(), a.truth.c_str(), a.gt_scale,
              a.mask.empty() ? "" : (", mask " + a.mask).c_str());
  std::printf("  pixels with ground truth  %ld\n", m.gt_pixels);
  std::printf("  with an estimate          %ld  (density %.2f %%)\n", m.estimated_pixels,
              m.density_percent);
  std::printf("  mean absolute error       %.3f px  (estimated pixels)\n", m.mean_abs_error_px);
  std::printf("                  missing = bad   estimated only\n");
  for (const auto& b : m.bad) {
    std::printf("  bad-%d (> %g px)   %7.2f %%        %7.2f %%\n", static_cast<int>(b.threshold_px),
                b.threshold_px, b.percent_with_missing, b.percent_of_estimated);
  }
  return Status::ok();
}

const CommandSpec kSpec{
    "eval-disparity",
    "Bad-1/2/4 %, mean absolute error and density of a disparity image against ground truth",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<EvalArgs>();
      sub.add_option("OUT", a->estimate,
                     "disparity to evaluate: 16-bit PNG (value / 256) or 8-bit (levels)")->type_name("FILE")
          ->required();
      sub.add_option("--gt", a->truth, "ground truth, same encoding; 0 = unknown")->type_name("FILE")->required();
      sub.add_option("--gt-scale", a->gt_scale,
                     "divide ground-truth values by S; a ground truth S times larger than OUT is "
                     "sampled down (nearest)")
          ->capture_default_str();
      sub.add_option("--mask", a->mask, "MASK.png: only nonzero pixels count")->type_name("FILE");
      sub.add_flag("--json", a->json, "print JSON instead of the table");
      return [a]() { return run(*a); };
    }};

STEREOMAP_REGISTER_COMMAND(kSpec);

}  // namespace
}  // namespace stereomap::cli
