#pragma once
// World cells and the storage behind every map grid. Cell (x, y) covers world x in
// [x·res, (x+1)·res) and y in [y·res, (y+1)·res) (docs/formats.md, "Cell coordinates"), so an
// index never changes while the map grows, and indexes may be negative. Storage is a hash of
// 32×32 tiles: memory follows the area the robot has seen, not the box around its path, and no
// pose, however far from the origin, makes the grid crash or reallocate everything.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::mapping {

/// Cell indexes are kept within ±kMaxCellIndex, so that the products in the line traversal fit
/// 64 bits (2^29 cells of 10 mm is 5,000 km).
inline constexpr int kMaxCellIndex = 1 << 29;

/// A world cell index (see the header comment for the convention).
struct CellIndex {
  int x = 0;
  int y = 0;
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
  friend auto operator<=>(const CellIndex&, const CellIndex&) = default;
};

/// An inclusive rectangle of cells; empty when min > max on either axis (the default).
struct CellBox {
  int min_x = 0;
  int min_y = 0;
  int max_x = -1;
  int max_y = -1;

  [[nodiscard]] bool empty() const { return min_x > max_x || min_y > max_y; }
  /// Number of columns (0 when empty).
  [[nodiscard]] int width() const { return empty() ? 0 : max_x - min_x + 1; }
  /// Number of rows (0 when empty).
  [[nodiscard]] int height() const { return empty() ? 0 : max_y - min_y + 1; }
  /// Whether cell `c` lies inside (never for an empty box).
  [[nodiscard]] bool contains(CellIndex c) const {
    return c.x >= min_x && c.x <= max_x && c.y >= min_y && c.y <= max_y;
  }
  /// Grows the box to hold `c`.
  void extend(CellIndex c) {
    if (empty()) {
      *this = {c.x, c.y, c.x, c.y};
      return;
    }
    min_x = std::min(min_x, c.x);
    min_y = std::min(min_y, c.y);
    max_x = std::max(max_x, c.x);
    max_y = std::max(max_y, c.y);
  }
  /// The smallest box holding both (an empty box is the identity).
  [[nodiscard]] CellBox united(const CellBox& o) const {
    if (o.empty()) return *this;
    if (empty()) return o;
    return {std::min(min_x, o.min_x), std::min(min_y, o.min_y), std::max(max_x, o.max_x),
            std::max(max_y, o.max_y)};
  }
  /// The box grown by `cells` on every side (unchanged when empty).
  [[nodiscard]] CellBox grown(int cells) const {
    if (empty()) return *this;
    return {min_x - cells, min_y - cells, max_x + cells, max_y + cells};
  }
  /// The box of every representable cell: used as "no clipping".
  static constexpr CellBox everything() {
    return {-kMaxCellIndex, -kMaxCellIndex, kMaxCellIndex, kMaxCellIndex};
  }
  friend bool operator==(const CellBox&, const CellBox&) = default;
};

/// The largest map that any stereomap program lays out whole as a raster (exports, `merge`,
/// `eval`, the viewer): 2^26 cells (8192 × 8192: 819 m square at 10 cm, 82 km of 1 m wide
/// corridor), and at most kMaxMapBytes of rasters for it. The grids themselves are sparse and
/// have no such limit; what a hostile input could make us allocate does (docs/formats.md#limits).
inline constexpr long long kMaxMapCells = 1LL << 26;
inline constexpr long long kMaxMapBytes = 1LL << 30;  ///< 1 GiB

/// Bytes per cell of the rasters that each user of check_map_span() lays out over a box:
/// the exports (a float log-odds raster, the 8-bit map, the PGM's bytes) and `eval` (its masks,
/// distance maps and labels; measured: 260 MB more for 8.5 M more cells).
inline constexpr int kExportBytesPerCell = 8;
inline constexpr int kEvalBytesPerCell = 32;

/// Whether rasters of `bytes_per_cell` over `box` stay within kMaxMapCells and kMaxMapBytes;
/// else `<what>: the map would span W x H cells (N), more than the limit of … cells` (or of
/// … MiB at B bytes a cell). `what` names the file or the inputs.
[[nodiscard]] Status check_map_span(const CellBox& box, int bytes_per_cell, std::string_view what);

