#pragma once
// `run --save-thumbnails`: the left camera image and the disparity of every Nth frame as small
// files in OUTDIR/thumbs, named by the frame's number in map.cd (the viewer's slider), so that
// the viewer can show a finished run's camera beside its map. The same shrinking and the same
// disparity scale (255 / D) as the live page's panels; the left image as JPEG, the disparity as
// PNG (docs/formats.md, "Thumbnails", has the sizes and what they cost).

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::pipeline {

/// The files of frame `frame` (its number in map.cd), relative to the run folder:
/// "thumbs/000012-left.jpg" and "thumbs/000012-disparity.png".
std::string left_thumbnail_name(long frame);
std::string disparity_thumbnail_name(long frame);

class ThumbnailWriter {
 public:
  /// Writes the thumbnails of frames 0, every_frames, 2·every_frames, … into outdir/thumbs,
  /// which it makes (the error names it). every_frames in [1, 100000]; max_disparity (D, the
  /// disparity that becomes white) in [1, 255].
  static Expected<ThumbnailWriter> create(const std::filesystem::path& outdir, int every_frames,
                                          int max_disparity);

  /// Writes frame `frame`'s two files when it is one of every_frames (else does nothing), each to
  /// a temporary sibling that is then renamed, so that a reader or a kill never sees half of
  /// one. A failure names the file and leaves the files written before it as they were.
  Status write(long frame, ImageView<const std::uint8_t> left, ConstDisparityView disparity);

  /// Frames whose thumbnails were written.
  [[nodiscard]] long frames_written() const { return frames_written_; }
  /// Bytes of the files written (both kinds).
  [[nodiscard]] long long bytes_written() const { return bytes_written_; }

  /// summary.json's "thumbnails": how often, how many, and the names as printf patterns of
  /// the frame number (docs/formats.md), so that the viewer needs no directory listing.
  [[nodiscard]] nlohmann::json json() const;

 private:
  ThumbnailWriter(std::filesystem::path outdir, int every_frames, int max_disparity)
      : outdir_(std::move(outdir)), every_frames_(every_frames), max_disparity_(max_disparity) {}

  std::filesystem::path outdir_;
  int every_frames_;
  int max_disparity_;
  long frames_written_ = 0;
  long long bytes_written_ = 0;
};

}  // namespace stereomap::pipeline
