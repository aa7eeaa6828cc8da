#include "stereomap/pipeline/runner.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <thread>

#include "stereomap/core/files.h"
#include "stereomap/core/progress.h"
#include "stereomap/pipeline/read_ahead.h"

namespace stereomap::pipeline {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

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

// --realtime: holds each frame until its time in the input has come, counted from the first.
class Pacer {
 public:
  Pacer(bool enabled, Clock::time_point start, const std::atomic<bool>* stop)
      : enabled_(enabled), start_(start), stop_(stop) {}

  void wait_for(const io::StereoFrame& frame) {
    if (!enabled_ || frame.time_s < 0) return;
    if (first_time_ < 0) first_time_ = frame.time_s;
    const auto due = start_ + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(frame.time_s - first_time_));
    // In short steps, so that a stop (or a jump in the input's clock) is not slept through.
    while (Clock::now() < due && !(stop_ && stop_->load())) {
      std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
    }
  }

 private:
  bool enabled_;
  Clock::time_point start_;
  const std::atomic<bool>* stop_;
  double first_time_ = -1.0;  // the first frame's time_s (>= 0) once seen
};

// The run's outputs in the order they see each frame (sinks.h says why this order); `cd` and
// `sonar` are also kept by type for RunSummary's figures.
struct Sinks {
  std::vector<std::unique_ptr<FrameSink>> owned;
  std::vector<FrameSink*> all;
  CdSink* cd = nullptr;
  SonarSink* sonar = nullptr;

  void add(std::unique_ptr<FrameSink> sink) {
    all.push_back(sink.get());
    owned.push_back(std::move(sink));
  }
  bool wants_intermediates(long index) const {
    return std::any_of(all.begin(), all.end(),
                       [index](const FrameSink* s) { return s->wants_intermediates(index); });
  }
  Status checkpoint(const RunProgress& progress) const {
    for (FrameSink* s : all) STEREOMAP_RETURN_IF_ERROR(s->checkpoint(progress));
    return Status::ok();
  }
};

Expected<Sinks> make_sinks(const Pipeline& pipeline, const RunOptions& options,
                           StageTimings& timings) {
  const PipelineConfig& config = pipeline.config();
  Sinks sinks;
  auto cd = CdSink::create(options.outdir / "map.cd", config);
  if (!cd) return cd.status();
  sinks.cd = cd->get();
  sinks.add(std::move(*cd));
  auto sonar = std::make_unique<SonarSink>(options.outdir, config, options.sonar_ring, timings);
  sinks.sonar = sonar.get();
  sinks.add(std::move(sonar));
  sinks.add(std::make_unique<MapSink>(options.outdir, sinks.sonar));
  if (options.debug_dir) {
    sinks.add(std::make_unique<DebugImageSink>(*options.debug_dir, options.debug_frames,
                                               config.matcher.max_disparity));
  }
  if (config.thumbnails_every_frames > 0) {
    auto t = ThumbnailWriter::create(options.outdir, config.thumbnails_every_frames,
                                     config.matcher.max_disparity);
    if (!t) return t.status();
    sinks.add(std::make_unique<ThumbnailSink>(std::move(*t)));
  }
  sinks.all.insert(sinks.all.end(), options.sinks.begin(), options.sinks.end());
  return sinks;
}

