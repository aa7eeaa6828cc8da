#pragma once
// Helpers of the mapping tests: cells drawn as text over a box, as the tests draw the grids they
// expect.

#include <cstddef>
#include <string>
#include <vector>

#include "stereomap/mapping/grid.h"

namespace stereomap::mapping::testing {

/// One character per cell of `box`, '.' where nothing was put; rows[0] is the top row (the
/// largest y). Cells outside the box are not drawn.
struct CellPicture {
  explicit CellPicture(const CellBox& area)
      : box(area),
        rows(static_cast<std::size_t>(area.height()),
             std::string(static_cast<std::size_t>(area.width()), '.')) {}

  void put(CellIndex c, char ch) {
    if (!box.contains(c)) return;
    rows[static_cast<std::size_t>(box.max_y - c.y)][static_cast<std::size_t>(c.x - box.min_x)] =
        ch;
  }

  CellBox box;
  std::vector<std::string> rows;
};

}  // namespace stereomap::mapping::testing