/// The size of a cell; the origin is fixed at world (0, 0) by the cell convention.
struct GridGeometry {
  double resolution_mm = 100.0;  ///< cell side, mm; range [10, 1000]; the thesis used 100

  /// The cell holding world point `p_mm` (clamped to ±kMaxCellIndex).
  [[nodiscard]] CellIndex cell_of(Point2 p_mm) const {
    return {to_index(p_mm.x / resolution_mm), to_index(p_mm.y / resolution_mm)};
  }
  /// World position of the centre of cell `c`, mm.
  [[nodiscard]] Point2 centre_of(CellIndex c) const {
    return {(c.x + 0.5) * resolution_mm, (c.y + 0.5) * resolution_mm};
  }

 private:
  static int to_index(double v) {
    // NaN goes to 0 rather than into undefined behaviour; callers validate poses first.
    if (!(v == v)) return 0;
    const double f = std::floor(v);
    if (f < -kMaxCellIndex) return -kMaxCellIndex;
    if (f > kMaxCellIndex) return kMaxCellIndex;
    return static_cast<int>(f);
  }
};

/// `grid.resolution_mm = 0: must be in [10, 1000]` and the like.
[[nodiscard]] Status validate(const GridGeometry& geometry);

/// An unbounded 2D array of T indexed by CellIndex; cells never written read as `background`.
/// Tiles of kTileSize² cells are allocated on first write and never freed until clear().
template <typename T>
class SparseGrid {
 public:
  static constexpr int kTileBits = 5;
  static constexpr int kTileSize = 1 << kTileBits;
  static constexpr int kTileMask = kTileSize - 1;

  explicit SparseGrid(T background = T{}) : background_(background) {}
  SparseGrid(const SparseGrid& o) : background_(o.background_), bounds_(o.bounds_) {
    for (const auto& [key, tile] : o.tiles_) tiles_.emplace(key, std::make_unique<Tile>(*tile));
  }
  SparseGrid& operator=(const SparseGrid& o) {
    if (this != &o) *this = SparseGrid(o);
    return *this;
  }
  // The tile cache must not survive a move: it would point into the other grid's tiles.
  SparseGrid(SparseGrid&& o) noexcept
      : background_(std::move(o.background_)), tiles_(std::move(o.tiles_)), bounds_(o.bounds_) {
    o.clear();
  }
  SparseGrid& operator=(SparseGrid&& o) noexcept {
    if (this != &o) {
      background_ = std::move(o.background_);
      tiles_ = std::move(o.tiles_);
      bounds_ = o.bounds_;
      last_tile_ = nullptr;
      o.clear();
    }
    return *this;
  }

  /// The value of cell `c` (the background when its tile was never written).
  [[nodiscard]] const T& get(CellIndex c) const {
    const auto it = tiles_.find(tile_key(c));
    if (it == tiles_.end()) return background_;
    return it->second->cells[local_index(c)];
  }

  /// A writable reference to cell `c`; allocates its tile (filled with the background).
  T& at(CellIndex c) {
    const std::uint64_t key = tile_key(c);
    // Rays and segments walk neighbouring cells, so the last tile answers most look-ups.
    if (last_tile_ == nullptr || key != last_key_) {
      auto [it, inserted] = tiles_.try_emplace(key);
      if (inserted) it->second = std::make_unique<Tile>(background_);
      last_key_ = key;
      last_tile_ = it->second.get();
    }
    bounds_.extend(c);
    return last_tile_->cells[local_index(c)];
  }

  /// The box of every cell ever passed to at() (empty for a new grid).
  [[nodiscard]] const CellBox& bounds() const { return bounds_; }
  /// Tiles allocated so far (memory is tile_count() · kTileSize² · sizeof(T)).
  [[nodiscard]] std::size_t tile_count() const { return tiles_.size(); }
  /// The value of cells never written.
  [[nodiscard]] const T& background() const { return background_; }

