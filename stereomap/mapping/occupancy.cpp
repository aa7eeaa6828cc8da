#include "stereomap/mapping/occupancy.h"

#include <algorithm>
#include <sstream>
#include <string>

namespace stereomap::mapping {

namespace {

Status same_geometry(const GridGeometry& a, const GridGeometry& b) {
  if (std::abs(a.resolution_mm - b.resolution_mm) > 1e-9 * a.resolution_mm) {
    std::ostringstream s;
    s << "cannot merge grids of " << b.resolution_mm << " mm cells into " << a.resolution_mm
      << " mm cells";
    return Status::error(s.str());
  }
  return Status::ok();
}

}  // namespace

Status validate_probabilities(const char* prefix, const char* hit_name, double hit,
                              const char* miss_name, double miss, double min, double max) {
  auto error = [&](const std::string& field, double v, const std::string& rule) {
    std::ostringstream s;
    s << prefix << "." << field << " = " << v << ": must be in " << rule;
    return Status::error(s.str());
  };
  const std::string h = hit_name, m = miss_name;
  if (!(hit > 0.5 && hit < 1)) return error(h, hit, "(0.5, 1)");
  if (!(miss > 0 && miss < 0.5)) return error(m, miss, "(0, 0.5)");
  if (!(min > 0 && min <= miss)) return error("min_probability", min, "(0, " + m + "]");
  if (!(max >= hit && max < 1)) return error("max_probability", max, "[" + h + ", 1)");
  return Status::ok();
}

Status validate(const OccupancyOptions& o) {
  return validate_probabilities("occupancy", "hit_probability", o.hit_probability,
                                "miss_probability", o.miss_probability, o.min_probability,
                                o.max_probability);
}

Expected<OccupancyGrid> OccupancyGrid::create(const GridGeometry& geometry,
                                              const OccupancyOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(geometry));
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  OccupancyGrid g;
  g.geometry_ = geometry;
  g.options_ = options;
  g.hit_ = static_cast<float>(logit(options.hit_probability));
  g.miss_ = static_cast<float>(logit(options.miss_probability));
  g.min_ = static_cast<float>(logit(options.min_probability));
  g.max_ = static_cast<float>(logit(options.max_probability));
  return g;
}

GridUpdateStats OccupancyGrid::update(const FrameCells& frame) {
  GridUpdateStats stats;
  // FrameCells holds each cell once and no miss is also a hit, so every cell changes once.
  auto apply = [&](CellIndex c, float delta) {
    float& l = cells_.at(c);
    if (std::isnan(l)) {
      l = 0.0f;
      ++stats.newly_known;
    }
    l = std::clamp(l + delta, min_, max_);
  };
  for (CellIndex c : frame.hits) apply(c, hit_);
  for (CellIndex c : frame.misses) apply(c, miss_);
  stats.hits = static_cast<int>(frame.hits.size());
  stats.misses = static_cast<int>(frame.misses.size());
  return stats;
}

void LogOddsGrid::set_log_odds(CellIndex c, double log_odds) {
  float& l = cells_.at(c);
  l = std::isnan(log_odds) ? std::numeric_limits<float>::quiet_NaN()
                           : std::clamp(static_cast<float>(log_odds), min_, max_);
}

void LogOddsGrid::add_evidence(const LogOddsGrid& other) {
  // A grid merged with itself doubles its evidence; read from a copy to keep iteration sane.
  std::optional<SparseGrid<float>> copy;
  if (&other == this) copy.emplace(cells_);
  (copy ? *copy : other.cells_).for_each_cell([&](CellIndex c, float l) {
    if (std::isnan(l)) return;
    float& mine = cells_.at(c);
    mine = std::clamp((std::isnan(mine) ? 0.0f : mine) + l, min_, max_);
  });
}

Status OccupancyGrid::merge(const OccupancyGrid& other) {
  STEREOMAP_RETURN_IF_ERROR(same_geometry(geometry_, other.geometry_));
  add_evidence(other);
  return Status::ok();
}

Expected<DetectionGrid> DetectionGrid::create(const GridGeometry& geometry) {
  STEREOMAP_RETURN_IF_ERROR(validate(geometry));
  DetectionGrid g;
  g.geometry_ = geometry;
  return g;
}

GridUpdateStats DetectionGrid::update(const FrameCells& frame) {
  GridUpdateStats stats;
  for (CellIndex c : frame.hits) {
    std::uint32_t& n = cells_.at(c);
    if (n == 0) ++stats.newly_known;
    if (n != std::numeric_limits<std::uint32_t>::max()) ++n;
  }
  stats.hits = static_cast<int>(frame.hits.size());
  return stats;
}

Status DetectionGrid::merge(const DetectionGrid& other) {
  STEREOMAP_RETURN_IF_ERROR(same_geometry(geometry_, other.geometry_));
  if (&other == this) {
    const DetectionGrid copy = other;
    return merge(copy);
  }
  other.cells_.for_each_cell([&](CellIndex c, std::uint32_t n) {
    if (n == 0) return;
    std::uint32_t& mine = cells_.at(c);
    const std::uint64_t sum = static_cast<std::uint64_t>(mine) + n;
    mine = static_cast<std::uint32_t>(
        std::min<std::uint64_t>(sum, std::numeric_limits<std::uint32_t>::max()));
  });
  return Status::ok();
}

}  // namespace stereomap::mapping
