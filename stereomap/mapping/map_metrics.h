#pragma once
// How good is a map? Scores of a run's occupancy raster against the simulator's ground truth
// (gt/map: every wall and box; gt/visible: what the camera could have seen), and the thesis's
// own measure, the detection rate of the vision map against the sonar map of the same run.
// Definitions (also in docs/accuracy.md, "Map metrics"):
//   precision  share of the run's occupied cells that are occupied in gt/map;
//   recall     share of gt/visible's occupied cells that the run marks occupied;
//   "within one cell": a detection counts when a true occupied cell lies in its 3×3
//     neighbourhood, a visible true cell is recalled when a detection lies in its 3×3;
//   distance   Euclidean, cell centre to cell centre, from each detection to the nearest
//     occupied cell of gt/map (exact distance transform), in mm;
//   false positives: detections on cells gt/map does not mark occupied, split by whether the cell
//     is true free space and whether a true obstacle lies in its 3×3 neighbourhood; on free
//     space with no obstacle near is the floor band (only floor was there to be seen);
//   free-space IoU of the run's free cells with gt/map's free cells (the floor inside the walls);
//   doorways: open when no cell of the opening is occupied in the run, judged only for doorways
//     the camera saw through: gt/visible has floor in the opening or within kDoorwaySeenCells
//     of it (through the opening the camera sees the floor behind); the others are unseen.
// All rasters are aligned by world cell (contracts.md), so maps of different extents and
// origins compare cell by cell; maps of different resolutions cannot be compared.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "stereomap/core/geometry.h"
#include "stereomap/core/image.h"
#include "stereomap/core/status.h"
#include "stereomap/mapping/grid.h"

namespace stereomap::mapping {

/// What a map says about a cell, read the way ROS map_server reads a trinary map.
enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

/// A trinary raster over world cells: cells(x, y) is world cell (origin.x + x, origin.y + y),
/// so row 0 is the bottom (y up), as in io::RosMap.
struct CellMap {
  Image<CellState> cells;
  CellIndex origin;              ///< world cell of cells(0, 0)
  double resolution_mm = 100.0;  ///< cell side, mm; must match the maps it is compared with
  std::string name;              ///< where it came from (a file name), for messages

