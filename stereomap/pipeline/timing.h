#pragma once
// Per-stage timing statistics for summary.json: mean, median and 99th percentile.

#include <map>
#include <string>
#include <vector>

#include "stereomap/core/histogram.h"

namespace stereomap::pipeline {

struct TimingSummary {
  double mean_ms = 0.0;
  double p50_ms = 0.0;
  double p99_ms = 0.0;
  long count = 0;
};

/// Collects one duration per frame for each named stage, in fixed memory (a LogHistogram each:
/// percentiles within 0.5 %, the mean exact), however long the run.
class StageTimings {
 public:
  void add(const std::string& stage, double ms) { stages_[stage].add(ms); }
  /// Summaries by stage name (nearest-rank percentiles).
  [[nodiscard]] std::map<std::string, TimingSummary> summarize() const;

 private:
  std::map<std::string, LogHistogram> stages_;
};

/// Nearest-rank percentile (p in [0, 100]) of unsorted samples, exactly; 0 for none.
double percentile(std::vector<double> samples, double p);

}  // namespace stereomap::pipeline
