#include "stereomap/vision/vision_stages.h"

#include <array>
#include <string>

namespace stereomap::vision {

namespace {

constexpr std::array<std::string_view, 4> kPresetNames = {"corridor", "default", "lowlight",
                                                          "open-area"};

// The thesis's per-experiment stage settings (Tables 4.2–4.4), floor removal off so that its
// behaviour can be reproduced.
VisionOptions thesis_preset(int max_run, int mask_level) {
  VisionOptions o;
  o.floor.mode = FloorMode::kOff;
  o.spikes.max_run = max_run;
  o.meld.mask_level = mask_level;
  o.meld.proximity_px = 5;
  o.meld.variance_levels = 1;
  o.labels.min_level = mask_level;
  return o;
}

void copy_into(ConstDisparityView src, Disparity& dst) {
  dst.resize(src.width(), src.height());
  for (int y = 0; y < src.height(); ++y) {
    std::copy_n(src.row(y), src.width(), dst.row(y));
  }
}

}  // namespace

Status validate(const VisionOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options.floor));
  STEREOMAP_RETURN_IF_ERROR(validate(options.spikes));
  STEREOMAP_RETURN_IF_ERROR(validate(options.meld));
  STEREOMAP_RETURN_IF_ERROR(validate(options.labels));
  STEREOMAP_RETURN_IF_ERROR(validate(options.planes));
  return Status::ok();
}

std::span<const std::string_view> vision_preset_names() { return kPresetNames; }

Expected<VisionOptions> vision_preset(std::string_view name) {
  if (name == "default") return VisionOptions{};
  if (name == "corridor") return thesis_preset(10, 17);
  if (name == "lowlight") return thesis_preset(5, 10);
  if (name == "open-area") return thesis_preset(10, 9);
  std::string known;
  for (std::string_view n : kPresetNames) known += (known.empty() ? "" : ", ") + std::string(n);
  return Status::error("preset = '" + std::string(name) + "': unknown; known presets: " + known);
}

std::string_view stage_name(VisionStage stage) {
  switch (stage) {
    case VisionStage::kFloor: return "floor";
    case VisionStage::kSpikes: return "hss";
    case VisionStage::kMeld: return "meld";
    case VisionStage::kLabels: return "labels";
    case VisionStage::kPlanes: return "planes";
  }
  return "?";
}

Expected<VisionStages> VisionStages::create(const VisionOptions& options,
                                            const std::optional<FloorGeometry>& geometry) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  VisionStages stages;
  stages.options_ = options;
  if (geometry && options.floor.mode != FloorMode::kOff) {
    auto model = FloorModel::create(options.floor, *geometry);
    if (!model) return model.status();
    stages.floor_ = std::move(*model);
  }
  return stages;
}

Status VisionStages::run(ConstDisparityView disparity, VisionResult& result,
                         KeepIntermediates keep, const StageObserver& observer) {
  if (floor_ && disparity.height() != floor_->rows()) {
    return Status::error("disparity image has " + std::to_string(disparity.height()) +
                         " rows, the camera (rig.intrinsics.height) " +
                         std::to_string(floor_->rows()));
  }
  auto notify = [&](VisionStage stage, StageEvent event) {
    if (observer) observer(stage, event);
  };
  const bool keep_images = keep == KeepIntermediates::kYes;
  if (keep_images) {
    if (!result.intermediates) result.intermediates.emplace();
    copy_into(disparity, result.intermediates->input);
  } else {
    result.intermediates.reset();
  }
  result.stats = VisionStats{};
  result.stats.width = disparity.width();
  result.stats.height = disparity.height();
  copy_into(disparity, work_);

  if (floor_) {
    notify(VisionStage::kFloor, StageEvent::kBegin);
    result.stats.floor = remove_floor(*floor_, work_.view());
    notify(VisionStage::kFloor, StageEvent::kEnd);
  }
  if (keep_images) result.intermediates->after_floor = work_;

  notify(VisionStage::kSpikes, StageEvent::kBegin);
  result.stats.spikes = smooth_spikes(options_.spikes, work_.view());
  notify(VisionStage::kSpikes, StageEvent::kEnd);
  if (keep_images) result.intermediates->after_spikes = work_;

  notify(VisionStage::kMeld, StageEvent::kBegin);
  result.stats.meld = meld_and_mask(options_.meld, work_.view());
  notify(VisionStage::kMeld, StageEvent::kEnd);
  if (keep_images) result.intermediates->after_meld = work_;

  notify(VisionStage::kLabels, StageEvent::kBegin);
  result.stats.labels = label_objects(options_.labels, work_.view(), result.labelling);
  notify(VisionStage::kLabels, StageEvent::kEnd);

  notify(VisionStage::kPlanes, StageEvent::kBegin);
  result.stats.planes = fit_planes(options_.planes, result.labelling, result.planes);
  notify(VisionStage::kPlanes, StageEvent::kEnd);
  return Status::ok();
}

Expected<VisionResult> run_vision_stages(const VisionOptions& options,
                                         ConstDisparityView disparity,
                                         const std::optional<FloorGeometry>& geometry,
                                         KeepIntermediates keep) {
  auto stages = VisionStages::create(options, geometry);
  if (!stages) return stages.status();
  VisionResult result;
  STEREOMAP_RETURN_IF_ERROR(stages->run(disparity, result, keep));
  return result;
}

}  // namespace stereomap::vision
