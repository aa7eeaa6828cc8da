#pragma once
// The vision stages in pipeline order (docs/vision.md): floor removal, spike smoothing, melding
// and masking, object labelling, plane fitting. VisionOptions gathers their options, presets give
// the thesis's experiment settings by name, and VisionStages runs them frame after frame on
// buffers it keeps.

#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/core/plane.h"
#include "stereomap/core/status.h"
#include "stereomap/vision/floor_removal.h"
#include "stereomap/vision/labelling.h"
#include "stereomap/vision/meld_mask.h"
#include "stereomap/vision/planes.h"
#include "stereomap/vision/spike_smoothing.h"

namespace stereomap::vision {

/// The options of every vision stage. The defaults are the `default` preset.
struct VisionOptions {
  FloorOptions floor;
  SpikeSmoothingOptions spikes;
  MeldMaskOptions meld;
  /// min_level is usually meld.mask_level (the presets set it so); after masking no lower level
  /// is left anyway, so a smaller value only matters when the mask is lowered.
  LabelOptions labels{.min_level = 17};
  PlaneOptions planes;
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
                                       const std::optional<FloorGeometry>& geometry = {});

  /// Runs the stages on `disparity` into `result` (its buffers are reused). Fails when floor
  /// removal runs and the image does not have the rig's height.
  Status run(ConstDisparityView disparity, VisionResult& result,
             KeepIntermediates keep = KeepIntermediates::kNo,
             const StageObserver& observer = {});

  [[nodiscard]] const VisionOptions& options() const { return options_; }
  /// True when floor removal is part of the run.
  [[nodiscard]] bool removes_floor() const { return floor_.has_value(); }

 private:
  VisionStages() = default;
  VisionOptions options_;
  std::optional<FloorModel> floor_;
  Disparity work_;
};

/// One frame, without keeping buffers: stages 2–5, and 1 when `geometry` is given (and the
/// floor mode is not off).
[[nodiscard]] Expected<VisionResult> run_vision_stages(
    const VisionOptions& options, ConstDisparityView disparity,
    const std::optional<FloorGeometry>& geometry = {},
    KeepIntermediates keep = KeepIntermediates::kNo);

}  // namespace stereomap::vision
