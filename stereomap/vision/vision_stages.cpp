#include "stereomap/vision/vision_stages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "stereomap/core/number_text.h"

namespace stereomap::vision {

namespace {

constexpr std::array<std::string_view, 4> kPresetNames = {"corridor", "default", "lowlight",
                                                          "open-area"};

// The thesis's per-experiment stage settings (Tables 4.2–4.4), floor removal off so that its
// behaviour can be reproduced.
VisionOptions thesis_preset(int max_run, int mask_level) {
  VisionOptions o;
  o.bins.mode = BinMode::kLevels;
  o.floor.mode = FloorMode::kOff;
  o.spikes.max_run = max_run;
  o.meld.mask_level = mask_level;
  o.meld.proximity_px = 5;
  o.meld.variance_levels = 1;
  o.labels.min_level = mask_level;
  return o;
}

template <typename T>
void copy_into(ImageView<const T> src, Image<T>& dst) {
  dst.resize(src.width(), src.height());
  for (int y = 0; y < src.height(); ++y) {
    std::copy_n(src.row(y), src.width(), dst.row(y));
  }
}

void levels_of_bins(const DisparityBins& bins, ImageView<const std::uint16_t> src,
                    Disparity& dst) {
  dst.resize(src.width(), src.height());
  for (int y = 0; y < src.height(); ++y) {
    const std::uint16_t* s = src.row(y);
    std::uint8_t* d = dst.row(y);
    for (int x = 0; x < src.width(); ++x) {
      d[x] = s[x] == 0 ? 0
                       : static_cast<std::uint8_t>(
                             std::clamp(std::lround(bins.centre_px(s[x])), 1L, 255L));
    }
  }
}

}  // namespace

Status validate(const RangeMaskOptions& o) {
  if (!(o.max_range_mm >= 0 && o.max_range_mm <= 1e6)) {
    return Status::error("meld.max_range_mm = " + number_text(o.max_range_mm) + ": must be in [0, 1e6]");
  }
  if (!(o.min_range_mm >= 0 && o.min_range_mm <= 1e6)) {
    return Status::error("meld.min_range_mm = " + number_text(o.min_range_mm) + ": must be in [0, 1e6]");
  }
  if (o.max_range_mm > 0 && !(o.min_range_mm < o.max_range_mm)) {
    return Status::error("meld.min_range_mm = " + number_text(o.min_range_mm) + " and meld.max_range_mm = " +
                         number_text(o.max_range_mm) + ": the minimum must be below the maximum");
  }
  return Status::ok();
}

Status validate(const VisionOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options.bins));
  STEREOMAP_RETURN_IF_ERROR(validate(options.range));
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

namespace {

// The stage options of `options` in the units of `bins`.
Expected<MeldMaskOptions> meld_in_bins(const VisionOptions& options, const DisparityBins& bins,
                                       const DisparityToRange& camera, LabelOptions& labels) {
  MeldMaskOptions meld = options.meld;
  const RangeMaskOptions& range = options.range;
  if (range.enabled()) {
    if (!(camera.focal_baseline_px_mm > 0)) {
      return Status::error("meld.min_range_mm/max_range_mm: masking by range needs the "
                           "camera's fx and baseline");
    }
    meld.mask_level = range.max_range_mm > 0
                          ? bins.first_at_or_above(camera.disparity_px(range.max_range_mm))
                          : 1;
    meld.mask_max_level = range.min_range_mm > 0
                              ? bins.last_at_or_below(camera.disparity_px(range.min_range_mm))
                              : 65535;
    meld.mask_level = std::clamp(meld.mask_level, 1, 65535);
    meld.mask_max_level = std::clamp(meld.mask_max_level, meld.mask_level, 65535);
    labels.min_level = meld.mask_level;
  } else {
    meld.mask_level = std::min(bins.first_at_or_above(options.meld.mask_level), 65535);
    labels.min_level = std::min(bins.first_at_or_above(options.labels.min_level), 65535);
  }
  if (bins.mode() != BinMode::kLevels) {
    const double per_px = bins.per_px(bins.centre_px(std::min(meld.mask_level, bins.count())));
    meld.variance_levels =
        static_cast<int>(std::lround(options.meld.variance_levels * per_px));
  }
  return meld;
}

}  // namespace