  /// The world cells covered (empty when the raster is).
  [[nodiscard]] CellBox box() const {
    if (cells.empty()) return {};
    return {origin.x, origin.y, origin.x + cells.width() - 1, origin.y + cells.height() - 1};
  }
  /// The state of world cell `c`; kUnknown outside the raster.
  [[nodiscard]] CellState at(CellIndex c) const {
    const int x = c.x - origin.x, y = c.y - origin.y;
    if (x < 0 || y < 0 || x >= cells.width() || y >= cells.height()) return CellState::kUnknown;
    return cells(x, y);
  }
};

/// A doorway's opening on the floor plan (gt/doorways.csv): the segment between its jambs.
struct Doorway {
  int wall = -1;  ///< index of the scene wall it is cut into
  Point2 a_mm;    ///< one end, world mm
  Point2 b_mm;    ///< the other end
};

/// The ground truth of a simulated run (a data set's gt/ folder).
struct GroundTruthMaps {
  CellMap full;     ///< gt/map: occupied = every wall and box; free = floor inside the walls
  CellMap visible;  ///< gt/visible: occupied = obstacle cells the camera's rays hit in range
  std::vector<Doorway> doorways;
};

inline constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// Precision, recall and F1 of occupied cells under one matching rule (exact or within one cell).
struct OccupiedScore {
  long correct_detections =
      0;                    ///< detections matching a true occupied cell (precision's numerator)
  long recalled_truth = 0;  ///< visible true cells matched by a detection (recall's numerator)
  double precision = kNoValue;  ///< [0, 1]; NaN when the run has no occupied cell
  double recall = kNoValue;     ///< [0, 1]; NaN when gt/visible has no occupied cell
  double f1 = kNoValue;         ///< harmonic mean; 0 when nothing was detected; NaN without recall
};

/// Distances from the run's occupied cells to the nearest true occupied cell.
struct DistanceScore {
  double mean_mm = kNoValue;  ///< NaN when the run or gt/map has no occupied cell
  double p95_mm = kNoValue;   ///< 95th percentile, nearest rank (value at rank ⌈0.95·n⌉)
  double max_mm = kNoValue;
};

/// The run's occupied cells that are not occupied in gt/map, by where they lie: on the true
/// floor or not, and next to a true obstacle (one in the 3×3 neighbourhood: a wall drawn a cell
/// off) or not (a gross error: a floor detection, or a range far too long).
struct FalsePositives {
  long total = 0;                  ///< = the sum of the four below
  long free_floor_band = 0;        ///< on true free space, no true obstacle within one cell
  long free_near_obstacle = 0;     ///< on true free space, a true obstacle within one cell
  long outside_near_obstacle = 0;  ///< off the true free space (behind a wall), next to an obstacle
  long outside_far = 0;            ///< off the true free space, no true obstacle within one cell
};

/// The run's free cells against gt/map's free cells.
struct FreeSpaceScore {
  long run_free = 0;      ///< cells the run marks free
  long true_free = 0;     ///< cells gt/map marks free
  long both = 0;          ///< free in both
  long on_obstacles = 0;  ///< free in the run, occupied in gt/map (a planner would drive in)
  double iou = kNoValue;  ///< both / (run_free + true_free − both); NaN when both sets are empty
  double precision = kNoValue;  ///< both / run_free; NaN when the run marks nothing free
};

/// Whether a doorway was left open in the run's map.
enum class DoorwayState {
  kOpen,          ///< no cell of the opening is occupied in the run
  kClosed,        ///< at least one is
  kNotEvaluable,  ///< the opening has no cell of its own (every cell it touches is a jamb)
  kUnseen,        ///< the camera never saw through it: no free gt/visible cell near its cells
};

/// How far from an opening's cells (Chebyshev, cells) seen floor counts as seeing through it.
inline constexpr int kDoorwaySeenCells = 3;

/// One doorway's result.
struct DoorwayResult {
  Doorway doorway;
  int cells = 0;           ///< cells of the opening: touched by its segment, not occupied in gt/map
  int occupied_cells = 0;  ///< of those, occupied in the run
  int free_cells = 0;      ///< of those, free in the run
  int seen_cells = 0;      ///< of those, with a free gt/visible cell within kDoorwaySeenCells
  DoorwayState state = DoorwayState::kNotEvaluable;
};

/// Everything evaluate_map() measures for one run map.
struct MapScores {
  long detected_cells = 0;          ///< occupied cells of the run map
  long true_occupied_cells = 0;     ///< occupied cells of gt/map
  long visible_occupied_cells = 0;  ///< occupied cells of gt/visible
  OccupiedScore exact;
  OccupiedScore within_one_cell;
  DistanceScore distance;
  FalsePositives false_positives;
  FreeSpaceScore free_space;
  std::vector<DoorwayResult> doorways;  ///< in the order of GroundTruthMaps::doorways
  int doorways_open = 0;
  int doorways_evaluated = 0;  ///< open + closed (unseen and not-evaluable ones left out)
  int doorways_unseen = 0;
};

/// The union of the maps' extents that evaluate_map() accepts whatever it holds (measured: 0.5 s
/// per map scored, release build), and, past it, how many times the maps' own cells it may span.
inline constexpr double kEvalAnySpanCells = 1 << 20;
inline constexpr int kEvalMaxSpanPerMapCell = 16;

/// Scores `run` against `truth` (definitions in the header comment). Fails when the maps'
/// resolutions differ (the message names both maps), when together they span more than
/// check_map_span() allows at kEvalBytesPerCell, or more than kEvalAnySpanCells cells and more
/// than kEvalMaxSpanPerMapCell times their own cells (maps far apart: docs/formats.md#limits).
[[nodiscard]] Expected<MapScores> evaluate_map(const CellMap& run, const GroundTruthMaps& truth);

/// The thesis's detection rate (§4.2, §4.4): the share of the sonar map's occupied ("wall")
/// cells that the vision map also marks occupied.
struct DetectionRate {
  long sonar_cells = 0;             ///< occupied cells of the sonar map
  long marked_exact = 0;            ///< of those, occupied in the vision map
  long marked_within_one_cell = 0;  ///< of those, with a vision detection in their 3×3
  double exact = kNoValue;          ///< marked_exact / sonar_cells; NaN without sonar cells
  double within_one_cell = kNoValue;
};

/// Detection rate of `vision` against `sonar`; fails when their resolutions differ.
[[nodiscard]] Expected<DetectionRate> detection_rate(const CellMap& vision, const CellMap& sonar);

/// Cells of the opening of `doorway` at `resolution_mm`: every cell whose closed square the
/// segment touches (so an opening on a cell boundary takes the cells on both sides, as gt/map
/// marks a wall there on both sides), in row-major order from the lowest y.
std::vector<CellIndex> doorway_cells(const Doorway& doorway, double resolution_mm);

/// Squared Euclidean distance, in cells², from each cell of a width×height raster to the
/// nearest cell where `is_feature` is nonzero; `out` receives width·height values
/// (kNoFeatureSquared or more everywhere when the raster has no feature). Exact: Felzenszwalb
/// and Huttenlocher's lower envelope of parabolas, one pass per column and one per row,
/// O(width·height).
void squared_distance_transform(ImageView<const std::uint8_t> is_feature, Image<double>& out);

/// The squared distance squared_distance_transform() reports when there is no feature.
inline constexpr double kNoFeatureSquared = 1e30;

}  // namespace stereomap::mapping
