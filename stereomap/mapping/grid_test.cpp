#include "stereomap/mapping/grid.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

namespace stereomap::mapping {
namespace {

TEST(GridGeometry, CellCoversHalfOpenIntervalAndNegativeIndexesFloor) {
  const GridGeometry g{100.0};
  EXPECT_EQ(g.cell_of({0, 0}), (CellIndex{0, 0}));
  EXPECT_EQ(g.cell_of({99.999, 99.999}), (CellIndex{0, 0}));
  EXPECT_EQ(g.cell_of({100, 200}), (CellIndex{1, 2}));
  EXPECT_EQ(g.cell_of({-0.001, -100}), (CellIndex{-1, -1}));
  EXPECT_EQ(g.cell_of({-100.001, 0}), (CellIndex{-2, 0}));
  EXPECT_EQ(g.centre_of({-1, 2}).x, -50.0);
  EXPECT_EQ(g.centre_of({-1, 2}).y, 250.0);
  // Absurd coordinates clamp instead of overflowing.
  EXPECT_EQ(g.cell_of({1e300, -1e300}), (CellIndex{kMaxCellIndex, -kMaxCellIndex}));
}

TEST(GridGeometry, ValidateNamesFieldAndRule) {
  EXPECT_TRUE(validate(GridGeometry{100}).is_ok());
  const Status st = validate(GridGeometry{5});
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("grid.resolution_mm"), std::string::npos);
  EXPECT_NE(st.message().find("[10, 1000]"), std::string::npos);
  EXPECT_FALSE(validate(GridGeometry{std::nan("")}).is_ok());
}

TEST(SparseGrid, BackgroundUntilWrittenAndBoundsFollowWrites) {
  SparseGrid<int> grid(-7);
  EXPECT_EQ(grid.get({3, 4}), -7);
  EXPECT_TRUE(grid.bounds().empty());
  grid.at({-40, 5}) = 1;
  grid.at({33, -1}) = 2;
  EXPECT_EQ(grid.get({-40, 5}), 1);
  EXPECT_EQ(grid.get({33, -1}), 2);
  EXPECT_EQ(grid.get({-39, 5}), -7);  // same tile, not written
  EXPECT_EQ(grid.bounds(), (CellBox{-40, -1, 33, 5}));
  EXPECT_EQ(grid.tile_count(), 2u);
}

TEST(SparseGrid, FarCellsCostOneTileEach) {
  SparseGrid<float> grid(0.0f);
  grid.at({kMaxCellIndex, kMaxCellIndex}) = 1;
  grid.at({-kMaxCellIndex, -kMaxCellIndex}) = 2;
  EXPECT_EQ(grid.tile_count(), 2u);
  EXPECT_EQ(grid.get({kMaxCellIndex, kMaxCellIndex}), 1.0f);
  EXPECT_EQ(grid.get({-kMaxCellIndex, -kMaxCellIndex}), 2.0f);
}

TEST(SparseGrid, MatchesDenseReferenceOnRandomWrites) {
  // Reference: a plain dense array over a box straddling tile borders and the origin.
  const CellBox box{-37, -21, 45, 18};
  std::vector<int> dense(static_cast<std::size_t>(box.width() * box.height()), 0);
  SparseGrid<int> grid(0);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(box.min_x, box.max_x), uy(box.min_y, box.max_y);
  for (int i = 0; i < 3000; ++i) {
    const CellIndex c{ux(rng), uy(rng)};
    const int v = static_cast<int>(rng() % 1000);
    grid.at(c) += v;
    dense[static_cast<std::size_t>((c.y - box.min_y) * box.width() + c.x - box.min_x)] += v;
  }
  Image<int> out(box.width(), box.height());
  grid.copy_box(box, out.view());
  for (int y = 0; y < box.height(); ++y)
    for (int x = 0; x < box.width(); ++x)
      ASSERT_EQ(out(x, y), dense[static_cast<std::size_t>(y * box.width() + x)]) << x << "," << y;
  // A sub-box copy sees the same cells.
  const CellBox sub{-5, -3, 7, 2};
  Image<int> part(sub.width(), sub.height());
  grid.copy_box(sub, part.view());
  for (int y = 0; y < sub.height(); ++y)
    for (int x = 0; x < sub.width(); ++x)
      ASSERT_EQ(part(x, y), grid.get({sub.min_x + x, sub.min_y + y}));
}

TEST(SparseGrid, MoveLeavesSourceEmptyAndUsable) {
  SparseGrid<int> a(0);
  a.at({1, 1}) = 5;
  SparseGrid<int> b = std::move(a);
  EXPECT_EQ(b.get({1, 1}), 5);
  a.at({1, 1}) = 9;  // NOLINT: moved-from grid is empty and usable
  EXPECT_EQ(b.get({1, 1}), 5);
  EXPECT_EQ(a.get({1, 1}), 9);
  SparseGrid<int> c = b;  // deep copy
  c.at({1, 1}) = 1;
  EXPECT_EQ(b.get({1, 1}), 5);
}

TEST(CellSet, MatchesStdSetThroughGrowthAndClears) {
  CellSet set;
  std::set<CellIndex> ref;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> u(-300, 300);
  for (int round = 0; round < 5; ++round) {
    for (int i = 0; i < 5000; ++i) {
      const CellIndex c{u(rng), u(rng)};
      ASSERT_EQ(set.insert(c), ref.insert(c).second);
    }
    EXPECT_EQ(set.size(), ref.size());
    for (int i = 0; i < 2000; ++i) {
      const CellIndex c{u(rng), u(rng)};
      ASSERT_EQ(set.contains(c), ref.count(c) == 1);
    }
    set.clear();
    ref.clear();
    EXPECT_FALSE(set.contains({0, 0}));
    EXPECT_EQ(set.size(), 0u);
  }
}

TEST(CellBox, UnionGrowAndEmpty) {
  CellBox b;
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(b.width(), 0);
  b.extend({2, -3});
  EXPECT_EQ(b, (CellBox{2, -3, 2, -3}));
  EXPECT_EQ(b.united(CellBox{}), b);
  EXPECT_EQ(b.united({-1, 0, 0, 4}), (CellBox{-1, -3, 2, 4}));
  EXPECT_EQ(b.grown(2), (CellBox{0, -5, 4, -1}));
  EXPECT_TRUE(CellBox{}.grown(3).empty());
}

TEST(MapSpan, CellsAndBytesAreLimitedByOneRule) {
  EXPECT_TRUE(check_map_span(CellBox{0, 0, 8191, 8191}, 8, "m").is_ok());
  const Status cells = check_map_span(CellBox{0, 0, 8192, 8191}, 1, "map.pgm");
  ASSERT_FALSE(cells.is_ok());
  EXPECT_EQ(cells.message(),
            "map.pgm: the map would span 8193 x 8192 cells (67117056), more than the limit of "
            "67108864 cells (docs/formats.md#limits)");
  // Within the cells, over the bytes: eval's rasters at 32 bytes a cell stop at 1 GiB.
  const Status bytes = check_map_span(CellBox{0, 0, 5999, 5999}, kEvalBytesPerCell, "eval");
  ASSERT_FALSE(bytes.is_ok());
  EXPECT_NE(bytes.message().find("more than the limit of 1024 MiB at 32 bytes a cell"),
            std::string::npos);
  // The widest box there is does not overflow the count.
  EXPECT_FALSE(check_map_span(CellBox::everything(), 1, "x").is_ok());
  EXPECT_TRUE(check_map_span(CellBox{}, 1, "empty").is_ok());
}

}  // namespace
}  // namespace stereomap::mapping
