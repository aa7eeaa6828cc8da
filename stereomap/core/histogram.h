#pragma once
// Percentiles of a stream of positive values (durations in ms, say) in fixed memory: counts in
// bins 1 % wide on a log scale. A run of 10⁶ frames keeps the same 9 KB per stage as a run of ten,
// where a vector of samples grew by 8 bytes a frame per stage (docs/reliability.md, the soak).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace stereomap {

class LogHistogram {
 public:
  /// Values below `lowest` count in the first bin, above `highest` in the last. The first and
  /// last ranks are the smallest and largest value added, exactly; the others are clamped to them.
  static constexpr double kLowest = 1e-3;
  static constexpr double kHighest = 1e7;
  static constexpr double kRatio = 1.01;  ///< a bin's upper edge over its lower edge

  LogHistogram() : bins_(bin_count(), 0) {}

  void add(double v) {
    if (!std::isfinite(v)) return;
    ++count_;
    sum_ += v;
    min_ = std::min(min_, v);
    max_ = std::max(max_, v);
    ++bins_[bin_of(v)];
  }

  [[nodiscard]] long count() const { return count_; }
  [[nodiscard]] double mean() const { return count_ == 0 ? 0.0 : sum_ / static_cast<double>(count_); }
  [[nodiscard]] double min() const { return count_ == 0 ? 0.0 : min_; }
  [[nodiscard]] double max() const { return count_ == 0 ? 0.0 : max_; }

  /// The nearest-rank percentile (p in [0, 100]: the value at rank ⌈p/100 · n⌉) to within half a
  /// bin (0.5 %), for values in [kLowest, kHighest]; 0 when nothing was added.
  [[nodiscard]] double percentile(double p) const {
    if (count_ == 0) return 0.0;
    const double rank_d = std::ceil(p / 100.0 * static_cast<double>(count_));
    const auto rank = static_cast<long>(std::clamp(rank_d, 1.0, static_cast<double>(count_)));
    if (rank == 1) return min_;
    if (rank == count_) return max_;
    long seen = 0;
    std::size_t i = 0;
    for (; i + 1 < bins_.size(); ++i) {
      seen += bins_[i];
      if (seen >= rank) break;
    }
    const double middle = kLowest * std::pow(kRatio, static_cast<double>(i) + 0.5);
    return std::clamp(middle, min_, max_);
  }

 private:
  static std::size_t bin_count() {
    return static_cast<std::size_t>(std::ceil(std::log(kHighest / kLowest) / std::log(kRatio)));
  }
  std::size_t bin_of(double v) const {
    if (!(v > kLowest)) return 0;
    const double i = std::floor(std::log(v / kLowest) / std::log(kRatio));
    return static_cast<std::size_t>(std::min(i, static_cast<double>(bins_.size() - 1)));
  }

  std::vector<std::uint32_t> bins_;
  long count_ = 0;
  double sum_ = 0.0;
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = -std::numeric_limits<double>::infinity();
};

}  // namespace stereomap
