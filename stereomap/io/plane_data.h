#pragma once
// `.cd` plane data ("camera data", the thesis's Table 3.4): per detected object a line
// `robot.x robot.y robot.theta object# distance_mm`, a line of `cell.x cell.y probability;`
// entries and a blank line; a frame with no object writes `robot.x robot.y robot.theta -1 -1`
// and a blank line. Text, appended and flushed frame by frame, so a killed run keeps every
// finished frame; the reader takes everything up to a truncated last record and says so.
// Format: docs/formats.md#cd-plane-data.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/mapping/frame_cells.h"
#include "stereomap/mapping/grid.h"
#include "stereomap/mapping/occupancy.h"

namespace stereomap::io {

/// One `cell.x cell.y probability` entry.
struct CdCell {
  int x = 0;
  int y = 0;
  double probability = 1.0;  ///< after the frame's update; 1.0 without an overlay
  friend bool operator==(const CdCell&, const CdCell&) = default;
};

/// One object record.
struct CdObject {
  int object = 1;        ///< 1, 2, ... within the frame
  int distance_mm = 0;   ///< the plane's range, rounded
  std::vector<CdCell> cells;
  friend bool operator==(const CdObject&, const CdObject&) = default;
};

/// One frame: where the robot was (its world cell and heading) and what it saw.
struct CdFrame {
  int robot_x = 0;          ///< world cell
  int robot_y = 0;          ///< world cell
  int robot_theta_deg = 0;  ///< whole degrees, 0..359
  std::vector<CdObject> objects;  ///< empty: the frame saw nothing (the -1 record)
  friend bool operator==(const CdFrame&, const CdFrame&) = default;
};

/// A whole .cd file as read.
struct CdFile {
  int version = 1;
  double resolution_mm = 100.0;
  std::vector<CdFrame> frames;
  bool truncated = false;   ///< the last record was incomplete and was dropped
  std::string truncation;   ///< `map.cd:812: last record is incomplete (dropped)` when truncated
};

/// The frame header of a robot pose: its cell under `geometry` and its heading in whole degrees
/// wrapped to 0..359; no objects yet.
CdFrame cd_frame_at(const Pose2D& robot, const mapping::GridGeometry& geometry);

/// A frame as the pipeline records it: one object per segment that has cells (numbered from 1
/// in segment order), each with its cells and, when `overlay` is given, their probability after
/// this frame's update (1.0 otherwise).
CdFrame make_cd_frame(const Pose2D& robot, std::span<const mapping::WorldSegment> segments,
                      const mapping::FrameCells& cells, const mapping::OccupancyGrid* overlay,
                      const mapping::GridGeometry& geometry);

/// The `#free` line of a frame (with its line end): the frame's misses (mapping::FrameCells,
/// free space seen through; never one of its hits), which the records do not hold, so that a
/// reader can replay the overlay frame by frame. Rows in ascending y, each `y x0 n x1 n ...`:
/// the row's cells as runs of n >= 1 cells from x0 along +x, ascending, neither overlapping nor
/// touching; rows separated by ';'. No misses: `#free` alone. Readers of the records skip it as
/// a comment. Format: docs/formats.md#cd-plane-data.
std::string format_cd_free_line(std::span<const mapping::CellIndex> misses);

/// The cells of a `#free` line (without its line end), in ascending y, then x. Messages say what
/// is wrong: `#free line: row 3: runs must ascend without touching`.
[[nodiscard]] Expected<std::vector<mapping::CellIndex>> parse_cd_free_line(std::string_view line);

/// The header line (with its line end) that create() writes.
std::string cd_header_line(double resolution_mm);

/// The text of one frame, exactly as PlaneDataWriter::write appends it: its records and, with
/// `misses` (the overlay's), its `#free` line after them. The live viewer sends this same text
/// (viewer::LiveChannel), so that a page is sent the bytes map.cd holds.
std::string format_cd_frame(const CdFrame& frame,
                            const std::vector<mapping::CellIndex>* misses = nullptr);

/// Appends frames to a .cd file; each write() is one buffered write and a flush.
class PlaneDataWriter {
 public:
  /// Creates (truncates) `path` and writes the header line.
  [[nodiscard]] static Expected<PlaneDataWriter> create(const std::filesystem::path& path,
                                                        double resolution_mm);
  /// Opens an existing .cd file that holds `frames` whole frames (read back with
  /// read_plane_data, nothing truncated) to append more, as a writer that stopped would have.
  [[nodiscard]] static Expected<PlaneDataWriter> append_to(const std::filesystem::path& path,
                                                           std::size_t frames);
  /// Appends and flushes one frame; after a failure every later write fails too. With `misses`
  /// (the overlay's runs) the frame's `#free` line follows its records in the same write.
  Status write(const CdFrame& frame, const std::vector<mapping::CellIndex>* misses = nullptr);
  /// Flushes and fsync()s what was written (a power cut then loses no frame written before);
  /// after a failure every later write fails too.
  Status sync();
  /// Flushes, fsync()s and closes; the destructor closes too, silently.
  Status close();

  /// Whether close() has been called.
  [[nodiscard]] bool closed() const { return !file_; }
  /// Frames written so far.
  [[nodiscard]] std::size_t frames() const { return frames_; }
  /// Bytes of frame records written (the header line and the `#free` lines excluded).
  [[nodiscard]] std::size_t record_bytes() const { return record_bytes_; }
  /// record_bytes() / frames(): the thesis's figure of merit (about 800 bytes per frame).
  [[nodiscard]] double bytes_per_frame() const {
    return frames_ ? static_cast<double>(record_bytes_) / static_cast<double>(frames_) : 0.0;
  }
  /// Bytes of `#free` lines written.
  [[nodiscard]] std::size_t free_line_bytes() const { return free_line_bytes_; }
  /// The file being written.
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::filesystem::path path_;
  std::unique_ptr<std::FILE, Closer> file_;
  std::size_t frames_ = 0;
  std::size_t record_bytes_ = 0;
  std::size_t free_line_bytes_ = 0;
  bool failed_ = false;
};

/// Reads a .cd file. Lines starting with '#' are skipped (the first must be the
/// `# stereomap-cd 1` header). A last record cut short (an unterminated last line, or a record
/// missing its cells or blank line at the end of the file) is dropped and reported in
/// `truncated`; anything malformed before that is an error naming the file and line.
[[nodiscard]] Expected<CdFile> read_plane_data(const std::filesystem::path& path);

/// read_plane_data() on bytes already in memory (a frame received over the network); messages
/// name `name` where the reader's name the file.
[[nodiscard]] Expected<CdFile> parse_plane_data(std::string_view bytes, const std::string& name);

}  // namespace stereomap::io
