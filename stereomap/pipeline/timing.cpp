#include "stereomap/pipeline/timing.h"

#include <algorithm>
#include <cmath>

namespace stereomap::pipeline {

double percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(samples.size()));
  const auto index = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(samples.size()))) - 1;
  return samples[index];
}

std::map<std::string, TimingSummary> StageTimings::summarize() const {
  std::map<std::string, TimingSummary> out;
  for (const auto& [name, h] : stages_) {
    TimingSummary s;
    s.count = h.count();
    s.mean_ms = h.mean();
    s.p50_ms = h.percentile(50);
    s.p99_ms = h.percentile(99);
    out[name] = s;
  }
  return out;
}

}  // namespace stereomap::pipeline
