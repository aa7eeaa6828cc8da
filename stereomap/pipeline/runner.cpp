#include "stereomap/pipeline/runner.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <thread>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/files.h"
#include "stereomap/core/progress.h"
#include "stereomap/io/images.h"
#include "stereomap/io/map_export.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/io/sonar_data.h"
#include "stereomap/mapping/sonar.h"
#include "stereomap/pipeline/read_ahead.h"
#include "stereomap/pipeline/thumbnails.h"
#include "stereomap/vision/debug_images.h"

namespace stereomap::pipeline {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// What map.pgm spans: every detected (and, with the overlay, observed) cell and the path.
mapping::CellBox map_box(const Pipeline& p, const std::vector<Point2>& path) {
  mapping::CellBox box = p.detections().bounds();
  if (p.config().overlay) box = box.united(p.occupancy().bounds());
  for (const Point2& pt : path) box.extend(p.config().grid.cell_of(pt));
  return box;
}

// The whole-run outputs, rewritten at checkpoints: each file atomically, so a reader (or a
// kill) never sees half of one.
class MapWriter {
 public:
  MapWriter(const Pipeline& p, fs::path outdir) : p_(p), outdir_(std::move(outdir)) {}

  Status write(const std::vector<Point2>& path, const mapping::SonarGrid* sonar) const {
    const auto& occ = p_.occupancy();
    const auto& det = p_.detections();
    const mapping::CellBox box = map_box(p_, path);
    if (box.empty()) return Status::ok();
    STEREOMAP_RETURN_IF_ERROR(mapping::check_map_span(
        box.united(sonar != nullptr ? sonar->bounds() : mapping::CellBox{}),
        mapping::kExportBytesPerCell, (outdir_ / "map.pgm").string()));
    STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(outdir_ / "map", map_of_run(p_, path)));
    STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(outdir_ / "detections",
                                                io::detections_to_ros_map(det, box)));
    if (sonar != nullptr && !sonar->bounds().empty()) {
      STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(
          outdir_ / "sonar", io::sonar_to_ros_map(*sonar, sonar->bounds().united(box))));
    }
    io::MapPicture picture;
    picture.overlay = p_.config().overlay ? &occ : nullptr;
    picture.detections = &det;
    picture.robot_paths = {path};
    return io::write_map_png(outdir_ / "map.png", picture, p_.config().grid.resolution_mm);
  }

 private:
  const Pipeline& p_;
  fs::path outdir_;
};

Status copy_ground_truth(const fs::path& gt, const fs::path& outdir) {
  std::error_code ec;
  fs::create_directories(outdir / "gt", ec);
  if (ec) return Status::error((outdir / "gt").string() + ": cannot create: " + ec.message());
  for (const char* name : {"map.pgm", "map.yaml", "visible.pgm", "visible.yaml", "doorways.csv"}) {
    if (!fs::exists(gt / name, ec)) continue;
    auto bytes = read_file(gt / name);
    if (!bytes) return bytes.status();
    STEREOMAP_RETURN_IF_ERROR(write_file_atomically(outdir / "gt" / name, *bytes));
  }
  return Status::ok();
}

Status write_debug_images(const fs::path& dir, long index, const FrameResult& r,
                          int max_disparity, const io::StereoFrame& frame) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::error(dir.string() + ": cannot create: " + ec.message());
  char prefix[32];
  std::snprintf(prefix, sizeof prefix, "%06ld_", index);
  STEREOMAP_RETURN_IF_ERROR(io::write_image(dir / (std::string(prefix) + "left.png"), frame.left));
  for (const auto& img : vision::render_debug_images(r.vision, max_disparity)) {
    STEREOMAP_RETURN_IF_ERROR(
        io::write_image(dir / (std::string(prefix) + img.name + ".png"), img.image));
  }
  return Status::ok();
}

// The runner reads a source it does not own through the read-ahead thread.
class BorrowedSource final : public io::FrameSource {
 public:
  explicit BorrowedSource(io::FrameSource& source) : source_(source) {}
  Expected<std::optional<io::StereoFrame>> next() override { return source_.next(); }
  [[nodiscard]] long size() const override { return source_.size(); }
  [[nodiscard]] double rate_hz() const override { return source_.rate_hz(); }

 private:
  io::FrameSource& source_;
};

}  // namespace

io::RosMap map_of_run(const Pipeline& p, const std::vector<Point2>& path) {
  const mapping::CellBox box = map_box(p, path);
  if (box.empty()) return {};
  // The overlay when there is one; without it the detections, as the thesis drew.
  return p.config().overlay ? io::occupancy_to_ros_map(p.occupancy(), box)
                            : io::detections_to_ros_map(p.detections(), box);
}

