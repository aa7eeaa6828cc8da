#pragma once
// One frame through everything (docs/architecture.md): matcher → vision stages → distance →
// projection → rasterisation → grids. Owns every stage's buffers; reads no files, prints
// nothing, keeps no global state. Stage times are measured here, around the stages.

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "stereomap/core/image.h"
#include "stereomap/io/frame_source.h"
#include "stereomap/mapping/distance.h"
#include "stereomap/mapping/frame_cells.h"
#include "stereomap/mapping/occupancy.h"
#include "stereomap/mapping/projection.h"
#include "stereomap/pipeline/config.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/vision/vision_stages.h"

namespace stereomap::pipeline {

/// What one frame produced. Reused frame after frame (its buffers keep their capacity).
struct FrameResult {
  long index = 0;
  Pose2D robot;                     ///< the pose the frame was mapped from
  Disparity disparity;              ///< the matcher's output in whole levels
  /// Disparity × 16 (0 = none), when the vision stages ran on sub-pixel bins; else empty.
  Image<std::uint16_t> subpixel;
  vision::VisionResult vision;      ///< planes, stage statistics, optional intermediates
  mapping::ProjectedFrame projected;
  mapping::FrameCells cells;
  mapping::GridUpdateStats occupancy_stats;
  /// Milliseconds per stage: match, floor, hss, meld, label, planes, project, rasterize, grid.
  std::map<std::string, double> stage_ms;
};

class Pipeline {
 public:
  /// Validates the config against the camera, derives what its range window leaves to the rig
  /// (derive_for_rig; config() then holds the derived values) and builds every stage.
  static Expected<Pipeline> create(const PipelineConfig& config, const StereoRig& rig,
                                   const Mount& mount);

  /// Maps one frame. `frame.left/right` must be 8-bit gray of the rig's size; without odometry
  /// the robot is taken to be at the origin. Updates the grids. With matcher.kind ground-truth
  /// the disparity is frame.gt_disparity (an error when it is missing). With vision.bins.mode
  /// levels the stages run on whole levels (Matcher::compute, the thesis's way), else on
  /// sub-pixel bins (Matcher::compute_subpixel).
  Status process(const io::StereoFrame& frame, FrameResult& out,
                 vision::KeepIntermediates keep = vision::KeepIntermediates::kNo);

  [[nodiscard]] const PipelineConfig& config() const { return config_; }
  [[nodiscard]] const StereoRig& rig() const { return rig_; }
  [[nodiscard]] const Mount& mount() const { return mount_; }
  [[nodiscard]] const mapping::OccupancyGrid& occupancy() const { return *occupancy_; }
  [[nodiscard]] const mapping::DetectionGrid& detections() const { return *detections_; }
  [[nodiscard]] const mapping::DistanceModel& distance() const { return *distance_; }

 private:
  Pipeline() = default;
  PipelineConfig config_;
  StereoRig rig_;
  Mount mount_;
  std::unique_ptr<stereo::Matcher> matcher_;  // null for ground truth
  std::optional<vision::VisionStages> vision_;
  std::optional<mapping::DistanceModel> distance_;
  std::optional<mapping::Projector> projector_;
  std::optional<mapping::FrameRasterizer> rasterizer_;
  std::optional<mapping::OccupancyGrid> occupancy_;
  std::optional<mapping::DetectionGrid> detections_;
};

/// The distance model a config asks for, with the rig's f·B for the pinhole model.
Expected<mapping::DistanceModel> make_distance_model(const PipelineConfig& config,
                                                     const StereoRig& rig);

}  // namespace stereomap::pipeline