// summary.json's own fields; the sinks add theirs after these (docs/formats.md#summaryjson).
nlohmann::json summary_json(const RunSummary& summary, const Pipeline& pipeline,
                            const RunOptions& options) {
  const PipelineConfig& config = pipeline.config();
  nlohmann::json j;
  j["frames"] = summary.frames;
  j["skipped_frames"] = summary.skipped;
  j["interrupted"] = summary.interrupted;
  j["seconds"] = summary.seconds;
  j["fps"] = summary.fps;
  j["objects_per_frame"] = summary.objects_per_frame;
  j["input"] = options.input_name;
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
  return j;
}

}  // namespace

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
  StageTimings timings;
  auto made = make_sinks(pipeline, options, timings);
  if (!made) return made.status();
  Sinks& sinks = *made;

  ReadAheadSource source(std::make_unique<BorrowedSource>(input), options.read_ahead);
  long total = source.size();
  if (options.max_frames >= 0 && (total < 0 || total > options.max_frames)) total = options.max_frames;
  Progress progress("frames", total, stderr, options.progress && isatty(fileno(stderr)) != 0);

  RunSummary summary;
  FrameResult result;
  std::vector<Point2> path;
  const RunProgress so_far{pipeline, path};
  long objects = 0;
  long attempted = 0;
  Status failure;
  const auto start = Clock::now();
  Pacer pacer(options.realtime, start, options.stop);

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
    if (next.has_value() && !next->has_value()) break;  // end of input
    ++attempted;
    Status frame_status = next.has_value() ? Status::ok() : next.status();
    if (frame_status) {
      const io::StereoFrame& frame = **next;
      pacer.wait_for(frame);
      frame_status = pipeline.process(frame, result,
                                      sinks.wants_intermediates(frame.index)
                                          ? vision::KeepIntermediates::kYes
                                          : vision::KeepIntermediates::kNo);
    }
    if (!frame_status) {
      // A bad frame: say which, then skip it or stop.
      const std::string msg =
          "frame " + std::to_string(attempted - 1) + ": " + frame_status.message();
      if (options.bad_frames == BadFramePolicy::kStop) {
        failure = Status::error(msg);
        break;
      }
      ++summary.skipped;
      progress.finish();
      if (options.on_warning) options.on_warning(msg);
      continue;
    }

    double total_ms = 0;
    for (const auto& [stage, ms] : result.stage_ms) {
      timings.add(stage, ms);
      total_ms += ms;
    }
    timings.add("frame", total_ms);
    path.push_back({result.robot.x_mm, result.robot.y_mm});
    objects += static_cast<long>(result.vision.planes.size());
    const io::CdFrame cd_frame =
        io::make_cd_frame(result.robot, result.projected.segments, result.cells,
                          config.overlay ? &pipeline.occupancy() : nullptr, config.grid);
    const MappedFrame mapped{summary.frames, **next, result, cd_frame,
                             config.overlay ? &result.cells.misses : nullptr};
    ++summary.frames;
    for (FrameSink* sink : sinks.all) {
      Status st = sink->frame(mapped);
      if (st) continue;
      if (sink->on_failure() == FrameSink::OnFailure::kAbort) return st;
      failure = std::move(st);
      break;
    }
    if (!failure) break;
    if (summary.frames % config.checkpoint_every_frames == 0) {
      STEREOMAP_RETURN_IF_ERROR(sinks.checkpoint(so_far));
    }
    progress.update(attempted, std::to_string(result.vision.planes.size()) + " objects");
  }
  progress.finish();
  summary.reader_left_running = !source.stop_reading(ReadAheadSource::kLeaveAfter);
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  summary.fps = summary.seconds > 0 ? static_cast<double>(summary.frames) / summary.seconds : 0.0;
  summary.bytes_per_frame = sinks.cd->bytes_per_frame();
  summary.objects_per_frame =
      summary.frames ? static_cast<double>(objects) / static_cast<double>(summary.frames) : 0.0;
  summary.sonar = sinks.sonar->grid() != nullptr;
  summary.stages = timings.summarize();
  for (FrameSink* sink : sinks.all) STEREOMAP_RETURN_IF_ERROR(sink->finish());
  STEREOMAP_RETURN_IF_ERROR(sinks.checkpoint(so_far));

  nlohmann::json j = summary_json(summary, pipeline, options);
  for (FrameSink* sink : sinks.all) sink->summarize(j);
  summary.json = j;
  STEREOMAP_RETURN_IF_ERROR(
      write_file_atomically(options.outdir / "summary.json", j.dump(2) + "\n"));
  if (!failure) return failure;
  return summary;
}

}  // namespace stereomap::pipeline
