#pragma once
// What `stereomap run` writes, one sink per output (docs/architecture.md, "The runner"). The
// frame loop (runner.cpp) maps a frame and hands it to every sink in turn; every
// checkpoint_every_frames frames, and once at the end after finish(), it asks each to bring its
// files up to date; summary.json, written last, gets each sink's figures. A sink writes only
// its own files and knows nothing of the others except what it is given.
//
// Order matters and is the runner's: map.cd first (what a crash keeps), then sonar, debug
// images, thumbnails, and the caller's hooks (the live viewer, the ROS node), which see a frame
// only once map.cd holds it.

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/io/frame_source.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/io/sonar_data.h"
#include "stereomap/mapping/sonar.h"
#include "stereomap/pipeline/pipeline.h"
#include "stereomap/pipeline/thumbnails.h"
#include "stereomap/pipeline/timing.h"

namespace stereomap::pipeline {

/// A frame the pipeline has mapped, as the sinks see it (valid during the call).
struct MappedFrame {
  long number = 0;                  ///< its number in map.cd: 0, 1, … (skipped frames not counted)
  const io::StereoFrame& frame;
  const FrameResult& result;
  const io::CdFrame& cd;            ///< the records map.cd gets
  /// The misses map.cd's #free line gets (with the overlay; else null): what a reader needs to
  /// replay the overlay (io::format_cd_frame gives the frame's text from cd and these).
  const std::vector<mapping::CellIndex>* free_cells = nullptr;
};

/// The run so far, at a checkpoint.
struct RunProgress {
  const Pipeline& pipeline;
  const std::vector<Point2>& path;  ///< the robot's positions, one per mapped frame
};

class FrameSink {
 public:
  /// What a failure of the sink does to the run.
  enum class OnFailure {
    kAbort,    ///< the run returns the error at once (a file that must not lose frames failed)
    kStopRun,  ///< the run stops as a stop does (every sink finishes, summary.json is written),
               ///< then returns the error
  };

  virtual ~FrameSink() = default;
  /// Whether the frame at `index` (in the input) must keep the vision stages' intermediate
  /// images; asked before the frame is mapped.
  [[nodiscard]] virtual bool wants_intermediates(long /*index*/) const { return false; }
  /// After each mapped frame.
  virtual Status frame(const MappedFrame& frame) = 0;
  /// Every checkpoint_every_frames frames, and once more after finish().
  virtual Status checkpoint(const RunProgress& /*progress*/) { return Status::ok(); }
  /// After the last frame: closes the sink's files. Called once, before the last checkpoint.
  virtual Status finish() { return Status::ok(); }
  /// Adds the sink's figures to summary.json, in sink order after the runner's own.
  virtual void summarize(nlohmann::json& /*summary*/) {}
  [[nodiscard]] virtual OnFailure on_failure() const { return OnFailure::kAbort; }
};

/// map.cd: each frame's records (and, with the overlay, its #free line) appended and flushed,
/// fsync()ed as config.cd_sync_every_frames says; summary.json's bytes_per_frame and
/// free_line_bytes_per_frame.
class CdSink final : public FrameSink {
 public:
  static Expected<std::unique_ptr<CdSink>> create(const std::filesystem::path& file,
                                                  const PipelineConfig& config);
  Status frame(const MappedFrame& frame) override;
  Status checkpoint(const RunProgress& progress) override;
  Status finish() override;
  void summarize(nlohmann::json& summary) override;
  [[nodiscard]] double bytes_per_frame() const { return writer_.bytes_per_frame(); }

 private:
  CdSink(io::PlaneDataWriter writer, const PipelineConfig& config)
      : writer_(std::move(writer)), overlay_(config.overlay),
        sync_every_frames_(config.cd_sync_every_frames) {}
  io::PlaneDataWriter writer_;
  bool overlay_;  // for summary.json's free_line_bytes_per_frame
  int sync_every_frames_;
};

/// sonar.sd and the sonar certainty grid, from the first frame that has sonar readings (an
/// input without sonar writes nothing); the update's time is the stage "sonar".
class SonarSink final : public FrameSink {
 public:
  /// `ring` empty: the Pioneer P2-AT8's.
  SonarSink(std::filesystem::path outdir, const PipelineConfig& config,
            std::vector<mapping::SonarSensor> ring, StageTimings& timings);
  Status frame(const MappedFrame& frame) override;
  Status finish() override;
  void summarize(nlohmann::json& summary) override;
  /// The grid, once a frame had sonar; else null.
  [[nodiscard]] const mapping::SonarGrid* grid() const { return grid_ ? &*grid_ : nullptr; }

 private:
  std::filesystem::path outdir_;
  mapping::GridGeometry geometry_;
  mapping::SonarOptions options_;
  std::vector<mapping::SonarSensor> ring_;
  StageTimings& timings_;
  std::optional<mapping::SonarGrid> grid_;
  std::optional<io::SonarDataWriter> writer_;
};

/// The map that map.pgm holds after the frames `pipeline` has mapped along `path`: the overlay
/// (or, without it, the detections) over every cell seen and the path; empty before anything.
io::RosMap map_of_run(const Pipeline& pipeline, const std::vector<Point2>& path);

/// The whole-run maps (map, detections and sonar as ROS maps, map.png), rewritten at each
/// checkpoint, every file atomically, so that a reader or a kill never sees half of one.
class MapSink final : public FrameSink {
 public:
  /// `sonar` (may be null) gives the sonar grid to write beside the maps.
  MapSink(std::filesystem::path outdir, const SonarSink* sonar)
      : outdir_(std::move(outdir)), sonar_(sonar) {}
  Status frame(const MappedFrame&) override { return Status::ok(); }
  Status checkpoint(const RunProgress& progress) override;

 private:
  std::filesystem::path outdir_;
  const SonarSink* sonar_;
};

/// `run --debug`: the left image and every stage's picture of the chosen frames, as
/// DIR/NNNNNN_<stage>.png.
class DebugImageSink final : public FrameSink {
 public:
  DebugImageSink(std::filesystem::path dir, std::set<long> frames, int max_disparity)
      : dir_(std::move(dir)), frames_(std::move(frames)), max_disparity_(max_disparity) {}
  [[nodiscard]] bool wants_intermediates(long index) const override {
    return frames_.count(index) != 0;
  }
  Status frame(const MappedFrame& frame) override;

 private:
  std::filesystem::path dir_;
  std::set<long> frames_;
  int max_disparity_;
};

/// `run --save-thumbnails`: a failure (a full disk) stops the run as a stop does, so that
/// map.cd, the maps and summary.json keep every frame so far.
class ThumbnailSink final : public FrameSink {
 public:
  explicit ThumbnailSink(ThumbnailWriter writer) : writer_(std::move(writer)) {}
  Status frame(const MappedFrame& frame) override;
  void summarize(nlohmann::json& summary) override;
  [[nodiscard]] OnFailure on_failure() const override { return OnFailure::kStopRun; }

 private:
  ThumbnailWriter writer_;
};

}  // namespace stereomap::pipeline
