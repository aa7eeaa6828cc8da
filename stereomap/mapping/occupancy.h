#pragma once
// The map grids. DetectionGrid counts the frames that hit each cell: the thesis's own maps are
// these hits. OccupancyGrid is the probabilistic overlay the thesis proposed as its first
// extension (§5.2.1): per cell the log-odds of being occupied, raised by hits and lowered by
// misses (FrameCells), clamped so that a cell can always change its mind. Both grow without
// limit and keep the world cell convention of grid.h, so grids of several runs merge cell by cell.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "stereomap/core/image.h"
#include "stereomap/mapping/frame_cells.h"
#include "stereomap/mapping/grid.h"

namespace stereomap::mapping {

/// log(p / (1 − p)).
inline double logit(double p) { return std::log(p / (1.0 - p)); }
/// The inverse of logit.
inline double inverse_logit(double l) { return 1.0 / (1.0 + std::exp(-l)); }

/// The probabilities of a clamped log-odds grid: hit in (0.5, 1), miss in (0, 0.5), the lower
/// clamp in (0, miss], the upper in [hit, 1). Messages name `prefix` and the fields as the
/// options call them: `sonar.min_probability = 0.5: must be in (0, empty_probability]`.
[[nodiscard]] Status validate_probabilities(const char* prefix, const char* hit_name, double hit,
                                            const char* miss_name, double miss, double min,
                                            double max);

struct OccupancyOptions {
  /// P(occupied) given a hit; (0.5, 1). Each hit adds logit(0.7) = 0.847 to a cell's log-odds.
  double hit_probability = 0.7;
  /// P(occupied) given a miss; (0, 0.5). Each miss adds logit(0.4) = −0.405.
  double miss_probability = 0.4;
  /// Lower clamp of a cell's probability; (0, miss_probability].
  double min_probability = 0.12;
  /// Upper clamp; [hit_probability, 1).
  double max_probability = 0.97;
};

/// Messages name the field: `occupancy.hit_probability = 0.4: must be in (0.5, 1)`.
[[nodiscard]] Status validate(const OccupancyOptions& options);

/// What one update changed.
struct GridUpdateStats {
  int hits = 0;         ///< cells raised
  int misses = 0;       ///< cells lowered
  int newly_known = 0;  ///< cells observed for the first time
};

/// Clamped log-odds over world cells, NaN for a cell never observed (distinct from p = 0.5):
/// what the occupancy grid and the sonar grid (mapping/sonar.h) share.
class LogOddsGrid {
 public:
  /// Whether the cell was ever observed.
  [[nodiscard]] bool known(CellIndex c) const { return !std::isnan(cells_.get(c)); }
  /// The cell's log-odds; NaN when unknown.
  [[nodiscard]] float log_odds(CellIndex c) const { return cells_.get(c); }
  /// P(occupied), or nothing when unknown.
  [[nodiscard]] std::optional<double> probability(CellIndex c) const {
    const float l = cells_.get(c);
    if (std::isnan(l)) return std::nullopt;
    return inverse_logit(l);
  }
  /// Sets a cell's log-odds (clamped); NaN makes it unknown again. For readers and tests.
  void set_log_odds(CellIndex c, double log_odds);
  /// The box of every cell ever observed.
  [[nodiscard]] const CellBox& bounds() const { return cells_.bounds(); }
  /// Copies log-odds of `box` into `out` (box-sized; NaN = unknown; row 0 = bottom of the box).
  void copy_log_odds(const CellBox& box, ImageView<float> out) const {
    cells_.copy_box(box, out);
  }
  /// The cell size.
  [[nodiscard]] const GridGeometry& geometry() const { return geometry_; }

 protected:
  LogOddsGrid() : cells_(std::numeric_limits<float>::quiet_NaN()) {}
  /// Adds `other`'s log-odds cell by cell (unknown cells add nothing; an unknown cell of this
  /// grid starts from 0), then clamps with this grid's limits. The caller checks the geometry.
  void add_evidence(const LogOddsGrid& other);

  GridGeometry geometry_;
  float min_ = 0, max_ = 0;  // log-odds clamps
  SparseGrid<float> cells_;
};

/// Log-odds occupancy from the frames' hits and misses.
class OccupancyGrid : public LogOddsGrid {
 public:
  [[nodiscard]] static Expected<OccupancyGrid> create(const GridGeometry& geometry,
                                                      const OccupancyOptions& options = {});

  /// Applies one frame: each hit adds logit(hit_probability), each miss logit(miss_probability),
  /// starting from 0 for unknown cells, then clamps.
  GridUpdateStats update(const FrameCells& cells);


  /// Adds another grid's evidence (log-odds add, then clamp with this grid's limits; unknown
  /// cells add nothing). Fails when the resolutions differ.
  Status merge(const OccupancyGrid& other);

  /// The sensor model and clamps this grid was made with.
  [[nodiscard]] const OccupancyOptions& options() const { return options_; }
  /// Memory held by the cells, bytes (tiles × tile size).
  [[nodiscard]] std::size_t memory_bytes() const {
    return cells_.tile_count() * sizeof(float) * SparseGrid<float>::kTileSize *
           SparseGrid<float>::kTileSize;
  }

 private:
  OccupancyGrid() = default;
  OccupancyOptions options_;
  float hit_ = 0, miss_ = 0;  // log-odds
};

/// How many frames hit each cell (a frame counts once per cell).
class DetectionGrid {
 public:
  [[nodiscard]] static Expected<DetectionGrid> create(const GridGeometry& geometry);

  /// Adds one to every hit cell of the frame; misses are ignored.
  GridUpdateStats update(const FrameCells& cells);
  /// Frames that hit cell `c` (0 when never hit).
  [[nodiscard]] std::uint32_t hits(CellIndex c) const { return cells_.get(c); }
  /// Sets a cell's count (readers, tests); 0 leaves the cell in bounds() but undetected.
  void set_hits(CellIndex c, std::uint32_t count) { cells_.at(c) = count; }
  /// Union of detections: counts add (saturating). Fails when the resolutions differ.
  Status merge(const DetectionGrid& other);

  /// The box of every cell ever hit (or set).
  [[nodiscard]] const CellBox& bounds() const { return cells_.bounds(); }
  /// Copies the counts of `box` into `out` (box-sized; row 0 = bottom of the box).
  void copy_hits(const CellBox& box, ImageView<std::uint32_t> out) const {
    cells_.copy_box(box, out);
  }
  /// The cell size.
  [[nodiscard]] const GridGeometry& geometry() const { return geometry_; }

 private:
  DetectionGrid() = default;
  GridGeometry geometry_;
  SparseGrid<std::uint32_t> cells_;
};

}  // namespace stereomap::mapping
