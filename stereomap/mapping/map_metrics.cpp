#include "stereomap/mapping/map_metrics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace stereomap::mapping {

namespace {

std::string mm_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string label(const CellMap& m, const char* fallback) {
  return m.name.empty() ? std::string(fallback) : m.name;
}

// Resolutions agree to a millionth: YAML files round-trip metres with ten digits.
Status same_resolution(const CellMap& a, const char* a_name, const CellMap& b, const char* b_name) {
  if (std::abs(a.resolution_mm - b.resolution_mm) <= 1e-6 * b.resolution_mm) return Status::ok();
  return Status::error(label(a, a_name) + ": resolution " + mm_text(a.resolution_mm) +
                       " mm differs from " + mm_text(b.resolution_mm) + " mm of " +
                       label(b, b_name) + ": maps of different resolutions cannot be compared");
}

// The maps of one evaluation copied into rasters over the union of their extents, so every
// rule below is a plain loop over row pointers. One byte per cell and map.
class Frame {
 public:
  static Expected<Frame> over(const CellBox& box) {
    STEREOMAP_RETURN_IF_ERROR(check_map_span(box, kEvalBytesPerCell, "the maps together"));
    Frame f;
    f.box_ = box;
    return f;
  }

  // A 0/1 raster over the frame: 1 where `map` has `state`.
  [[nodiscard]] Image<std::uint8_t> mask(const CellMap& map, CellState state) const {
    Image<std::uint8_t> out(box_.width(), box_.height(), 0);
    const CellBox b = map.box();
    for (int y = std::max(b.min_y, box_.min_y); y <= std::min(b.max_y, box_.max_y); ++y) {
      const CellState* src = map.cells.row(y - map.origin.y);
      std::uint8_t* dst = out.row(y - box_.min_y);
      for (int x = std::max(b.min_x, box_.min_x); x <= std::min(b.max_x, box_.max_x); ++x) {
        dst[x - box_.min_x] = src[x - map.origin.x] == state ? 1 : 0;
      }
    }
    return out;
  }

  [[nodiscard]] const CellBox& box() const { return box_; }

 private:
  CellBox box_;
};

// 1 where `mask` or one of its 8 neighbours is 1: "a cell of the mask within one cell".
Image<std::uint8_t> dilate_3x3(const Image<std::uint8_t>& mask) {
  const int w = mask.width(), h = mask.height();
  // Rows first (max over x−1..x+1), then columns over the row result.
  Image<std::uint8_t> rows(w, h, 0), out(w, h, 0);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.row(y);
    std::uint8_t* r = rows.row(y);
    for (int x = 0; x < w; ++x) {
      r[x] = static_cast<std::uint8_t>(m[x] | (x > 0 ? m[x - 1] : 0) | (x + 1 < w ? m[x + 1] : 0));
    }
  }
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* below = y > 0 ? rows.row(y - 1) : nullptr;
    const std::uint8_t* mid = rows.row(y);
    const std::uint8_t* above = y + 1 < h ? rows.row(y + 1) : nullptr;
    std::uint8_t* o = out.row(y);
    for (int x = 0; x < w; ++x) {
      o[x] = static_cast<std::uint8_t>(mid[x] | (below ? below[x] : 0) | (above ? above[x] : 0));
    }
  }
  return out;
}

double ratio(long num, long den) {
  return den > 0 ? static_cast<double>(num) / static_cast<double>(den) : kNoValue;
}

// F1 as the harmonic mean of the two rates of one matching rule. Within one cell the two
// numerators count different things (detections near truth, truth near detections), so the
// TP/FP/FN form does not apply; nothing detected means nothing found, F1 = 0.
double f1_of(double precision, double recall) {
  if (std::isnan(recall)) return kNoValue;
  if (std::isnan(precision)) return 0.0;
  if (precision + recall <= 0.0) return 0.0;
  return 2.0 * precision * recall / (precision + recall);
}

