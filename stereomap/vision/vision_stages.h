#pragma once
// The vision stages in pipeline order (docs/vision.md): floor removal, spike smoothing, melding
// and masking, object labelling, plane fitting. VisionOptions gathers their options, presets give
// the thesis's experiment settings by name, and VisionStages runs them frame after frame on
// buffers it keeps.

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/core/plane.h"
#include "stereomap/core/status.h"
#include "stereomap/vision/disparity_bins.h"
#include "stereomap/vision/floor_removal.h"
#include "stereomap/vision/labelling.h"
#include "stereomap/vision/meld_mask.h"
#include "stereomap/vision/planes.h"
#include "stereomap/vision/spike_smoothing.h"

namespace stereomap::vision {

/// Masking by metric range instead of by level (new in stereomap; the thesis masks by level).
struct RangeMaskOptions {
  /// Pixels nearer than this are erased (and may be melded over); mm, [0, max_range_mm);
  /// 0 = no near limit.
  double min_range_mm = 0.0;
  /// Pixels farther than this are erased; mm, [0, 1e6]; 0 = mask by meld.mask_level instead.
  double max_range_mm = 0.0;
  [[nodiscard]] bool enabled() const { return max_range_mm > 0 || min_range_mm > 0; }
};

/// The options of every vision stage. The defaults are the `default` preset's stage values
/// (pipeline::preset("default") sets some of them again for its camera).
///
/// Units: the options are in pixels of disparity ("levels") and millimetres; when the stages
/// run on bins (bins.mode fixed or depth), VisionStages converts them: a level threshold
/// becomes the first bin whose centre reaches it, meld.variance_levels becomes as many bins as
/// cover that many pixels, and a range mask the bins inside the range.
struct VisionOptions {
  /// What the stages label by: whole levels (the thesis) or sub-pixel bins.
  BinOptions bins;
  FloorOptions floor;
  SpikeSmoothingOptions spikes;
  MeldMaskOptions meld;
  RangeMaskOptions range;
  /// min_level is usually meld.mask_level (the presets set it so); after masking no lower level
  /// is left anyway, so a smaller value only matters when the mask is lowered.
  LabelOptions labels{.min_level = 17};
  PlaneOptions planes;
};

/// What the stages need to know about their input: the matcher's search range (bins cover
/// 1..D) and, for depth bins and range masks, the camera's f·B and d0.
struct VisionInput {
  int max_disparity = 255;
  DisparityToRange camera;
};

/// Checks every stage's options; the message names field, value and rule.
[[nodiscard]] Status validate(const VisionOptions& options);

/// The presets' names: "corridor", "default", "lowlight", "open-area".
[[nodiscard]] std::span<const std::string_view> vision_preset_names();

/// Options by preset name. corridor / lowlight / open-area are the thesis's experiments
/// (Tables 4.2–4.4: HSS s, mask m, meld p, variance v = 10/17/5/1, 5/10/5/1, 10/9/5/1) with
/// floor removal off; default is corridor's stage values with floor removal on.
[[nodiscard]] Expected<VisionOptions> vision_preset(std::string_view name);

/// The stages, in pipeline order.
enum class VisionStage { kFloor, kSpikes, kMeld, kLabels, kPlanes };
inline constexpr VisionStage kVisionStages[] = {VisionStage::kFloor, VisionStage::kSpikes,
                                                VisionStage::kMeld, VisionStage::kLabels,
                                                VisionStage::kPlanes};
/// Short stage names, as in statistics and debug file names: floor, hss, meld, labels, planes.
[[nodiscard]] std::string_view stage_name(VisionStage stage);

/// Whether run() keeps a copy of the image after each stage (for debug pictures).
enum class KeepIntermediates { kNo, kYes };

/// The disparity image before and after each stage (after_floor equals input when floor
/// removal did not run).
struct VisionIntermediates {
  Disparity input;
  Disparity after_floor;
  Disparity after_spikes;
  Disparity after_meld;
};

/// Statistics of every stage; `floor` is empty when floor removal did not run.
struct VisionStats {
  std::optional<FloorStats> floor;
  SpikeSmoothingStats spikes;
  MeldMaskStats meld;
  LabelStats labels;
  PlaneStats planes;
  int width = 0;   ///< image size, for percentages
  int height = 0;
};

/// One frame's results.
struct VisionResult {
  std::vector<Plane> planes;
  VisionStats stats;
  Labelling labelling;  ///< the label image and objects the planes came from
  std::optional<VisionIntermediates> intermediates;
};

/// When a StageObserver is called.
enum class StageEvent { kBegin, kEnd };

/// Told before and after each stage that runs, so that the caller can time the stages; the
/// stages themselves do not read clocks.
using StageObserver = std::function<void(VisionStage stage, StageEvent event)>;

/// Runs the stages frame after frame, reusing its working image, the floor thresholds and the
/// labelling buffers (kept in the VisionResult passed to run()).
class VisionStages {
 public:
  /// Validates `options`; floor removal runs only when `geometry` is given and
  /// options.floor.mode is not kOff.
  static Expected<VisionStages> create(const VisionOptions& options,
                                       const std::optional<FloorGeometry>& geometry = {},
                                       const VisionInput& input = {});

  /// Runs the stages on whole levels (the thesis's way, whatever bins.mode says) into `result`
  /// (its buffers are reused); planes' disparity_px are their levels. Fails when floor removal
  /// runs and the image does not have the rig's height.
  Status run(ConstDisparityView disparity, VisionResult& result,
             KeepIntermediates keep = KeepIntermediates::kNo,
             const StageObserver& observer = {});

  /// Runs the stages on disparity × 16 (Matcher::compute_subpixel), quantised into bins.mode's
  /// bins; planes carry the mean and spread of their pixels' sub-pixel disparities. The
  /// intermediates are kept as whole levels (each bin's centre rounded). The same failures.
  Status run_subpixel(ImageView<const std::uint16_t> sixteenths, VisionResult& result,
                      KeepIntermediates keep = KeepIntermediates::kNo,
                      const StageObserver& observer = {});

  [[nodiscard]] const VisionOptions& options() const { return options_; }
  /// True when floor removal is part of the run.
  [[nodiscard]] bool removes_floor() const { return floor_.has_value(); }

 private:
  VisionStages() = default;
  // The stage options in the units of one kind of image (levels or bins).
  struct Plan {
    MeldMaskOptions meld;
    LabelOptions labels;
    std::vector<std::uint16_t> floor_thresholds;  // per row; bins plan only
  };
  Status start(int height, VisionResult& result, KeepIntermediates keep) const;
  VisionOptions options_;
  std::optional<FloorModel> floor_;
  std::optional<DisparityBins> bins_;  // of options_.bins, for run_subpixel
  Plan levels_plan_;
  Plan bins_plan_;
  Disparity work_;
  Image<std::uint16_t> work_bins_;
  Image<std::uint16_t> work_fine_;  // the input after floor removal, on sub-pixel bins
};

/// One frame, without keeping buffers: stages 2–5, and 1 when `geometry` is given (and the
/// floor mode is not off).
[[nodiscard]] Expected<VisionResult> run_vision_stages(
    const VisionOptions& options, ConstDisparityView disparity,
    const std::optional<FloorGeometry>& geometry = {},
    KeepIntermediates keep = KeepIntermediates::kNo);

/// Checks the range mask: both finite, min in [0, max) when max is set.
[[nodiscard]] Status validate(const RangeMaskOptions& options);

}  // namespace stereomap::vision