Expected<VisionStages> VisionStages::create(const VisionOptions& options,
                                            const std::optional<FloorGeometry>& geometry,
                                            const VisionInput& input) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  VisionStages stages;
  stages.options_ = options;
  if (geometry && options.floor.mode != FloorMode::kOff) {
    auto model = FloorModel::create(options.floor, *geometry);
    if (!model) return model.status();
    stages.floor_ = std::move(*model);
  }
  // Whole levels for run(); thresholds on levels are the options themselves unless a range
  // mask is set.
  auto levels = DisparityBins::create({.mode = BinMode::kLevels}, 255);
  if (!levels) return levels.status();
  stages.levels_plan_.labels = options.labels;
  if (options.range.enabled()) {
    auto meld = meld_in_bins(options, *levels, input.camera, stages.levels_plan_.labels);
    if (!meld) return meld.status();
    stages.levels_plan_.meld = *meld;
  } else {
    stages.levels_plan_.meld = options.meld;
  }
  auto bins = DisparityBins::create(options.bins, input.max_disparity, input.camera);
  if (!bins) return bins.status();
  auto meld = meld_in_bins(options, *bins, input.camera, stages.bins_plan_.labels);
  if (!meld) return meld.status();
  stages.bins_plan_.meld = *meld;
  if (stages.floor_) {
    if (options.bins.mode == BinMode::kLevels) {
      stages.bins_plan_.floor_thresholds = stages.floor_->bin_thresholds(*bins);
    } else {
      // On sub-pixel bins the floor goes before quantising, by each pixel's own disparity: a
      // depth bin near the camera is pixels wide, and judging it by its centre would keep floor
      // pixels below the threshold.
      stages.bins_plan_.floor_thresholds = stages.floor_->sixteenths_thresholds();
    }
  }
  stages.bins_.emplace(std::move(*bins));
  return stages;
}

Status VisionStages::start(int height, VisionResult& result, KeepIntermediates keep) const {
  if (floor_ && height != floor_->rows()) {
    return Status::error("disparity image has " + std::to_string(height) +
                         " rows, the camera (rig.intrinsics.height) " +
                         std::to_string(floor_->rows()));
  }
  if (keep == KeepIntermediates::kYes) {
    if (!result.intermediates) result.intermediates.emplace();
  } else {
    result.intermediates.reset();
  }
  result.stats = VisionStats{};
  return Status::ok();
}

Status VisionStages::run_subpixel(ImageView<const std::uint16_t> sixteenths, VisionResult& result,
                                  KeepIntermediates keep, const StageObserver& observer) {
  STEREOMAP_RETURN_IF_ERROR(start(sixteenths.height(), result, keep));
  auto notify = [&](VisionStage stage, StageEvent event) {
    if (observer) observer(stage, event);
  };
  const bool keep_images = keep == KeepIntermediates::kYes;
  result.stats.width = sixteenths.width();
  result.stats.height = sixteenths.height();
  work_bins_.resize(sixteenths.width(), sixteenths.height());
  const bool floor_first = floor_ && bins_->mode() != BinMode::kLevels;
  ImageView<const std::uint16_t> values = sixteenths;
  if (floor_first) {
    copy_into(sixteenths, work_fine_);
    values = work_fine_.view();
  }
  if (!floor_first || keep_images) bins_->quantize(sixteenths, work_bins_.view());
  if (keep_images) levels_of_bins(*bins_, work_bins_, result.intermediates->input);

  if (floor_) {
    notify(VisionStage::kFloor, StageEvent::kBegin);
    if (floor_first) {
      result.stats.floor =
          remove_floor(*floor_, bins_plan_.floor_thresholds, work_fine_.view());
      bins_->quantize(work_fine_.view(), work_bins_.view());
    } else {
      result.stats.floor = remove_floor(*floor_, bins_plan_.floor_thresholds, work_bins_.view());
    }
    notify(VisionStage::kFloor, StageEvent::kEnd);
  }
  if (keep_images) levels_of_bins(*bins_, work_bins_, result.intermediates->after_floor);

  notify(VisionStage::kSpikes, StageEvent::kBegin);
  result.stats.spikes = smooth_spikes(options_.spikes, work_bins_.view());
  notify(VisionStage::kSpikes, StageEvent::kEnd);
  if (keep_images) levels_of_bins(*bins_, work_bins_, result.intermediates->after_spikes);

  notify(VisionStage::kMeld, StageEvent::kBegin);
  result.stats.meld = meld_and_mask(bins_plan_.meld, work_bins_.view());
  notify(VisionStage::kMeld, StageEvent::kEnd);
  if (keep_images) levels_of_bins(*bins_, work_bins_, result.intermediates->after_meld);

  notify(VisionStage::kLabels, StageEvent::kBegin);
  result.stats.labels =
      label_objects(bins_plan_.labels, ImageView<const std::uint16_t>(work_bins_.view()),
                    values, result.labelling);
  notify(VisionStage::kLabels, StageEvent::kEnd);

  notify(VisionStage::kPlanes, StageEvent::kBegin);
  result.stats.planes = fit_subpixel_planes(options_.planes, result.labelling, result.planes);
  notify(VisionStage::kPlanes, StageEvent::kEnd);
  return Status::ok();
}

Status VisionStages::run(ConstDisparityView disparity, VisionResult& result,
                         KeepIntermediates keep, const StageObserver& observer) {
  STEREOMAP_RETURN_IF_ERROR(start(disparity.height(), result, keep));
  auto notify = [&](VisionStage stage, StageEvent event) {
    if (observer) observer(stage, event);
  };
  const bool keep_images = keep == KeepIntermediates::kYes;
  if (keep_images) copy_into(disparity, result.intermediates->input);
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
  result.stats.meld = meld_and_mask(levels_plan_.meld, work_.view());
  notify(VisionStage::kMeld, StageEvent::kEnd);
  if (keep_images) result.intermediates->after_meld = work_;

  notify(VisionStage::kLabels, StageEvent::kBegin);
  result.stats.labels = label_objects(levels_plan_.labels, work_.view(), result.labelling);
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