void finish(OccupiedScore& s, long detected, long visible) {
  s.precision = ratio(s.correct_detections, detected);
  s.recall = ratio(s.recalled_truth, visible);
  s.f1 = f1_of(s.precision, s.recall);
}

// One line of Felzenszwalb & Huttenlocher's transform (Theory of Computing 8, 2012, alg. 1):
// d[q] = min over p of (q − p)² + f[p], the lower envelope of the parabolas rooted at each p.
// v holds the envelope's parabolas, z the boundaries between them.
void envelope_1d(const double* f, int n, std::ptrdiff_t f_step, double* d, std::ptrdiff_t d_step,
                 std::vector<int>& v, std::vector<double>& z) {
  auto fv = [&](int p) { return f[p * f_step]; };
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  // Where the parabola of q overtakes that of p. The features' 0 and the others' huge value
  // keep every s finite, so the search never passes z[0] = −∞.
  auto cross = [&](int q, int p) {
    return ((fv(q) + static_cast<double>(q) * q) - (fv(p) + static_cast<double>(p) * p)) /
           (2.0 * (q - p));
  };
  for (int q = 1; q < n; ++q) {
    double s = cross(q, v[static_cast<std::size_t>(k)]);
    while (s <= z[static_cast<std::size_t>(k)]) {
      --k;
      s = cross(q, v[static_cast<std::size_t>(k)]);
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<std::size_t>(k) + 1] < q) ++k;
    const int p = v[static_cast<std::size_t>(k)];
    d[q * d_step] = static_cast<double>(q - p) * (q - p) + fv(p);
  }
}

}  // namespace

void squared_distance_transform(ImageView<const std::uint8_t> is_feature, Image<double>& out) {
  const int w = is_feature.width(), h = is_feature.height();
  out.resize(w, h);
  if (w == 0 || h == 0) return;
  Image<double> f(w, h), cols(w, h);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = is_feature.row(y);
    double* dst = f.row(y);
    for (int x = 0; x < w; ++x) dst[x] = src[x] != 0 ? 0.0 : kNoFeatureSquared;
  }
  const int n = std::max(w, h);
  std::vector<int> v(static_cast<std::size_t>(n));
  std::vector<double> z(static_cast<std::size_t>(n) + 1);
  // Columns, then rows over the column result: the squared distance is separable.
  for (int x = 0; x < w; ++x) envelope_1d(f.data() + x, h, w, cols.data() + x, w, v, z);
  for (int y = 0; y < h; ++y) envelope_1d(cols.row(y), w, 1, out.row(y), 1, v, z);
}

std::vector<CellIndex> doorway_cells(const Doorway& doorway, double resolution_mm) {
  const Point2 a = doorway.a_mm, b = doorway.b_mm;
  const double r = resolution_mm;
  const int i0 = static_cast<int>(std::floor(std::min(a.x, b.x) / r)) - 1;
  const int i1 = static_cast<int>(std::floor(std::max(a.x, b.x) / r)) + 1;
  const int j0 = static_cast<int>(std::floor(std::min(a.y, b.y) / r)) - 1;
  const int j1 = static_cast<int>(std::floor(std::max(a.y, b.y) / r)) + 1;
  std::vector<CellIndex> cells;
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      // Liang–Barsky: clip the parameter range [0, 1] of a + t·(b − a) to the closed square.
      double t0 = 0.0, t1 = 1.0;
      bool hit = true;
      const double d[2] = {b.x - a.x, b.y - a.y};
      const double start[2] = {a.x, a.y};
      const double lo[2] = {i * r, j * r};
      const double hi[2] = {(i + 1) * r, (j + 1) * r};
      for (int axis = 0; axis < 2 && hit; ++axis) {
        if (d[axis] == 0.0) {
          hit = start[axis] >= lo[axis] && start[axis] <= hi[axis];
          continue;
        }
        double ta = (lo[axis] - start[axis]) / d[axis];
        double tb = (hi[axis] - start[axis]) / d[axis];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit) cells.push_back({i, j});
    }
  }
  return cells;
}

