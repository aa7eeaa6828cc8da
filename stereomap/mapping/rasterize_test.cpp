#include "stereomap/mapping/rasterize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "stereomap/mapping/test_cells.h"

namespace stereomap::mapping {
namespace {

std::vector<CellIndex> traced(CellIndex a, CellIndex b, LineEnd end = LineEnd::kInclude,
                              const CellBox& clip = CellBox::everything()) {
  std::vector<CellIndex> out;
  trace_line(a, b, clip, end, [&](CellIndex c) { out.push_back(c); });
  return out;
}

// The plain reference: each step of the driving axis computed on its own, the passive offset
// being k·|Δp|/|Δd| rounded to nearest with halves going away from a, in exact integers.
std::vector<CellIndex> reference(CellIndex a, CellIndex b) {
  const long dx = std::abs(long{b.x} - a.x), dy = std::abs(long{b.y} - a.y);
  const long sx = b.x >= a.x ? 1 : -1, sy = b.y >= a.y ? 1 : -1;
  std::vector<CellIndex> out;
  if (dx >= dy) {
    for (long k = 0; k <= dx; ++k) {
      const long m = dx == 0 ? 0 : (2 * k * dy + dx) / (2 * dx);
      out.push_back({static_cast<int>(a.x + sx * k), static_cast<int>(a.y + sy * m)});
    }
  } else {
    for (long k = 0; k <= dy; ++k) {
      const long m = (2 * k * dx + dy) / (2 * dy);
      out.push_back({static_cast<int>(a.x + sx * m), static_cast<int>(a.y + sy * k)});
    }
  }
  return out;
}

// Draws cells into rows of '.' and '#', top row = largest y, as the expected grids below are.
std::vector<std::string> draw(const std::vector<CellIndex>& cells, const CellBox& box) {
  testing::CellPicture picture(box);
  for (CellIndex c : cells) picture.put(c, '#');
  return picture.rows;
}

TEST(TraceLine, DrawsTheExpectedCellsShallowAndSteep) {
  EXPECT_EQ(draw(traced({0, 0}, {5, 2}), {0, 0, 5, 2}),
            (std::vector<std::string>{
                "....##",
                "..##..",
                "##....",
            }));
  EXPECT_EQ(draw(traced({1, 4}, {0, 0}), {0, 0, 1, 4}),
            (std::vector<std::string>{
                ".#",
                ".#",
                "#.",  // halfway (y = 2) rounds away from the start (1, 4)
                "#.",
                "#.",
            }));
}

TEST(TraceLine, MatchesReferenceInAllOctants) {
  // Every direction around a centre, lengths up to 12 cells: all eight octants and the axes.
  const CellIndex a{3, -2};
  for (int dx = -12; dx <= 12; ++dx) {
    for (int dy = -12; dy <= 12; ++dy) {
      const CellIndex b{a.x + dx, a.y + dy};
      ASSERT_EQ(traced(a, b), reference(a, b)) << "to (" << b.x << ", " << b.y << ")";
    }
  }
}

TEST(TraceLine, IsEightConnectedAndWithinHalfACellOfTheTrueLine) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> u(-500, 500);
  for (int i = 0; i < 500; ++i) {
    const CellIndex a{u(rng), u(rng)}, b{u(rng), u(rng)};
    const auto cells = traced(a, b);
    ASSERT_EQ(cells.front(), a);
    ASSERT_EQ(cells.back(), b);
    ASSERT_EQ(static_cast<int>(cells.size()),
              std::max(std::abs(b.x - a.x), std::abs(b.y - a.y)) + 1);
    const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
    const bool x_drives = std::abs(dx) >= std::abs(dy);
    for (std::size_t k = 0; k < cells.size(); ++k) {
      if (k > 0) {
        ASSERT_LE(std::abs(cells[k].x - cells[k - 1].x), 1);
        ASSERT_LE(std::abs(cells[k].y - cells[k - 1].y), 1);
      }
      // Offset along the passive axis from the ideal line at this driving coordinate.
      const double t = x_drives ? (cells[k].x - a.x) / dx : (cells[k].y - a.y) / dy;
      const double ideal = x_drives ? a.y + t * dy : a.x + t * dx;
      const double off = (x_drives ? cells[k].y : cells[k].x) - ideal;
      ASSERT_LE(std::abs(off), 0.5 + 1e-12) << len;
    }
  }
}

TEST(TraceLine, AgreesWithOpenCvLineIteratorWhenNoStepIsAHalf) {
  // With an odd driving length no step lands exactly halfway, so every nearest-cell Bresenham
  // must give the same cells; OpenCV's LineIterator is an independent implementation.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> u(0, 199);
  int compared = 0;
  while (compared < 300) {
    const cv::Point p0(u(rng), u(rng)), p1(u(rng), u(rng));
    const int dd = std::max(std::abs(p1.x - p0.x), std::abs(p1.y - p0.y));
    if (dd % 2 == 0) continue;
    ++compared;
    cv::LineIterator it(p0, p1, 8);  // no image: plain point sequence, no clipping
    std::vector<CellIndex> cv_cells;
    for (int i = 0; i < it.count; ++i, ++it) cv_cells.push_back({it.pos().x, it.pos().y});
    ASSERT_EQ(traced({p0.x, p0.y}, {p1.x, p1.y}), cv_cells)
        << p0 << " -> " << p1;
  }
}

TEST(TraceLine, ZeroLengthIsOneCellOrNone) {
  EXPECT_EQ(traced({4, -9}, {4, -9}), (std::vector<CellIndex>{{4, -9}}));
  EXPECT_TRUE(traced({4, -9}, {4, -9}, LineEnd::kExclude).empty());
  EXPECT_TRUE(traced({4, -9}, {4, -9}, LineEnd::kInclude, {0, 0, 3, 3}).empty());
}

TEST(TraceLine, ExcludeDropsOnlyTheLastCell) {
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> u(-60, 60);
  for (int i = 0; i < 200; ++i) {
    const CellIndex a{u(rng), u(rng)}, b{u(rng), u(rng)};
    auto full = traced(a, b);
    full.pop_back();
    ASSERT_EQ(traced(a, b, LineEnd::kExclude), full);
  }
}

TEST(TraceLine, ClippedEqualsUnclippedFilteredByTheBox) {
  std::mt19937 rng(13);
  std::uniform_int_distribution<int> u(-80, 80), w(0, 30);
  for (int i = 0; i < 3000; ++i) {
    const CellIndex a{u(rng), u(rng)}, b{u(rng), u(rng)};
    const int x0 = u(rng) / 2, y0 = u(rng) / 2;
    const CellBox box{x0, y0, x0 + w(rng), y0 + w(rng)};
    const LineEnd end = (i % 2) ? LineEnd::kInclude : LineEnd::kExclude;
    std::vector<CellIndex> expected;
    for (CellIndex c : traced(a, b, end)) {
      if (box.contains(c)) expected.push_back(c);
    }
    ASSERT_EQ(traced(a, b, end, box), expected)
        << "(" << a.x << "," << a.y << ")->(" << b.x << "," << b.y << ") box " << box.min_x
        << "," << box.min_y << "," << box.max_x << "," << box.max_y;
  }
}

TEST(TraceLine, SegmentsLeavingOrMissingTheGridVisitOnlyCellsInside) {
  const CellBox grid{0, 0, 4, 4};
  // Enters on the left border, leaves on the right.
  EXPECT_EQ(draw(traced({-3, 0}, {8, 4}, LineEnd::kInclude, grid), grid),
            (std::vector<std::string>{
                ".....",
                "....#",
                "..##.",
                "##...",
                ".....",
            }));
  // Passes beside the grid: nothing.
  EXPECT_TRUE(traced({-5, 6}, {6, 12}, LineEnd::kInclude, grid).empty());
  // Ends exactly on the border cell.
  EXPECT_EQ(traced({-10, 0}, {0, 0}, LineEnd::kInclude, grid), (std::vector<CellIndex>{{0, 0}}));
  EXPECT_TRUE(traced({-10, 0}, {0, 0}, LineEnd::kExclude, grid).empty());
  // A line across the whole index range costs only the cells inside the box.
  const auto far = traced({-kMaxCellIndex, -kMaxCellIndex + 7}, {kMaxCellIndex, kMaxCellIndex - 3},
                          LineEnd::kInclude, grid);
  EXPECT_LE(far.size(), 5u);
  for (CellIndex c : far) EXPECT_TRUE(grid.contains(c));
}

}  // namespace
}  // namespace stereomap::mapping