Expected<RunSummary> run(Pipeline& pipeline, io::FrameSource& input, const RunOptions& options) {
  std::error_code ec;
  fs::create_directories(options.outdir, ec);
  if (ec || !fs::is_directory(options.outdir, ec)) {
    return Status::error(options.outdir.string() + ": cannot create the output folder");
  }
  if (options.ground_truth) {
    STEREOMAP_RETURN_IF_ERROR(copy_ground_truth(*options.ground_truth, options.outdir));
  }
  const PipelineConfig& config = pipeline.config();
  auto cd = io::PlaneDataWriter::create(options.outdir / "map.cd", config.grid.resolution_mm);
  if (!cd) return cd.status();
  std::optional<io::SonarDataWriter> sd;
  std::optional<mapping::SonarGrid> sonar;
  const MapWriter maps(pipeline, options.outdir);
  std::optional<ThumbnailWriter> thumbnails;
  if (config.thumbnails_every_frames > 0) {
    auto t = ThumbnailWriter::create(options.outdir, config.thumbnails_every_frames,
                                     config.matcher.max_disparity);
    if (!t) return t.status();
    thumbnails.emplace(std::move(*t));
  }

  ReadAheadSource source(std::make_unique<BorrowedSource>(input), options.read_ahead);
  long total = source.size();
  if (options.max_frames >= 0 && (total < 0 || total > options.max_frames)) total = options.max_frames;
  Progress progress("frames", total, stderr, options.progress && isatty(fileno(stderr)) != 0);

  RunSummary summary;
  StageTimings timings;
  FrameResult result;
  std::vector<Point2> path;
  long objects = 0;
  long attempted = 0;
  Status failure;
  const auto start = Clock::now();
  std::optional<double> first_time;

  // map.cd is fsync()ed before the maps, so that no checkpoint on disk shows frames that
  // map.cd could lose (and a disk that is full reports map.cd first, the file it filled).
  auto checkpoint = [&]() -> Status {
    if (config.cd_sync_every_frames == 0 && !cd->closed()) STEREOMAP_RETURN_IF_ERROR(cd->sync());
    STEREOMAP_RETURN_IF_ERROR(maps.write(path, sonar ? &*sonar : nullptr));
    return options.on_checkpoint ? options.on_checkpoint(path) : Status::ok();
  };

  while (options.max_frames < 0 || attempted < options.max_frames) {
    if (options.stop && options.stop->load()) {
      summary.interrupted = true;
      break;
    }
    // Waits for the frame, but not past a stop: the read may be stuck (a hung mount, a camera).
    auto waited = source.next_unless(options.stop, options.on_idle);
    if (!waited) {
      summary.interrupted = true;
      break;
    }
    auto next = std::move(*waited);
    ++attempted;
    if (next.has_value() && !next->has_value()) {
      --attempted;
      break;  // end of input
    }
    Status frame_status = next.has_value() ? Status::ok() : next.status();
    if (frame_status) {
      const io::StereoFrame& frame = **next;
      if (options.realtime && frame.time_s >= 0) {
        if (!first_time) first_time = frame.time_s;
        const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(frame.time_s - *first_time));
        // In short steps, so that a stop (or a jump in the input's clock) is not slept through.
        while (Clock::now() < due && !(options.stop && options.stop->load())) {
          std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
        }
      }
      const bool debug = options.debug_dir && options.debug_frames.count(frame.index);
      frame_status = pipeline.process(
          frame, result, debug ? vision::KeepIntermediates::kYes : vision::KeepIntermediates::kNo);
      if (frame_status) {
        const io::CdFrame cd_frame =
            io::make_cd_frame(result.robot, result.projected.segments, result.cells,
                              config.overlay ? &pipeline.occupancy() : nullptr, config.grid);
        // map.cd first: what is flushed there is what a crash keeps. With the overlay, the
        // frame's misses follow as its #free line, so that the viewer can replay the overlay.
        Status st = cd->write(cd_frame, config.overlay ? &result.cells.misses : nullptr);
        if (!st) return st;
        if (!frame.sonar_mm.empty()) {
          if (!sonar) {
            const auto ring =
                options.sonar_ring.empty() ? mapping::p2at8_sonar_ring() : options.sonar_ring;
            auto grid = mapping::SonarGrid::create(config.grid, config.sonar, ring);
            if (!grid) return grid.status();
            sonar.emplace(std::move(*grid));
            auto w = io::SonarDataWriter::create(options.outdir / "sonar.sd", ring);
            if (!w) return w.status();
            sd.emplace(std::move(*w));
          }
          STEREOMAP_RETURN_IF_ERROR(sd->write({frame.index, result.robot, frame.sonar_mm}));
          auto t = Clock::now();
          auto up = sonar->update(result.robot, frame.sonar_mm);
          if (!up) return up.status().with_context(frame.name);
          timings.add("sonar", std::chrono::duration<double, std::milli>(Clock::now() - t).count());
        }
        double total_ms = 0;
        for (const auto& [stage, ms] : result.stage_ms) {
          timings.add(stage, ms);
          total_ms += ms;
        }
        timings.add("frame", total_ms);
        path.push_back({result.robot.x_mm, result.robot.y_mm});
        objects += static_cast<long>(result.vision.planes.size());
        ++summary.frames;
        if (debug) {
          STEREOMAP_RETURN_IF_ERROR(write_debug_images(*options.debug_dir, frame.index, result,
                                                       config.matcher.max_disparity, frame));
        }
        if (thumbnails) {
          // Named by the frame's number in map.cd, which the viewer's slider counts.
          failure = thumbnails->write(summary.frames - 1, as_view<std::uint8_t>(frame.left),
                                      result.disparity.view());
          // Stop, but as a stop does: map.cd, the maps and summary.json keep every frame so far.
          if (!failure) break;
        }
        if (options.on_frame) options.on_frame(frame, result, cd_frame);
        if (config.cd_sync_every_frames > 0 && summary.frames % config.cd_sync_every_frames == 0) {
          STEREOMAP_RETURN_IF_ERROR(cd->sync());
        }
        if (summary.frames % config.checkpoint_every_frames == 0) {
          STEREOMAP_RETURN_IF_ERROR(checkpoint());
        }
        progress.update(attempted, std::to_string(result.vision.planes.size()) + " objects");
        continue;
      }
    }
    // A bad frame: say which, then skip it or stop.
    const std::string msg = "frame " + std::to_string(attempted - 1) + ": " + frame_status.message();
    if (options.bad_frames == BadFramePolicy::kStop) {
      failure = Status::error(msg);
      break;
    }
    ++summary.skipped;
    progress.finish();
    if (options.on_warning) options.on_warning(msg);
  }
  progress.finish();
  summary.reader_left_running = !source.stop_reading(ReadAheadSource::kLeaveAfter);
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  summary.fps = summary.seconds > 0 ? static_cast<double>(summary.frames) / summary.seconds : 0.0;
  summary.bytes_per_frame = cd->bytes_per_frame();
  summary.objects_per_frame =
      summary.frames ? static_cast<double>(objects) / static_cast<double>(summary.frames) : 0.0;
  summary.sonar = sonar.has_value();
  summary.stages = timings.summarize();
  STEREOMAP_RETURN_IF_ERROR(cd->close());
  if (sd) STEREOMAP_RETURN_IF_ERROR(sd->close());
  STEREOMAP_RETURN_IF_ERROR(checkpoint());

  nlohmann::json j;
  j["frames"] = summary.frames;
  j["skipped_frames"] = summary.skipped;
  j["interrupted"] = summary.interrupted;
  j["seconds"] = summary.seconds;
  j["fps"] = summary.fps;
  j["bytes_per_frame"] = summary.bytes_per_frame;
  if (config.overlay && summary.frames > 0) {
    j["free_line_bytes_per_frame"] =
        static_cast<double>(cd->free_line_bytes()) / static_cast<double>(summary.frames);
  }
  j["objects_per_frame"] = summary.objects_per_frame;
  j["input"] = options.input_name;
  j["sonar"] = summary.sonar;
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& [name, t] : summary.stages) {
    stages[name] = {{"mean_ms", t.mean_ms}, {"p50_ms", t.p50_ms}, {"p99_ms", t.p99_ms}};
  }
  j["stages"] = stages;
  j["settings"] = to_json(config, pipeline.mount());
  j["rig"] = rig_json(pipeline.rig());
  // What the default preset derived from the rig (RangeWindow), with why: the values themselves
  // are in settings, from which they read back as set explicitly.
  j["derived"] = config.window.derived;
  j["fov"] = to_json(field_of_view(config, pipeline.rig(), pipeline.mount()));
  if (thumbnails) j["thumbnails"] = thumbnails->json();
  if (options.on_summary) options.on_summary(j);
  summary.json = j;
  STEREOMAP_RETURN_IF_ERROR(
      write_file_atomically(options.outdir / "summary.json", j.dump(2) + "\n"));
  if (!failure) return failure;
  return summary;
}

}  // namespace stereomap::pipeline
