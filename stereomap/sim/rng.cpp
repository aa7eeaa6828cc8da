#include "stereomap/sim/rng.h"

namespace stereomap::sim {

NormalTable::NormalTable() {
  // Knots at the quantiles (i + 0.5) / 4097 of N(0, 1), found by bisection on erfc; then the
  // whole table is scaled so the piecewise-linear distribution has unit variance exactly.
  for (int i = 0; i <= 4096; ++i) {
    const double p = (i + 0.5) / 4097.0;
    double lo = -10, hi = 10;
    for (int it = 0; it < 80; ++it) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
    }
    table_[static_cast<std::size_t>(i)] = static_cast<float>(0.5 * (lo + hi));
  }
  // Variance of a uniform position within each knot interval: mean of a² + ab + b² over 3.
  double var = 0;
  for (std::size_t i = 0; i < 4096; ++i) {
    const double a = table_[i], b = table_[i + 1];
    var += (a * a + a * b + b * b) / 3.0;
  }
  var /= 4096.0;
  const auto scale = static_cast<float>(1.0 / std::sqrt(var));
  for (float& t : table_) t *= scale;
}

}  // namespace stereomap::sim
