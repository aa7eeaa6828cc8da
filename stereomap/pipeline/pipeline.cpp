#include "stereomap/pipeline/pipeline.h"

#include <chrono>

#include "stereomap/core/cv_interop.h"

namespace stereomap::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

Expected<mapping::DistanceModel> make_distance_model(const PipelineConfig& config,
                                                     const StereoRig& rig) {
  mapping::DistanceModelOptions d;
  switch (config.distance) {
    case DistanceSource::kPinhole:
      d = mapping::pinhole_distance(rig, config.disparity_offset_px);
      break;
    case DistanceSource::kThesisTable:
      d = mapping::thesis_distance_table();
      break;
    case DistanceSource::kUserTable:
      d.kind = mapping::DistanceModelKind::kTable;
      d.table_mm = config.distance_table_mm;
      break;
  }
  return mapping::DistanceModel::create(d);
}

Expected<Pipeline> Pipeline::create(const PipelineConfig& given, const StereoRig& rig,
                                    const Mount& mount) {
  STEREOMAP_RETURN_IF_ERROR(validate(given));
  const Intrinsics& in = rig.intrinsics;
  if (in.width <= 0 || in.height <= 0 || !(in.fx > 0) || !(rig.baseline_mm > 0)) {
    return Status::error("camera: needs an image size, fx > 0 and baseline_mm > 0 (from "
                         "calib.yaml or the config's camera section)");
  }
  PipelineConfig config = given;
  STEREOMAP_RETURN_IF_ERROR(derive_for_rig(config, rig));
  STEREOMAP_RETURN_IF_ERROR(validate(config));
  if (config.matcher.max_disparity >= in.width) {
    return Status::error("matcher.max_disparity = " + std::to_string(config.matcher.max_disparity) +
                         ": must be below the image width " + std::to_string(in.width));
  }
  Pipeline p;
  p.config_ = config;
  p.rig_ = rig;
  p.mount_ = mount;
  if (config.matcher.kind != stereo::MatcherKind::kGroundTruth) {
    auto matcher = stereo::create_matcher(config.matcher);
    if (!matcher) return matcher.status();
    p.matcher_ = std::move(*matcher);
  }
  std::optional<vision::FloorGeometry> floor;
  if (config.vision.floor.mode != vision::FloorMode::kOff) floor = vision::FloorGeometry{rig, mount};
  vision::VisionInput vision_input;
  vision_input.max_disparity = config.matcher.max_disparity;
  vision_input.camera = {in.fx * rig.baseline_mm, config.disparity_offset_px};
  auto vs = vision::VisionStages::create(config.vision, floor, vision_input);
  if (!vs) return vs.status();
  p.vision_.emplace(std::move(*vs));
  auto distance = make_distance_model(config, rig);
  if (!distance) return distance.status();
  p.distance_.emplace(std::move(*distance));
  auto projector = mapping::Projector::create(config.projection, rig, mount);
  if (!projector) return projector.status();
  p.projector_.emplace(std::move(*projector));
  mapping::RasterOptions raster;
  raster.max_range_mm = std::max(20000.0, 2 * config.projection.max_range_mm);
  auto rasterizer = mapping::FrameRasterizer::create(config.grid, raster);
  if (!rasterizer) return rasterizer.status();
  p.rasterizer_.emplace(std::move(*rasterizer));
  auto occupancy = mapping::OccupancyGrid::create(config.grid, config.occupancy);
  if (!occupancy) return occupancy.status();
  p.occupancy_.emplace(std::move(*occupancy));
  auto detections = mapping::DetectionGrid::create(config.grid);
  if (!detections) return detections.status();
  p.detections_.emplace(std::move(*detections));
  return p;
}

Status Pipeline::process(const io::StereoFrame& frame, FrameResult& out,
                         vision::KeepIntermediates keep) {
  const Intrinsics& in = rig_.intrinsics;
  if (frame.left.cols != in.width || frame.left.rows != in.height ||
      frame.right.size() != frame.left.size()) {
    return Status::error(frame.name + ": images are " + std::to_string(frame.left.cols) + "x" +
                         std::to_string(frame.left.rows) + " and " +
                         std::to_string(frame.right.cols) + "x" +
                         std::to_string(frame.right.rows) + "; the camera is " +
                         std::to_string(in.width) + "x" + std::to_string(in.height));
  }
  out.index = frame.index;
  out.robot = frame.odometry.value_or(Pose2D{});
  out.stage_ms.clear();

  auto t = Clock::now();
  if (out.disparity.width() != in.width || out.disparity.height() != in.height) {
    out.disparity = Disparity(in.width, in.height);
  }
  const bool subpixel = config_.vision.bins.mode != vision::BinMode::kLevels;
  const int max_disparity = config_.matcher.max_disparity;
  if (subpixel || !matcher_) {
    if (out.subpixel.width() != in.width || out.subpixel.height() != in.height) {
      out.subpixel = Image<std::uint16_t>(in.width, in.height);
    }
    if (matcher_) {
      STEREOMAP_RETURN_IF_ERROR(matcher_->compute_subpixel(as_view<std::uint8_t>(frame.left),
                                                           as_view<std::uint8_t>(frame.right),
                                                           out.subpixel.view())
                                    .with_context(frame.name));
    } else {
      if (frame.gt_disparity.empty()) {
        return Status::error(frame.name + ": no ground-truth disparity for --matcher ground-truth");
      }
      STEREOMAP_RETURN_IF_ERROR(
          stereo::ground_truth_sixteenths(frame.gt_disparity, max_disparity, out.subpixel.view())
              .with_context(frame.name));
    }
    stereo::sixteenths_to_levels(out.subpixel.view(), max_disparity, out.disparity.view());
  } else {
    out.subpixel = {};
    STEREOMAP_RETURN_IF_ERROR(matcher_->compute(as_view<std::uint8_t>(frame.left),
                                                as_view<std::uint8_t>(frame.right),
                                                out.disparity.view())
                                  .with_context(frame.name));
  }
  out.stage_ms["match"] = ms_since(t);

  Clock::time_point stage_start;
  auto observer = [&](vision::VisionStage stage, vision::StageEvent event) {
    if (event == vision::StageEvent::kBegin) {
      stage_start = Clock::now();
    } else {
      out.stage_ms[std::string(vision::stage_name(stage))] = ms_since(stage_start);
    }
  };
  if (subpixel) {
    STEREOMAP_RETURN_IF_ERROR(vision_->run_subpixel(
        ImageView<const std::uint16_t>(out.subpixel.view()), out.vision, keep, observer));
  } else {
    STEREOMAP_RETURN_IF_ERROR(vision_->run(out.disparity.view(), out.vision, keep, observer));
  }

  t = Clock::now();
  STEREOMAP_RETURN_IF_ERROR(
      projector_->project(out.vision.planes, *distance_, out.robot, out.projected)
          .with_context(frame.name));
  out.stage_ms["project"] = ms_since(t);

  t = Clock::now();
  rasterizer_->rasterize(out.projected, out.cells);
  out.stage_ms["rasterize"] = ms_since(t);

  t = Clock::now();
  detections_->update(out.cells);
  if (config_.overlay) out.occupancy_stats = occupancy_->update(out.cells);
  out.stage_ms["grid"] = ms_since(t);
  return Status::ok();
}

}  // namespace stereomap::pipeline
