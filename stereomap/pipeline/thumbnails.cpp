#include "stereomap/pipeline/thumbnails.h"

#include <cstdio>

#include "stereomap/core/files.h"
#include "stereomap/io/thumbnail.h"

namespace stereomap::pipeline {

namespace fs = std::filesystem;

namespace {

// The names as printf patterns: summary.json records these very strings.
constexpr const char* kLeftPattern = "thumbs/%06ld-left.jpg";
constexpr const char* kDisparityPattern = "thumbs/%06ld-disparity.png";

std::string name_of(const char* pattern, long frame) {
  char name[64];
  std::snprintf(name, sizeof name, pattern, frame);
  return name;
}

// Written often and cheap to lose: a rename keeps readers and kills from seeing half a file, and
// no fsync() (two per file) slows the run (docs/formats.md, "Thumbnails").
Status write_thumbnail(const fs::path& path, Expected<std::string> bytes, long long& total) {
  if (!bytes) return bytes.status().with_context(path.string());
  STEREOMAP_RETURN_IF_ERROR(write_file_atomically(path, *bytes, Durability::kCrash));
  total += static_cast<long long>(bytes->size());
  return Status::ok();
}

}  // namespace

std::string left_thumbnail_name(long frame) { return name_of(kLeftPattern, frame); }
std::string disparity_thumbnail_name(long frame) { return name_of(kDisparityPattern, frame); }

Expected<ThumbnailWriter> ThumbnailWriter::create(const fs::path& outdir, int every_frames,
                                                  int max_disparity) {
  if (every_frames < 1 || every_frames > 100000) {
    return Status::error("thumbnails_every_frames = " + std::to_string(every_frames) +
                         ": must be in [1, 100000]");
  }
  if (max_disparity < 1 || max_disparity > 255) {
    return Status::error("matcher.max_disparity = " + std::to_string(max_disparity) +
                         ": must be in [1, 255]");
  }
  const fs::path folder = outdir / "thumbs";
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder, ec)) {
    return Status::error(folder.string() + ": cannot create the thumbnails' folder" +
                         (ec ? ": " + ec.message() : std::string(": not a folder")));
  }
  return ThumbnailWriter(outdir, every_frames, max_disparity);
}

Status ThumbnailWriter::write(long frame, ImageView<const std::uint8_t> left,
                              ConstDisparityView disparity) {
  if (frame % every_frames_ != 0) return Status::ok();
  STEREOMAP_RETURN_IF_ERROR(write_thumbnail(
      outdir_ / left_thumbnail_name(frame),
      io::encode_thumbnail(left, {.format = io::ThumbnailFormat::kJpeg}), bytes_written_));
  // The live page's panel, the same bytes.
  STEREOMAP_RETURN_IF_ERROR(write_thumbnail(
      outdir_ / disparity_thumbnail_name(frame),
      io::encode_disparity_thumbnail(disparity, max_disparity_), bytes_written_));
  ++frames_written_;
  return Status::ok();
}

nlohmann::json ThumbnailWriter::json() const {
  return {{"every_frames", every_frames_},
          {"frames", frames_written_},
          {"bytes", bytes_written_},
          {"max_width_px", io::ThumbnailOptions{}.max_width_px},
          {"left", kLeftPattern},
          {"disparity", kDisparityPattern}};
}

}  // namespace stereomap::pipeline
