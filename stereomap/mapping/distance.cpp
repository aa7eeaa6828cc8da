#include "stereomap/mapping/distance.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include "stereomap/core/number_text.h"

namespace stereomap::mapping {

namespace {

// 1 ft = 304.8 mm exactly.
constexpr double kMmPerFoot = 304.8;

}  // namespace

Status validate(const DistanceModelOptions& o) {
  switch (o.kind) {
    case DistanceModelKind::kTable: {
      if (o.table_mm.empty() || o.table_mm.size() > static_cast<std::size_t>(kMaxDisparityLevel)) {
        return Status::error("distance.table_mm: has " + std::to_string(o.table_mm.size()) +
                             " entries: must have 1 to 255 (one per disparity level from 1)");
      }
      for (std::size_t i = 0; i < o.table_mm.size(); ++i) {
        const double v = o.table_mm[i];
        if (!std::isfinite(v) || v <= 0) {
          return Status::error("distance.table_mm[" + std::to_string(i) + "] = " + number_text(v) +
                               ": must be a finite range > 0 in mm");
        }
        // A larger disparity is a nearer object; a rising table is almost always swapped columns.
        if (i > 0 && v > o.table_mm[i - 1]) {
          return Status::error("distance.table_mm[" + std::to_string(i) + "] = " + number_text(v) +
                               ": must not exceed the previous level's " + number_text(o.table_mm[i - 1]) +
                               " (range falls as disparity grows)");
        }
      }
      return Status::ok();
    }
    case DistanceModelKind::kPinhole:
      if (!std::isfinite(o.focal_baseline_px_mm) || o.focal_baseline_px_mm <= 0 ||
          o.focal_baseline_px_mm > 1e9) {
        return Status::error("distance.focal_baseline_px_mm = " + number_text(o.focal_baseline_px_mm) +
                             ": must be in (0, 1e9] (f in pixels times baseline in mm)");
      }
      if (!std::isfinite(o.disparity_offset_px) || std::abs(o.disparity_offset_px) > 255) {
        return Status::error("distance.disparity_offset_px = " + number_text(o.disparity_offset_px) +
                             ": must be in [-255, 255]");
      }
      return Status::ok();
  }
  return Status::error("distance.kind: unknown model");
}

DistanceModelOptions thesis_distance_table() {
  DistanceModelOptions o;
  o.kind = DistanceModelKind::kTable;
  for (int level = 1; level <= 20; ++level) {
    const double feet = 10.6 - 0.4 * (level - 1);
    o.table_mm.push_back(feet * kMmPerFoot);
  }
  return o;
}

DistanceModelOptions pinhole_distance(const StereoRig& rig, double d0_px) {
  DistanceModelOptions o;
  o.kind = DistanceModelKind::kPinhole;
  o.focal_baseline_px_mm = rig.intrinsics.fx * rig.baseline_mm;
  o.disparity_offset_px = d0_px;
  return o;
}

Expected<DistanceModel> DistanceModel::create(const DistanceModelOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  DistanceModel m;
  m.options_ = options;
  for (int level = 1; level <= kMaxDisparityLevel; ++level) {
    double r = 0;
    if (options.kind == DistanceModelKind::kTable) {
      if (static_cast<std::size_t>(level) <= options.table_mm.size()) {
        r = options.table_mm[static_cast<std::size_t>(level - 1)];
      }
    } else {
      const double d = level + options.disparity_offset_px;
      if (d > 0) r = options.focal_baseline_px_mm / d;
    }
    m.range_[static_cast<std::size_t>(level)] = r;
  }
  return m;
}

std::optional<double> DistanceModel::range_at_mm(double disparity_px) const {
  if (!(disparity_px > 0) || !(disparity_px <= kMaxDisparityLevel)) return std::nullopt;
  const double whole = std::floor(disparity_px);
  if (whole == disparity_px) return range_mm(static_cast<int>(whole));
  if (options_.kind == DistanceModelKind::kPinhole) {
    const double d = disparity_px + options_.disparity_offset_px;
    if (!(d > 0)) return std::nullopt;
    return options_.focal_baseline_px_mm / d;
  }
  const auto lo = range_mm(static_cast<int>(whole));
  const auto hi = range_mm(static_cast<int>(whole) + 1);
  if (!lo || !hi) return std::nullopt;
  const double t = disparity_px - whole;
  return *lo + t * (*hi - *lo);
}

DistanceModelOptions DistanceFit::as_pinhole() const {
  DistanceModelOptions o;
  o.kind = DistanceModelKind::kPinhole;
  o.focal_baseline_px_mm = focal_baseline_px_mm;
  o.disparity_offset_px = disparity_offset_px;
  return o;
}

Expected<DistanceFit> fit_distance(std::span<const DistanceSample> samples) {
  if (samples.size() < 2) {
    return Status::error("samples: " + std::to_string(samples.size()) +
                         " given: need at least 2 (disparity, distance) pairs");
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const DistanceSample& s = samples[i];
    if (!std::isfinite(s.disparity_px) || s.disparity_px < 0 || s.disparity_px > 1e4) {
      return Status::error("sample " + std::to_string(i + 1) + ": disparity " +
                           number_text(s.disparity_px) + ": must be in [0, 10000] px");
    }
    if (!std::isfinite(s.distance_mm) || s.distance_mm <= 0) {
      return Status::error("sample " + std::to_string(i + 1) + ": distance " +
                           number_text(s.distance_mm) + ": must be a finite distance > 0");
    }
  }
  // Centred sums keep the normal equations well conditioned (disparities are ~1..255 and
  // inverse distances ~1e-4).
  const double n = static_cast<double>(samples.size());
  double mean_d = 0, mean_w = 0;
  for (const DistanceSample& s : samples) {
    mean_d += s.disparity_px;
    mean_w += 1.0 / s.distance_mm;
  }
  mean_d /= n;
  mean_w /= n;
  double sdd = 0, sdw = 0;
  for (const DistanceSample& s : samples) {
    const double dd = s.disparity_px - mean_d;
    sdd += dd * dd;
    sdw += dd * (1.0 / s.distance_mm - mean_w);
  }
  if (!(sdd > 0)) {
    return Status::error("samples: all have disparity " + number_text(mean_d) +
                         ": need at least two different disparities");
  }
  const double slope = sdw / sdd;  // 1 / (f·B)
  const double intercept = mean_w - slope * mean_d;
  if (!(slope > 0)) {
    return Status::error("samples: distance does not fall as disparity grows (fitted slope " +
                         number_text(slope) + " per px): check the column order");
  }
  DistanceFit fit;
  fit.focal_baseline_px_mm = 1.0 / slope;
  fit.disparity_offset_px = intercept / slope;
  auto model = [&](double d) {
    const double den = d + fit.disparity_offset_px;
    return den > 0 ? fit.focal_baseline_px_mm / den : INFINITY;
  };
  double sum_sq = 0;
  std::map<int, std::pair<int, double>> by_level;  // level -> (count, sum of distances)
  for (const DistanceSample& s : samples) {
    const double r = s.distance_mm - model(s.disparity_px);
    fit.residual_mm.push_back(r);
    sum_sq += r * r;
    fit.max_abs_residual_mm = std::max(fit.max_abs_residual_mm, std::abs(r));
    auto& [count, sum] = by_level[static_cast<int>(std::lround(s.disparity_px))];
    ++count;
    sum += s.distance_mm;
  }
  fit.rms_residual_mm = std::sqrt(sum_sq / n);
  for (const auto& [level, acc] : by_level) {
    DistanceFitLevel row;
    row.level = level;
    row.samples = acc.first;
    row.measured_mean_mm = acc.second / acc.first;
    row.model_mm = model(level);
    row.residual_mm = row.measured_mean_mm - row.model_mm;
    fit.levels.push_back(row);
  }
  return fit;
}

}  // namespace stereomap::mapping