  /// Copies the cells of `box` into `out` (box.width() × box.height()); out(x, y) is cell
  /// (box.min_x + x, box.min_y + y), so row 0 is the bottom of the box.
  void copy_box(const CellBox& box, ImageView<T> out) const {
    for (int y = 0; y < out.height(); ++y) {
      T* row = out.row(y);
      for (int x = 0; x < out.width(); ++x) row[x] = background_;
    }
    if (box.empty()) return;
    for (const auto& [key, tile] : tiles_) {
      const CellIndex origin = tile_origin(key);
      const int x0 = std::max(origin.x, box.min_x), x1 = std::min(origin.x + kTileMask, box.max_x);
      const int y0 = std::max(origin.y, box.min_y), y1 = std::min(origin.y + kTileMask, box.max_y);
      for (int y = y0; y <= y1; ++y) {
        const T* src = &tile->cells[static_cast<std::size_t>((y - origin.y) * kTileSize)];
        T* dst = out.row(y - box.min_y);
        for (int x = x0; x <= x1; ++x) dst[x - box.min_x] = src[x - origin.x];
      }
    }
  }

  /// Calls f(CellIndex, const T&) for every cell of every allocated tile (including cells that
  /// still hold the background), tile by tile in no particular order.
  template <typename F>
  void for_each_cell(F&& f) const {
    for (const auto& [key, tile] : tiles_) {
      const CellIndex origin = tile_origin(key);
      for (int i = 0; i < kTileSize * kTileSize; ++i) {
        f(CellIndex{origin.x + (i & kTileMask), origin.y + (i >> kTileBits)},
          tile->cells[static_cast<std::size_t>(i)]);
      }
    }
  }

  /// Frees every tile: the grid reads as background everywhere again.
  void clear() {
    tiles_.clear();
    bounds_ = {};
    last_tile_ = nullptr;
  }

 private:
  struct Tile {
    explicit Tile(T fill) { cells.fill(fill); }
    std::array<T, kTileSize * kTileSize> cells;
  };
  // splitmix64's finaliser: tile keys are packed coordinates, far from uniform.
  struct KeyHash {
    std::size_t operator()(std::uint64_t k) const {
      k ^= k >> 30;
      k *= 0xbf58476d1ce4e5b9ULL;
      k ^= k >> 27;
      k *= 0x94d049bb133111ebULL;
      k ^= k >> 31;
      return static_cast<std::size_t>(k);
    }
  };

  static std::uint64_t tile_key(CellIndex c) {
    // Arithmetic shift = floor division by the tile size, also for negative indexes.
    const auto tx = static_cast<std::uint32_t>(c.x >> kTileBits);
    const auto ty = static_cast<std::uint32_t>(c.y >> kTileBits);
    return (static_cast<std::uint64_t>(tx) << 32) | ty;
  }
  static CellIndex tile_origin(std::uint64_t key) {
    const auto tx = static_cast<std::int32_t>(static_cast<std::uint32_t>(key >> 32));
    const auto ty = static_cast<std::int32_t>(static_cast<std::uint32_t>(key & 0xffffffffULL));
    return {tx * kTileSize, ty * kTileSize};
  }
  static std::size_t local_index(CellIndex c) {
    return static_cast<std::size_t>(((c.y & kTileMask) << kTileBits) | (c.x & kTileMask));
  }

  T background_;
  std::unordered_map<std::uint64_t, std::unique_ptr<Tile>, KeyHash> tiles_;
  CellBox bounds_;
  std::uint64_t last_key_ = 0;
  Tile* last_tile_ = nullptr;
};

/// A set of cells that is emptied in O(1): one frame's cells are de-duplicated with it, so that
/// every cell is updated at most once per frame. Open addressing with a generation stamp.
class CellSet {
 public:
  CellSet();
  /// Empties the set without touching its memory.
  void clear();
  /// Adds `c`; returns true when it was not in the set yet.
  bool insert(CellIndex c);
  /// Whether `c` was inserted since the last clear().
  [[nodiscard]] bool contains(CellIndex c) const;
  /// Cells inserted since the last clear().
  [[nodiscard]] std::size_t size() const { return size_; }

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t stamp = 0;  // the slot is used when stamp == generation_
  };
  static std::uint64_t key_of(CellIndex c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x)) << 32) |
           static_cast<std::uint32_t>(c.y);
  }
  void grow();

  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
  std::uint32_t generation_ = 1;
};

}  // namespace stereomap::mapping
