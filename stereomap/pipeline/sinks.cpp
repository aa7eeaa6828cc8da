#include "stereomap/pipeline/sinks.h"

#include <chrono>
#include <cstdio>
#include <string>

#include "stereomap/core/cv_interop.h"
#include "stereomap/io/images.h"
#include "stereomap/io/map_export.h"
#include "stereomap/vision/debug_images.h"

namespace stereomap::pipeline {

namespace fs = std::filesystem;

namespace {

// What map.pgm spans: every detected (and, with the overlay, observed) cell and the path.
mapping::CellBox map_box(const Pipeline& p, const std::vector<Point2>& path) {
  mapping::CellBox box = p.detections().bounds();
  if (p.config().overlay) box = box.united(p.occupancy().bounds());
  for (const Point2& pt : path) box.extend(p.config().grid.cell_of(pt));
  return box;
}

// map.pgm's map over `box` (not empty): the overlay when there is one; without it the
// detections, as the thesis drew.
io::RosMap map_in(const Pipeline& p, const mapping::CellBox& box) {
  return p.config().overlay ? io::occupancy_to_ros_map(p.occupancy(), box)
                            : io::detections_to_ros_map(p.detections(), box);
}

}  // namespace

io::RosMap map_of_run(const Pipeline& p, const std::vector<Point2>& path) {
  const mapping::CellBox box = map_box(p, path);
  return box.empty() ? io::RosMap{} : map_in(p, box);
}

// --- map.cd

Expected<std::unique_ptr<CdSink>> CdSink::create(const fs::path& file,
                                                 const PipelineConfig& config) {
  auto writer = io::PlaneDataWriter::create(file, config.grid.resolution_mm);
  if (!writer) return writer.status();
  return std::unique_ptr<CdSink>(new CdSink(std::move(*writer), config));
}

Status CdSink::frame(const MappedFrame& f) {
  // With the overlay, the frame's misses follow its records as its #free line, so that the
  // viewer can replay the overlay.
  STEREOMAP_RETURN_IF_ERROR(writer_.write(f.cd, f.free_cells));
  if (sync_every_frames_ > 0 && (f.number + 1) % sync_every_frames_ == 0) return writer_.sync();
  return Status::ok();
}

// map.cd is fsync()ed before the maps are written (the sinks after it), so that no checkpoint
// on disk shows frames that map.cd could lose, and a full disk reports map.cd, the file it
// filled, first.
Status CdSink::checkpoint(const RunProgress&) {
  if (sync_every_frames_ == 0 && !writer_.closed()) return writer_.sync();
  return Status::ok();
}

Status CdSink::finish() { return writer_.close(); }

void CdSink::summarize(nlohmann::json& j) {
  j["bytes_per_frame"] = writer_.bytes_per_frame();
  if (overlay_ && writer_.frames() > 0) {
    j["free_line_bytes_per_frame"] =
        static_cast<double>(writer_.free_line_bytes()) / static_cast<double>(writer_.frames());
  }
}

// --- sonar

SonarSink::SonarSink(fs::path outdir, const PipelineConfig& config,
                     std::vector<mapping::SonarSensor> ring, StageTimings& timings)
    : outdir_(std::move(outdir)), geometry_(config.grid), options_(config.sonar),
      ring_(ring.empty() ? mapping::p2at8_sonar_ring() : std::move(ring)), timings_(timings) {}

Status SonarSink::frame(const MappedFrame& f) {
  if (f.frame.sonar_mm.empty()) return Status::ok();
  if (!grid_) {
    auto grid = mapping::SonarGrid::create(geometry_, options_, ring_);
    if (!grid) return grid.status();
    grid_.emplace(std::move(*grid));
    auto writer = io::SonarDataWriter::create(outdir_ / "sonar.sd", ring_);
    if (!writer) return writer.status();
    writer_.emplace(std::move(*writer));
  }
  STEREOMAP_RETURN_IF_ERROR(writer_->write({f.frame.index, f.result.robot, f.frame.sonar_mm}));
  const auto start = std::chrono::steady_clock::now();
  auto updated = grid_->update(f.result.robot, f.frame.sonar_mm);
  if (!updated) return updated.status().with_context(f.frame.name);
  timings_.add("sonar", std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - start).count());
  return Status::ok();
}

Status SonarSink::finish() { return writer_ ? writer_->close() : Status::ok(); }

void SonarSink::summarize(nlohmann::json& j) { j["sonar"] = grid_.has_value(); }

// --- the whole-run maps

Status MapSink::checkpoint(const RunProgress& progress) {
  const Pipeline& p = progress.pipeline;
  const mapping::SonarGrid* sonar = sonar_ != nullptr ? sonar_->grid() : nullptr;
  const mapping::CellBox box = map_box(p, progress.path);
  if (box.empty()) return Status::ok();
  STEREOMAP_RETURN_IF_ERROR(mapping::check_map_span(
      box.united(sonar != nullptr ? sonar->bounds() : mapping::CellBox{}),
      mapping::kExportBytesPerCell, (outdir_ / "map.pgm").string()));
  STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(outdir_ / "map", map_in(p, box)));
  STEREOMAP_RETURN_IF_ERROR(
      io::write_ros_map(outdir_ / "detections", io::detections_to_ros_map(p.detections(), box)));
  if (sonar != nullptr && !sonar->bounds().empty()) {
    STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(
        outdir_ / "sonar", io::sonar_to_ros_map(*sonar, sonar->bounds().united(box))));
  }
  io::MapPicture picture;
  picture.overlay = p.config().overlay ? &p.occupancy() : nullptr;
  picture.detections = &p.detections();
  picture.robot_paths = {progress.path};
  return io::write_map_png(outdir_ / "map.png", picture, p.config().grid.resolution_mm);
}

// --- debug images

Status DebugImageSink::frame(const MappedFrame& f) {
  if (!wants_intermediates(f.frame.index)) return Status::ok();
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return Status::error(dir_.string() + ": cannot create: " + ec.message());
  char prefix[32];
  std::snprintf(prefix, sizeof prefix, "%06ld_", f.frame.index);
  STEREOMAP_RETURN_IF_ERROR(
      io::write_image(dir_ / (std::string(prefix) + "left.png"), f.frame.left));
  for (const auto& img : vision::render_debug_images(f.result.vision, max_disparity_)) {
    STEREOMAP_RETURN_IF_ERROR(
        io::write_image(dir_ / (std::string(prefix) + img.name + ".png"), img.image));
  }
  return Status::ok();
}

// --- thumbnails

Status ThumbnailSink::frame(const MappedFrame& f) {
  // Named by the frame's number in map.cd, which the viewer's slider counts.
  return writer_.write(f.number, as_view<std::uint8_t>(f.frame.left), f.result.disparity.view());
}

void ThumbnailSink::summarize(nlohmann::json& j) { j["thumbnails"] = writer_.json(); }

}  // namespace stereomap::pipeline
