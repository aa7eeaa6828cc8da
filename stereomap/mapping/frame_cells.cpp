#include "stereomap/mapping/frame_cells.h"

#include <cmath>
#include <sstream>
#include <string>

#include "stereomap/mapping/rasterize.h"

namespace stereomap::mapping {

Status validate(const RasterOptions& o) {
  if (!(o.max_range_mm > 0 && o.max_range_mm <= 1e6)) {
    std::ostringstream s;
    s << "raster.max_range_mm = " << o.max_range_mm << ": must be in (0, 1e6]";
    return Status::error(s.str());
  }
  return Status::ok();
}

Expected<FrameRasterizer> FrameRasterizer::create(const GridGeometry& geometry,
                                                  const RasterOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(geometry));
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  FrameRasterizer r;
  r.geometry_ = geometry;
  r.window_cells_ = static_cast<int>(std::ceil(options.max_range_mm / geometry.resolution_mm));
  return r;
}

void FrameRasterizer::rasterize(Point2 camera_mm, std::span<const WorldSegment> segments,
                                std::span<const Point2> free_ends, FrameCells& out) {
  out.segment_cells.clear();
  out.segment_begin.clear();
  out.hits.clear();
  out.misses.clear();
  seen_.clear();
  const CellIndex cam = geometry_.cell_of(camera_mm);
  out.camera = cam;
  const CellBox window = CellBox{cam.x - window_cells_, cam.y - window_cells_,
                                 cam.x + window_cells_, cam.y + window_cells_};

  // Hits first, so that the rays below see every hit cell of the frame already in the set.
  for (const WorldSegment& s : segments) {
    out.segment_begin.push_back(out.segment_cells.size());
    trace_line(geometry_.cell_of(s.a_mm), geometry_.cell_of(s.b_mm), window, LineEnd::kInclude,
               [&](CellIndex c) {
                 out.segment_cells.push_back(c);
                 if (seen_.insert(c)) out.hits.push_back(c);
               });
  }
  out.segment_begin.push_back(out.segment_cells.size());

  auto miss = [&](CellIndex c) {
    if (seen_.insert(c)) out.misses.push_back(c);
  };
  // Rays stop before their end cell: a hit's own cell is the hit, and a free ray's end is only
  // known to be free up to its near edge.
  for (std::size_t i = 0, n = out.hits.size(); i < n; ++i) {
    trace_line(cam, out.hits[i], window, LineEnd::kExclude, miss);
  }
  for (const Point2& end : free_ends) {
    trace_line(cam, geometry_.cell_of(end), window, LineEnd::kExclude, miss);
  }
}

}  // namespace stereomap::mapping
