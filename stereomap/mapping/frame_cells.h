#pragma once
// One frame's segments and rays as cells: the inverse sensor model's input, computed once and
// applied to every grid (detections, occupancy) and to the .cd record.
//
// Segment cells are hits. Every cell on a ray from the camera to a hit cell, and on the free rays
// through columns with no plane, is a miss: free space seen through. Each cell appears once per
// frame, and hits win over misses in the same frame (a near obstacle in front of a far wall is
// not erased by the rays to the wall).

#include <span>
#include <vector>

#include "stereomap/mapping/grid.h"
#include "stereomap/mapping/projection.h"

namespace stereomap::mapping {

struct RasterOptions {
  /// Only cells within this distance of the camera (a square window) are produced: a safety net
  /// against absurd segments, larger than any range the projection lets through; mm, (0, 1e6].
  double max_range_mm = 20000.0;
};

/// Messages name the field: `raster.max_range_mm = 0: must be in (0, 1e6]`.
[[nodiscard]] Status validate(const RasterOptions& options);

/// The cells of one frame.
struct FrameCells {
  CellIndex camera;                        ///< the camera's cell
  std::vector<CellIndex> segment_cells;    ///< every segment's cells in order from a to b
  std::vector<std::size_t> segment_begin;  ///< segment k is [segment_begin[k], segment_begin[k+1])
  std::vector<CellIndex> hits;             ///< unique cells of all segments
  std::vector<CellIndex> misses;           ///< unique cells on rays, none of them a hit

  [[nodiscard]] std::size_t segment_count() const {
    return segment_begin.empty() ? 0 : segment_begin.size() - 1;
  }
  /// The cells of segment k (possibly empty when it lies outside the window).
  [[nodiscard]] std::span<const CellIndex> segment(std::size_t k) const {
    return {segment_cells.data() + segment_begin[k], segment_begin[k + 1] - segment_begin[k]};
  }
};

/// Turns a projected frame into cells; owns the de-duplication set, so one per thread.
class FrameRasterizer {
 public:
  [[nodiscard]] static Expected<FrameRasterizer> create(const GridGeometry& geometry,
                                                        const RasterOptions& options = {});

  /// Fills `out` (vectors reused) from the camera position, the frame's segments and its free
  /// rays' end points, all in world mm.
  void rasterize(Point2 camera_mm, std::span<const WorldSegment> segments,
                 std::span<const Point2> free_ends, FrameCells& out);
  /// Same, from a projected frame.
  void rasterize(const ProjectedFrame& frame, FrameCells& out) {
    rasterize({frame.camera.x_mm, frame.camera.y_mm}, frame.segments, frame.free_ends, out);
  }

  [[nodiscard]] const GridGeometry& geometry() const { return geometry_; }

 private:
  GridGeometry geometry_;
  int window_cells_ = 0;
  CellSet seen_;
};

}  // namespace stereomap::mapping