Expected<MapScores> evaluate_map(const CellMap& run, const GroundTruthMaps& truth) {
  STEREOMAP_RETURN_IF_ERROR(
      same_resolution(truth.visible, "the visible ground truth", truth.full, "the ground truth"));
  STEREOMAP_RETURN_IF_ERROR(same_resolution(run, "the run map", truth.full, "the ground truth"));
  const CellBox box = run.box().united(truth.full.box()).united(truth.visible.box());
  MapScores s;
  if (box.empty()) return s;
  auto frame = Frame::over(box);
  if (!frame) return frame.status();
  // Every score is computed over the union of the maps' extents, so two small maps far apart
  // (an origin off by kilometres) would buy work over the empty space between them: 13.5 s and
  // 1.1 GB for two 4×3 maps 570 m apart. Past kEvalAnySpanCells the union must be mostly map.
  const auto cells = [](const CellMap& m) {
    return static_cast<double>(m.cells.width()) * static_cast<double>(m.cells.height());
  };
  const double span = static_cast<double>(box.width()) * static_cast<double>(box.height());
  const double mapped = cells(run) + cells(truth.full) + cells(truth.visible);
  if (span > kEvalAnySpanCells && span > kEvalMaxSpanPerMapCell * mapped) {
    return Status::error(run.name + " and " + truth.full.name + ": together they span " +
                         std::to_string(box.width()) + " × " + std::to_string(box.height()) +
                         " cells, more than " + std::to_string(kEvalMaxSpanPerMapCell) +
                         " times the maps' own cells (are their origins in the same frame?)");
  }
  const Image<std::uint8_t> det = frame->mask(run, CellState::kOccupied);
  const Image<std::uint8_t> run_free = frame->mask(run, CellState::kFree);
  const Image<std::uint8_t> wall = frame->mask(truth.full, CellState::kOccupied);
  const Image<std::uint8_t> floor = frame->mask(truth.full, CellState::kFree);
  const Image<std::uint8_t> seen = frame->mask(truth.visible, CellState::kOccupied);
  const Image<std::uint8_t> near_wall = dilate_3x3(wall);
  const Image<std::uint8_t> near_det = dilate_3x3(det);
  Image<double> d2;
  squared_distance_transform(wall.view(), d2);

  std::vector<double> distances;
  for (int y = 0; y < box.height(); ++y) {
    const std::uint8_t *dr = det.row(y), *fr = run_free.row(y), *wr = wall.row(y),
                       *flr = floor.row(y), *sr = seen.row(y), *nw = near_wall.row(y),
                       *nd = near_det.row(y);
    const double* dist = d2.row(y);
    for (int x = 0; x < box.width(); ++x) {
      s.true_occupied_cells += wr[x];
      s.visible_occupied_cells += sr[x];
      if (sr[x] != 0) {
        s.exact.recalled_truth += dr[x];
        s.within_one_cell.recalled_truth += nd[x];
      }
      if (dr[x] != 0) {
        ++s.detected_cells;
        s.exact.correct_detections += wr[x];
        s.within_one_cell.correct_detections += nw[x];
        // Without a true obstacle anywhere there is no distance to report.
        if (dist[x] < kNoFeatureSquared)
          distances.push_back(std::sqrt(dist[x]) * run.resolution_mm);
        if (wr[x] == 0) {
          ++s.false_positives.total;
          FalsePositives& fp = s.false_positives;
          if (flr[x] != 0) {
            ++(nw[x] != 0 ? fp.free_near_obstacle : fp.free_floor_band);
          } else {
            ++(nw[x] != 0 ? fp.outside_near_obstacle : fp.outside_far);
          }
        }
      }
      s.free_space.run_free += fr[x];
      s.free_space.true_free += flr[x];
      s.free_space.both += fr[x] & flr[x];
      s.free_space.on_obstacles += fr[x] & wr[x];
    }
  }
  finish(s.exact, s.detected_cells, s.visible_occupied_cells);
  finish(s.within_one_cell, s.detected_cells, s.visible_occupied_cells);

  if (!distances.empty()) {
    double sum = 0;
    for (double d : distances) sum += d;
    s.distance.mean_mm = sum / static_cast<double>(distances.size());
    // Nearest rank: the smallest distance that at least 95 % of the detections do not exceed.
    const auto rank =
        static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(distances.size())));
    const auto nth = distances.begin() + static_cast<std::ptrdiff_t>(rank - 1);
    std::nth_element(distances.begin(), nth, distances.end());
    s.distance.p95_mm = *nth;
    s.distance.max_mm = *std::max_element(nth, distances.end());
  }

  FreeSpaceScore& fs = s.free_space;
  fs.iou = ratio(fs.both, fs.run_free + fs.true_free - fs.both);
  fs.precision = ratio(fs.both, fs.run_free);

  for (const Doorway& door : truth.doorways) {
    DoorwayResult r;
    r.doorway = door;
    for (CellIndex c : doorway_cells(door, truth.full.resolution_mm)) {
      // The jambs: cells the wall beside the opening touches are the wall's, not the doorway's.
      if (truth.full.at(c) == CellState::kOccupied) continue;
      ++r.cells;
      const CellState state = run.at(c);
      r.occupied_cells += state == CellState::kOccupied ? 1 : 0;
      r.free_cells += state == CellState::kFree ? 1 : 0;
      // Seen: floor was seen in the opening or just beyond it (through it, on either side).
      bool floor_seen = false;
      for (int dy = -kDoorwaySeenCells; dy <= kDoorwaySeenCells && !floor_seen; ++dy) {
        for (int dx = -kDoorwaySeenCells; dx <= kDoorwaySeenCells && !floor_seen; ++dx) {
          floor_seen = truth.visible.at({c.x + dx, c.y + dy}) == CellState::kFree;
        }
      }
      r.seen_cells += floor_seen ? 1 : 0;
    }
    if (r.cells > 0 && r.seen_cells == 0) {
      r.state = DoorwayState::kUnseen;
      ++s.doorways_unseen;
    } else if (r.cells > 0) {
      r.state = r.occupied_cells == 0 ? DoorwayState::kOpen : DoorwayState::kClosed;
      ++s.doorways_evaluated;
      s.doorways_open += r.state == DoorwayState::kOpen ? 1 : 0;
    }
    s.doorways.push_back(r);
  }
  return s;
}

Expected<DetectionRate> detection_rate(const CellMap& vision, const CellMap& sonar) {
  STEREOMAP_RETURN_IF_ERROR(same_resolution(vision, "the vision map", sonar, "the sonar map"));
  DetectionRate r;
  const CellBox box = vision.box().united(sonar.box());
  if (box.empty()) return r;
  auto frame = Frame::over(box);
  if (!frame) return frame.status();
  const Image<std::uint8_t> wall = frame->mask(sonar, CellState::kOccupied);
  const Image<std::uint8_t> det = frame->mask(vision, CellState::kOccupied);
  const Image<std::uint8_t> near_det = dilate_3x3(det);
  for (int y = 0; y < box.height(); ++y) {
    const std::uint8_t *wr = wall.row(y), *dr = det.row(y), *nd = near_det.row(y);
    for (int x = 0; x < box.width(); ++x) {
      if (wr[x] == 0) continue;
      ++r.sonar_cells;
      r.marked_exact += dr[x];
      r.marked_within_one_cell += nd[x];
    }
  }
  r.exact = ratio(r.marked_exact, r.sonar_cells);
  r.within_one_cell = ratio(r.marked_within_one_cell, r.sonar_cells);
  return r;
}

}  // namespace stereomap::mapping
