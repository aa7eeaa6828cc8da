#include "stereomap/pipeline/timing.h"

#include <algorithm>
#include <cmath>
#include <numeric>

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
  for (const auto& [name, v] : samples_) {
    TimingSummary s;
    s.count = static_cast<long>(v.size());
    s.mean_ms = v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    s.p50_ms = percentile(v, 50);
    s.p99_ms = percentile(v, 99);
    out[name] = s;
  }
  return out;
}

}  // namespace stereomap::pipeline
